// Runs cone.glsl on a batch of (light, ray) records for tests/test_cone_glsl.py.
// World-space inputs go through cone_basis exactly as the renderer's passes do.
layout(local_size_x = 64) in;

#include "common/cone.glsl"

struct Record {
    vec4 origin;     // xyz: ray origin and exposure point, world
    vec4 dir;        // xyz: normalised ray direction, world
    vec4 apex;       // xyz: light position
    vec4 axis;       // xyz: unit light axis
    vec4 params;     // cos_outer, cos_inner, range, t_max
    vec4 params2;    // intensity, -, -, -
};

layout(std430, binding = 0) readonly buffer Inputs { Record rec[]; };
layout(std430, binding = 1) writeonly buffer Outputs { vec4 result[]; };  // t_enter, t_exit, hit, exposure
layout(std430, binding = 2) writeonly buffer Locals { vec4 local_o[]; };

uniform uint n_records;

void main()
{
    uint i = gl_GlobalInvocationID.x;
    if (i >= n_records)
        return;
    Record r = rec[i];
    mat3 m = cone_basis(r.axis.xyz);
    precise vec3 o = m * (r.origin.xyz - r.apex.xyz);
    precise vec3 d = m * r.dir.xyz;
    float te, tx;
    bool hit = cone_ray_segment_local(o, d, r.params.x, r.params.z, r.params.w, te, tx);
    float e = cone_exposure_local(o, r.params.x, r.params.y, r.params.z, r.params2.x);
    result[i] = vec4(te, tx, hit ? 1.0 : 0.0, e);
    local_o[i] = vec4(o, 0.0);
}

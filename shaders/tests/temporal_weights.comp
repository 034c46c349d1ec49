// Runs common/temporal.glsl's temporal_weights once per record, for
// tests/test_temporal_rejection.py: each rejection criterion of the history (plane,
// normal, empty texel, background, outside the history, behind the camera) on its own.
layout(local_size_x = 1) in;

#include "common/pack.glsl"
#include "common/temporal.glsl"

struct Query {
    vec4 p_prev;     // xyz: the point in last frame's view
    vec4 n_prev;     // xyz: its normal there
};

layout(std430, binding = 0) readonly buffer Inputs { Query q[]; };
layout(std430, binding = 1) writeonly buffer Outputs { vec4 weights[]; };

uniform usampler2D hist;
uniform mat4 prev_proj;
uniform vec3 prev_ray0;
uniform vec3 prev_ray_dx;
uniform vec3 prev_ray_dy;
uniform vec2 full_size;
uniform int scale;
uniform float far;

void main()
{
    uint i = gl_GlobalInvocationID.x;
    uvec4 g1, g2;
    weights[i] = temporal_weights(hist, q[i].p_prev.xyz, q[i].n_prev.xyz, prev_proj, prev_ray0,
                                  prev_ray_dx, prev_ray_dy, full_size, scale, far, g1, g2);
}

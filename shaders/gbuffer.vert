// Scene geometry into view space. Boxes are instances of the unit cube [-0.5, 0.5]^3
// mapped onto [i_min, i_max]; meshes are one instance with i_min = -0.5, i_max = 0.5.
// GBUFFER_FLAT (RenderSettings.gbuffer_flat): every scene vertex carries its face's
// normal (engine/gl/geometry.py: flat_vertices), so the normal, colour and hemisphere
// input are the same at a triangle's three vertices: passed flat (not interpolated) and
// only the linear depth interpolated (llvmpipe interpolates every varying per pixel).
#ifndef GBUFFER_FLAT
#define GBUFFER_FLAT 0
#endif
#if GBUFFER_FLAT
#define GB_VARYING flat out
#else
#define GB_VARYING out
#endif
in vec3 in_position;
in vec3 in_normal;
in vec3 i_min;
in vec3 i_max;
in vec3 i_color;

uniform mat4 u_view;
uniform mat4 u_proj;

#if GBUFFER_FLAT
out float v_depth;
#else
out vec3 v_pos_view;
#endif
GB_VARYING vec3 v_normal_view;
GB_VARYING vec3 v_color;
#ifndef HEMI_IN_ALBEDO
#define HEMI_IN_ALBEDO 0
#endif
#if HEMI_IN_ALBEDO
// the hemisphere ambient's input per vertex: exact on the boxes' flat faces, and within
// the interpolation of a unit normal on a smooth mesh (cheaper than per fragment)
GB_VARYING float v_hemi;
#endif

void main() {
    vec3 world = i_min + (in_position + 0.5) * (i_max - i_min);
    vec4 pv = u_view * vec4(world, 1.0);
#if GBUFFER_FLAT
    v_depth = -pv.z;
#else
    v_pos_view = pv.xyz;
#endif
    // The view matrix is rigid and a box only scales along its own (axis-aligned) face
    // normals, so the normal needs no inverse-transpose.
    v_normal_view = mat3(u_view) * in_normal;
    v_color = i_color;
#if HEMI_IN_ALBEDO
    v_hemi = 0.5 + 0.5 * dot(in_normal, AMBIENT_AXIS);
#endif
    gl_Position = u_proj * pv;
}

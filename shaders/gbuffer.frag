#ifndef GBUFFER_FLAT
#define GBUFFER_FLAT 0
#endif
#if GBUFFER_FLAT
// one face's values (gbuffer.vert): the normal is the face's unit normal as it is
#define GB_VARYING flat in
in float v_depth;
#else
#define GB_VARYING in
in vec3 v_pos_view;
#endif
GB_VARYING vec3 v_normal_view;
GB_VARYING vec3 v_color;
// HEMI_IN_ALBEDO (RenderSettings.hemi_in_albedo): albedo's alpha holds
// 0.5 + 0.5 dot(n_world, AMBIENT_AXIS), the hemisphere ambient's input, so the resolve
// reads it with the albedo instead of fetching the normal.
#ifndef HEMI_IN_ALBEDO
#define HEMI_IN_ALBEDO 0
#endif
#if HEMI_IN_ALBEDO
GB_VARYING float v_hemi;
#endif

// ALBEDO_IN_DEPTH (RenderSettings.albedo_in_depth): the albedo target is RG32F, the linear
// depth (as f_depth, but for its lowest bit) and the albedo and hemisphere input packed
// (common/albedo_depth.glsl), so the resolve fetches one texel for both.
#ifndef ALBEDO_IN_DEPTH
#define ALBEDO_IN_DEPTH 0
#endif
#if ALBEDO_IN_DEPTH
#include "common/albedo_depth.glsl"
layout(location = 0) out vec2 f_albedo_depth;
#else
layout(location = 0) out vec4 f_albedo;
#endif
layout(location = 1) out vec4 f_normal;   // view-space unit normal, w = 1 on geometry
layout(location = 2) out float f_depth;   // linear view depth, metres (> 0)

void main() {
#if GBUFFER_FLAT
    vec3 n = v_normal_view;
#else
    vec3 n = normalize(v_normal_view);
#endif
    // Seen from behind (camera inside a box, open meshes): the visible side faces us.
    if (!gl_FrontFacing) n = -n;
#if HEMI_IN_ALBEDO
    vec4 albedo = vec4(v_color, gl_FrontFacing ? v_hemi : 1.0 - v_hemi);
#else
    vec4 albedo = vec4(v_color, 1.0);
#endif
    f_normal = vec4(n, 1.0);
#if GBUFFER_FLAT
    f_depth = v_depth;
#else
    f_depth = -v_pos_view.z;
#endif
#if ALBEDO_IN_DEPTH
    f_albedo_depth = pack_albedo_depth(f_depth, albedo);
#else
    f_albedo = albedo;
#endif
}

// Volumetric light of the reduced-resolution pipeline, stage 2 of 3 (march, accumulate,
// filter): one texel per march texel, standing for full-resolution pixel
// VL_SCALE * texel. Packs this frame's march with that pixel's depth and normal into
// the effects texel (common/pack.glsl; the "ao" half holds the history length k) and,
// with VL_TEMPORAL, blends it with last frame's reprojected history at weight
// 1 / min(k, VL_TEMPORAL_N). History is rejected where the surface behind the pixel
// changed (common/temporal.glsl) and where a light moved or was (volumetric_raw.a > 0).
// VL_DIRECT 1 (march at the effects' half resolution, no cross filter): also writes the
// effects values (AO from u_ao_values, this light) that the resolve upsamples, so no
// filter pass runs.
// VL_UNLIT 1 (RenderSettings.vl_skip_unlit, with VL_DIRECT): the draw over the texels
// no light's volume reached this frame (the march's depth mask): no light, so only the
// AO is copied into the effects values, and the history texel says "none" (depth 0).
#ifndef VL_UNLIT
#define VL_UNLIT 0
#endif
// VL_AO_BLEND 1 (RenderSettings.vl_unlit_from_ao, with VL_UNLIT's mask): the AO pass
// wrote (ao, 0, 0, 0) into these effects values and an empty history everywhere; this
// draw, where a volume was marched, adds (0, light) to them (blending ONE, ONE, exact:
// x + 0 = x), so it fetches no AO and no draw covers the unlit texels.
#ifndef VL_AO_BLEND
#define VL_AO_BLEND 0
#endif
#include "common/camera.glsl"
#include "common/pack.glsl"
#include "common/temporal.glsl"

uniform sampler2D u_raw;          // volumetric_raw (march resolution); a > 0 where a light moved
uniform sampler2D u_depth;        // full resolution
uniform sampler2D u_normal;
uniform vec3 u_ray0;              // view ray (z = -1) of pixel (0, 0) and its steps per pixel
uniform vec3 u_ray_dx;
uniform vec3 u_ray_dy;
uniform vec2 u_size;              // full-resolution size
uniform float u_far;
#if VL_TEMPORAL
uniform usampler2D u_history;
uniform mat4 u_inv_view;
uniform mat4 u_prev_view;
uniform mat4 u_prev_proj;
uniform vec3 u_prev_ray0;
uniform vec3 u_prev_ray_dx;
uniform vec3 u_prev_ray_dy;
uniform float u_prev_far;
uniform int u_has_history;
#endif

#if VL_DIRECT && !VL_AO_BLEND
uniform sampler2D u_ao_values;    // effects values (ao, 0, 0, 0) from the AO blur
#endif
#if VL_DIRECT
layout(location = 0) out uvec4 f_pack;
layout(location = 1) out vec4 f_value;
#else
out uvec4 f_pack;
#endif

void main() {
    ivec2 c = ivec2(gl_FragCoord.xy);
#if VL_UNLIT
    f_pack = uvec4(0u);
    f_value = vec4(texelFetch(u_ao_values, c, 0).r, 0.0, 0.0, 0.0);
    return;
#endif
    ivec2 px = c * VL_SCALE;
    float depth = texelFetch(u_depth, px, 0).r;
    vec3 n = texelFetch(u_normal, px, 0).xyz;
    vec4 raw = texelFetch(u_raw, c, 0);   // a > 0: a light moved or was here last frame
    vec3 vol = raw.rgb;
    float k = 1.0;
#if VL_TEMPORAL
    if (u_has_history != 0 && raw.a == 0.0) {
        vec3 C = (u_ray0 + float(px.x) * u_ray_dx + float(px.y) * u_ray_dy) * depth;
        vec3 pw = (u_inv_view * vec4(C, 1.0)).xyz;
        vec3 p_prev = (u_prev_view * vec4(pw, 1.0)).xyz;
        vec3 n_prev = mat3(u_prev_view) * (mat3(u_inv_view) * n);
        uvec4 g1, g2;
        vec4 w = temporal_weights(u_history, p_prev, n_prev, u_prev_proj, u_prev_ray0, u_prev_ray_dx,
                                  u_prev_ray_dy, u_size, VL_SCALE, u_prev_far, g1, g2);
        vec2 a0 = pk_unhalf2x16(g1.x), a1 = pk_unhalf2x16(g1.y);
        vec2 a2 = pk_unhalf2x16(g1.z), a3 = pk_unhalf2x16(g1.w);
        vec2 b0 = pk_unhalf2x16(g2.x), b1 = pk_unhalf2x16(g2.y);
        vec2 b2 = pk_unhalf2x16(g2.z), b3 = pk_unhalf2x16(g2.w);
        float wsum = w.x + w.y + w.z + w.w;
        float inv = 1.0 / max(wsum, 1e-6);
        float hk = dot(w, vec4(a0.x, a1.x, a2.x, a3.x)) * inv;
        vec3 hist = (w.x * vec3(a0.y, b0) + w.y * vec3(a1.y, b1) + w.z * vec3(a2.y, b2) + w.w * vec3(a3.y, b3)) * inv;
        k = min(hk * min(1.0, wsum / 0.75), float(VL_TEMPORAL_N - 1)) + 1.0;
        vol = mix(hist, vol, 1.0 / k);
    }
#endif
    f_pack = pack_effects(depth, k, vol, n);
#if VL_DIRECT && VL_AO_BLEND
    f_value = vec4(0.0, vol);
#elif VL_DIRECT
    f_value = vec4(texelFetch(u_ao_values, c, 0).r, vol);
#endif
}

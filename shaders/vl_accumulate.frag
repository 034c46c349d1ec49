// Volumetric light of the reduced-resolution pipeline, stage 2 of 3 (march, accumulate,
// filter): one texel per march texel, standing for full-resolution pixel
// VL_SCALE * texel. Packs this frame's march with that pixel's depth and normal into
// the effects texel (common/pack.glsl; the "ao" half holds the history length k) and,
// with VL_TEMPORAL, blends it with last frame's reprojected history at weight
// 1 / min(k, VL_TEMPORAL_N). History is rejected where the surface behind the pixel
// changed (common/temporal.glsl) and where a light moved or was (volumetric_count.y > 0).
#include "common/camera.glsl"
#include "common/pack.glsl"
#include "common/temporal.glsl"

uniform sampler2D u_raw;          // volumetric_raw (march resolution)
uniform sampler2D u_count;        // volumetric_count: y > 0 where a light moved
uniform sampler2D u_depth;        // full resolution
uniform sampler2D u_normal;
uniform mat4 u_inv_proj;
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

out uvec4 f_pack;

void main() {
    ivec2 c = ivec2(gl_FragCoord.xy);
    ivec2 px = c * VL_SCALE;
    float depth = texelFetch(u_depth, px, 0).r;
    vec3 n = texelFetch(u_normal, px, 0).xyz;
    vec3 vol = texelFetch(u_raw, c, 0).rgb;
    float k = 1.0;
#if VL_TEMPORAL
    if (u_has_history != 0 && texelFetch(u_count, c, 0).y == 0.0) {
        vec3 C = camera_view_position(px, depth, u_size, u_inv_proj);
        vec3 pw = (u_inv_view * vec4(C, 1.0)).xyz;
        vec3 p_prev = (u_prev_view * vec4(pw, 1.0)).xyz;
        vec3 n_prev = mat3(u_prev_view) * (mat3(u_inv_view) * n);
        uvec4 taps[4];
        float w[4];
        temporal_taps(u_history, p_prev, n_prev, u_prev_proj, u_prev_ray0, u_prev_ray_dx, u_prev_ray_dy, u_size, VL_SCALE,
                      u_prev_far, taps, w);
        float wsum = 0.0, hk = 0.0;
        vec3 hist = vec3(0.0);
        for (int i = 0; i < 4; ++i) {
            wsum += w[i];
            hk += w[i] * unpack_ao_a(taps[i]).x;
            hist += w[i] * unpack_vol(taps[i]);
        }
        if (wsum > 1e-3) {
            k = min(hk / wsum * min(1.0, wsum / 0.75), float(VL_TEMPORAL_N - 1)) + 1.0;
            vol = mix(hist / wsum, vol, 1.0 / k);
        }
    }
#endif
    f_pack = pack_effects(depth, k, vol, n);
}

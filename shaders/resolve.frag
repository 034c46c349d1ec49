// Resolve: albedo * (ambient * AO + direct) + volumetric, tone map, sRGB, dither.
// The AO target is the blurred one (or 1 with AO off); volumetric is optional (a later
// pass writes it) and counts as 0 when u_has_volumetric is 0.
//
// RESOLVE_EFFECTS 1 (the reduced-resolution pipeline): AO and volumetric light come
// from the half-resolution effects texels (u_effects), upsampled per pixel
// (common/upsample.glsl). AMBIENT_HEMI_ON 1: the ambient term depends on the surface
// normal, ambient * (1 + AMBIENT_HEMI * dot(n_world, AMBIENT_AXIS)), a two-colour
// hemisphere around a tilted sky axis (mean 1 over the sphere), so faces lit only by
// ambient are told apart by their orientation.
#ifndef RESOLVE_EFFECTS
#define RESOLVE_EFFECTS 0
#endif
#ifndef AMBIENT_HEMI_ON
#define AMBIENT_HEMI_ON 0
#endif
#ifndef UP_NORMALS
#define UP_NORMALS 1
#endif
#ifndef SRGB_FAST
#define SRGB_FAST 0
#endif
#ifndef LIGHTS_INLINE
#define LIGHTS_INLINE 0
#endif
#ifndef HEMI_IN_ALBEDO
#define HEMI_IN_ALBEDO 0
#endif
#ifndef READ_DIRECT
#define READ_DIRECT 1
#endif
// DIRECT_HALF 1 (RenderSettings.direct_scale 2, with RESOLVE_EFFECTS): the spotlights
// drew the direct light on the effects' half-resolution grid; it is upsampled by a
// filtered fetch at the effects' coordinate (common/upsample.glsl), the same weights.
#ifndef DIRECT_HALF
#define DIRECT_HALF 0
#endif
// ALBEDO_IN_DEPTH 1 (RenderSettings.albedo_in_depth, with RESOLVE_EFFECTS): u_albedo is
// RG32F, the linear depth (to its last bit) and the albedo and hemisphere input packed
// (common/albedo_depth.glsl): one fetch for both, no fetch of u_depth.
#ifndef ALBEDO_IN_DEPTH
#define ALBEDO_IN_DEPTH 0
#endif
#include "common/tonemap.glsl"
#include "common/random.glsl"
#if ALBEDO_IN_DEPTH
#include "common/albedo_depth.glsl"
#endif
#if RESOLVE_EFFECTS
#include "common/upsample.glsl"
uniform sampler2D u_effects;         // half resolution (ao, volumetric rgb), linear filtering
uniform sampler2D u_effects_depth;   // half resolution linear depth
uniform sampler2D u_depth;
uniform float u_far;
uniform vec3 u_ray0;         // view ray (z = -1) of pixel (0, 0) and its steps per pixel
uniform vec3 u_ray_dx;
uniform vec3 u_ray_dy;
#endif
// The hemisphere factor is applied per full-resolution pixel: applied at half
// resolution before the upsample it blends across the creases between faces, where the
// normal jumps at one depth (measured: 0.26 against 0.17 of 255 on the warehouse).
#define RESOLVE_HEMI AMBIENT_HEMI_ON
// HEMI_IN_ALBEDO 1 (RenderSettings.hemi_in_albedo): the G-buffer wrote
// 0.5 + 0.5 dot(n_world, AMBIENT_AXIS) into albedo's alpha, so no normal is needed here.
#define RESOLVE_HEMI_NORMAL (RESOLVE_HEMI && !HEMI_IN_ALBEDO)
#define RESOLVE_NORMAL (RESOLVE_HEMI_NORMAL || LIGHTS_INLINE || (RESOLVE_EFFECTS && UP_NORMALS))
#if RESOLVE_NORMAL
uniform sampler2D u_normal;
#endif
#if RESOLVE_HEMI_NORMAL
uniform mat4 u_inv_view;
#endif

uniform sampler2D u_albedo;
#if !RESOLVE_EFFECTS
uniform sampler2D u_ao;
#endif
#if READ_DIRECT
uniform sampler2D u_direct;
#endif
uniform sampler2D u_volumetric;
uniform int u_has_volumetric;
uniform float u_ambient;
uniform float u_exposure;

out vec4 f_color;

#if LIGHTS_INLINE
// One-pass lighting (engine/gl/light_batch.py): this draw covers the screen tiles that
// exactly LIGHT_COUNT of the batch's spotlights can reach, with those lights in one
// uniform block; each is shaded as the deferred cone volumes shade it
// (common/spot_light.glsl) and shadowed through its own map. A constant count keeps the
// loop unrolled with constant sampler indices (llvmpipe runs both sides of a branch).
#include "common/cone.glsl"
#include "common/shadow.glsl"
#include "common/spot_light.glsl"
#if !RESOLVE_EFFECTS
uniform sampler2D u_depth;
uniform float u_far;
uniform vec3 u_ray0;
uniform vec3 u_ray_dx;
uniform vec3 u_ray_dy;
#endif
layout(std140) uniform Lights {
    vec4 u_l_pos[LIGHT_SLOTS];     // view-space apex, w: range
    vec4 u_l_axis[LIGHT_SLOTS];    // view-space unit axis, w: cos(outer)
    vec4 u_l_color[LIGHT_SLOTS];   // rgb, w: cos(inner)
    vec4 u_l_rect[LIGHT_SLOTS];    // screen rectangle x0, y0, x1, y1 (pixels; for the CPU)
    vec4 u_l_misc[LIGHT_SLOTS];    // intensity, shadow texel angle
    mat4 u_l_shadow[LIGHT_SLOTS];  // view space -> the light's shadow clip space
};
#if LIGHT_COUNT > 0
uniform sampler2DShadow u_shadow[LIGHT_COUNT];
#endif

vec3 inline_direct(vec3 P, vec3 n) {
    vec3 sum = vec3(0.0);
#if LIGHT_COUNT > 0
    for (int i = 0; i < LIGHT_COUNT; ++i) {
        vec3 Pn;
        float exposure;
        float e = spot_unshadowed(P, n, u_l_pos[i].xyz, u_l_axis[i].xyz, u_l_axis[i].w,
                                  u_l_color[i].w, u_l_pos[i].w, u_l_misc[i].x, u_l_misc[i].y,
                                  Pn, exposure);
        if (e > 0.0) {   // llvmpipe skips this where a whole block of pixels is unlit
            float vis = shadow_visibility_pcf(u_shadow[i], u_l_shadow[i], Pn, SHADOW_PCF);
            sum += u_l_color[i].rgb * (e * vis);
        }
    }
#endif
    return sum;
}
#endif

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
#if ALBEDO_IN_DEPTH
    vec2 z_albedo = texelFetch(u_albedo, px, 0).rg;
    vec4 albedo4 = unpack_albedo(z_albedo);
#else
    vec4 albedo4 = texelFetch(u_albedo, px, 0);
#endif
    vec3 albedo = albedo4.rgb;
#if READ_DIRECT && !DIRECT_HALF
    vec3 direct = texelFetch(u_direct, px, 0).rgb;
#else
    vec3 direct = vec3(0.0);
#endif
#if RESOLVE_NORMAL
    vec3 n = texelFetch(u_normal, px, 0).xyz;
#else
    vec3 n = vec3(0.0, 0.0, 1.0);   // unused by a depth-only upsample
#endif
    float ambient = u_ambient;
#if RESOLVE_HEMI_NORMAL
    ambient *= 1.0 + AMBIENT_HEMI * dot(mat3(u_inv_view) * n, AMBIENT_AXIS);
#elif RESOLVE_HEMI
    ambient *= 1.0 + AMBIENT_HEMI * (2.0 * albedo4.a - 1.0);
#endif
#if ALBEDO_IN_DEPTH
    float z = z_albedo.x;
    vec3 P = (u_ray0 + float(px.x) * u_ray_dx + float(px.y) * u_ray_dy) * z;
#elif RESOLVE_EFFECTS || LIGHTS_INLINE
    float z = texelFetch(u_depth, px, 0).r;
    vec3 P = (u_ray0 + float(px.x) * u_ray_dx + float(px.y) * u_ray_dy) * z;
#endif
#if LIGHTS_INLINE
    if (z < 0.999 * u_far) direct += inline_direct(P, n);
#endif
#if RESOLVE_EFFECTS
    vec2 fx_uv = upsample_coord(u_effects_depth, px, P, n, z, u_ray0, u_ray_dx, u_ray_dy, u_far);
    vec4 fx = texture(u_effects, fx_uv);
#if DIRECT_HALF
    direct = texture(u_direct, fx_uv).rgb;
#endif
    vec3 hdr = albedo * (ambient * fx.x + direct);
    if (u_has_volumetric != 0) hdr += fx.yzw;
#else
    float ao = texelFetch(u_ao, px, 0).r;
    vec3 hdr = albedo * (ambient * ao + direct);
    if (u_has_volumetric != 0) {
        // The volumetric target may be smaller (half resolution): sample it filtered.
        hdr += texture(u_volumetric, (vec2(px) + 0.5) / vec2(textureSize(u_albedo, 0))).rgb;
    }
#endif
#if SRGB_FAST
    vec3 srgb = linear_to_srgb_fast(tonemap_aces(hdr * u_exposure));
#else
    vec3 srgb = linear_to_srgb(tonemap_aces(hdr * u_exposure));
#endif
    // +-1/2 LSB triangular dither: the dark, smooth AO gradients would band in 8 bits.
    float d = seed_random(gl_FragCoord.xy, RANDOM_K1) + seed_random(gl_FragCoord.xy, RANDOM_K2) - 1.0;
    f_color = vec4(srgb + d / 255.0, 1.0);
}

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
#include "common/tonemap.glsl"
#include "common/random.glsl"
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
#define RESOLVE_NORMAL (RESOLVE_HEMI || (RESOLVE_EFFECTS && UP_NORMALS))
#if RESOLVE_NORMAL
uniform sampler2D u_normal;
#endif
#if RESOLVE_HEMI
uniform mat4 u_inv_view;
#endif

uniform sampler2D u_albedo;
#if !RESOLVE_EFFECTS
uniform sampler2D u_ao;
#endif
uniform sampler2D u_direct;
uniform sampler2D u_volumetric;
uniform int u_has_volumetric;
uniform float u_ambient;
uniform float u_exposure;

out vec4 f_color;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec3 albedo = texelFetch(u_albedo, px, 0).rgb;
    vec3 direct = texelFetch(u_direct, px, 0).rgb;
#if RESOLVE_NORMAL
    vec3 n = texelFetch(u_normal, px, 0).xyz;
#else
    vec3 n = vec3(0.0, 0.0, 1.0);   // unused by a depth-only upsample
#endif
    float ambient = u_ambient;
#if RESOLVE_HEMI
    ambient *= 1.0 + AMBIENT_HEMI * dot(mat3(u_inv_view) * n, AMBIENT_AXIS);
#endif
#if RESOLVE_EFFECTS
    float z = texelFetch(u_depth, px, 0).r;
    vec3 P = (u_ray0 + float(px.x) * u_ray_dx + float(px.y) * u_ray_dy) * z;
    vec4 fx = upsample_effects(u_effects, u_effects_depth, px, P, n, z, u_ray0, u_ray_dx, u_ray_dy, u_far);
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
    vec3 srgb = linear_to_srgb(tonemap_aces(hdr * u_exposure));
    // +-1/2 LSB triangular dither: the dark, smooth AO gradients would band in 8 bits.
    float d = seed_random(gl_FragCoord.xy, RANDOM_K1) + seed_random(gl_FragCoord.xy, RANDOM_K2) - 1.0;
    f_color = vec4(srgb + d / 255.0, 1.0);
}

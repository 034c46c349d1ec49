// Resolve: albedo * (ambient * AO + direct) + volumetric, tone map, sRGB, dither.
// The AO target is the blurred one (or 1 with AO off); volumetric is optional (a later
// pass writes it) and counts as 0 when u_has_volumetric is 0.
#include "common/tonemap.glsl"
#include "common/random.glsl"

uniform sampler2D u_albedo;
uniform sampler2D u_ao;
uniform sampler2D u_direct;
uniform sampler2D u_volumetric;
uniform int u_has_volumetric;
uniform float u_ambient;
uniform float u_exposure;

out vec4 f_color;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec3 albedo = texelFetch(u_albedo, px, 0).rgb;
    float ao = texelFetch(u_ao, px, 0).r;
    vec3 direct = texelFetch(u_direct, px, 0).rgb;
    vec3 hdr = albedo * (u_ambient * ao + direct);
    if (u_has_volumetric != 0) {
        // The volumetric target may be smaller (half resolution): sample it filtered.
        hdr += texture(u_volumetric, (vec2(px) + 0.5) / vec2(textureSize(u_albedo, 0))).rgb;
    }
    vec3 srgb = linear_to_srgb(tonemap_aces(hdr * u_exposure));
    // +-1/2 LSB triangular dither: the dark, smooth AO gradients would band in 8 bits.
    float d = seed_random(gl_FragCoord.xy, RANDOM_K1) + seed_random(gl_FragCoord.xy, RANDOM_K2) - 1.0;
    f_color = vec4(srgb + d / 255.0, 1.0);
}

// Depth-aware cross filter of the volumetric buffer (the seed's cross-shaped blur),
// which also upsamples a half-resolution march to full resolution.
//
// Taps lie on a plus sign centred on the source texel of this pixel: CF_RADIUS taps on
// each arm, CF_STEP source texels apart, Gaussian weights of width CF_SIGMA (source
// texels). The kernel is normalised, so it removes the march's grain without changing
// the beam's brightness; because it is a cross, a bright spot (the lamp's hot core)
// spreads into a cross, the seed's "strong lights bleed out" look.
//
// Depth awareness: a source texel marched the ray of full-res texel q * CF_SCALE, whose
// radiance stops at that depth. Taps whose depth differs from this pixel's by more
// than about CF_DEPTH_SIGMA (relative) are down-weighted, so a beam behind a crate
// does not smear over the crate's silhouette (and the upsampling picks, of the 2x2
// source texels around an edge, the ones on this pixel's side).
//
// CF_EFFECTS 1 (the reduced-resolution pipeline): the source is the volumetric effects
// texel (vl_accumulate.frag, depth included, so a tap is one fetch) and the destination
// the half-resolution effects values (ao, volumetric rgb) that the AO blur wrote: this
// pass copies their AO and fills in the filtered light (and writes the light alone for
// the debug view). CF_SCALE is then the source's downscale relative to half resolution.
#define CF_MIN_WEIGHT 1e-6
#ifndef CF_EFFECTS
#define CF_EFFECTS 0
#endif

float cf_depth_weight(float zq, float zp) {
    float r = (zq - zp) / (CF_DEPTH_SIGMA * max(zp, 1e-3));
    return exp(-r * r);
}

#if CF_EFFECTS
#include "common/pack.glsl"
uniform usampler2D u_src;       // volumetric effects texels (march resolution)
uniform sampler2D u_dst;        // half-resolution effects values with AO in .r
uniform sampler2D u_dst_depth;  // half-resolution depth (effects_depth)

layout(location = 0) out vec4 f_value;
layout(location = 1) out vec4 f_color;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    float zp = texelFetch(u_dst_depth, p, 0).r;
    ivec2 c = p / CF_SCALE;
    ivec2 src_max = textureSize(u_src, 0) - 1;
    c = min(c, src_max);
    uvec4 t0 = texelFetch(u_src, c, 0);
    vec3 centre = unpack_vol(t0);
    float w0 = cf_depth_weight(unpack_depth(t0), zp);
    vec3 sum = centre * w0;
    float wsum = w0;
    const ivec2 dirs[4] = ivec2[4](ivec2(1, 0), ivec2(-1, 0), ivec2(0, 1), ivec2(0, -1));
    for (int k = 1; k <= CF_RADIUS; ++k) {
        float x = float(k * CF_STEP) / CF_SIGMA;
        float g = exp(-0.5 * x * x);
        for (int j = 0; j < 4; ++j) {
            ivec2 q = c + dirs[j] * (k * CF_STEP);
            if (any(lessThan(q, ivec2(0))) || any(greaterThan(q, src_max))) continue;
            uvec4 t = texelFetch(u_src, q, 0);
            float w = g * cf_depth_weight(unpack_depth(t), zp);
            sum += unpack_vol(t) * w;
            wsum += w;
        }
    }
    vec3 vol = wsum > CF_MIN_WEIGHT ? sum / wsum : centre;
    f_value = vec4(texelFetch(u_dst, p, 0).r, vol);
    f_color = vec4(vol, 1.0);
}
#else
uniform sampler2D u_src;    // volumetric-raw
uniform sampler2D u_depth;  // full-resolution linear depth

out vec4 f_color;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    float zp = texelFetch(u_depth, p, 0).r;
    ivec2 c = p / CF_SCALE;
    ivec2 src_max = textureSize(u_src, 0) - 1;
    ivec2 depth_max = textureSize(u_depth, 0) - 1;

    vec3 centre = texelFetch(u_src, c, 0).rgb;
    float w0 = cf_depth_weight(texelFetch(u_depth, min(c * CF_SCALE, depth_max), 0).r, zp);
    vec3 sum = centre * w0;
    float wsum = w0;
    const ivec2 dirs[4] = ivec2[4](ivec2(1, 0), ivec2(-1, 0), ivec2(0, 1), ivec2(0, -1));
    for (int k = 1; k <= CF_RADIUS; ++k) {
        float x = float(k * CF_STEP) / CF_SIGMA;
        float g = exp(-0.5 * x * x);
        for (int j = 0; j < 4; ++j) {
            ivec2 q = c + dirs[j] * (k * CF_STEP);
            if (any(lessThan(q, ivec2(0))) || any(greaterThan(q, src_max))) continue;
            float zq = texelFetch(u_depth, min(q * CF_SCALE, depth_max), 0).r;
            float w = g * cf_depth_weight(zq, zp);
            sum += texelFetch(u_src, q, 0).rgb * w;
            wsum += w;
        }
    }
    // Nothing on this pixel's depth nearby (a one-pixel sliver): keep the centre.
    f_color = vec4(wsum > CF_MIN_WEIGHT ? sum / wsum : centre, 1.0);
}
#endif

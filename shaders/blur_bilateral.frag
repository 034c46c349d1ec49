// Depth-aware separable Gaussian (one axis per run; u_axis = (1,0) then (0,1)).
// Like SAO's bilateral filter, a tap only counts if it lies on the centre pixel's
// surface: close to the centre's tangent plane (relative to depth, so the tolerance
// scales with the depth error) and with a similar normal. AO therefore never bleeds
// across silhouettes or from a wall onto the floor at its foot.
// Constants: BLUR_RADIUS (taps each side), BLUR_SIGMA (pixels), BLUR_PLANE_TOL
// (plane distance / depth); the normal weight is cos^8 of the angle between normals.
//
// One texel per tap: BLUR_STAGE 0 packs (ao, depth, normal) of each pixel losslessly
// into an RGBA32UI texel (x = depth's float bits, y = half(ao) | half(n.z) << 16,
// z = half(n.x) | half(n.y) << 16; ao_raw and normal are half floats already);
// BLUR_STAGE 1 blurs along u_axis reading only that texel and writes it again with the
// blurred AO rounded to half (the first axis, into ao_blur_tmp); BLUR_STAGE 2 does the
// same and writes the AO alone (the second axis, into ao).
//
// BLUR_EFFECTS 1 (the reduced-resolution pipeline): there is no pack stage; the taps are
// the effects texels (common/pack.glsl) that the half-resolution AO pass wrote, one per
// 2x2 block (u_size is then the full-resolution size and texel c stands for pixel
// BLUR_SCALE * c); stage 2 writes (ao, 0, 0, 0) into the half-resolution effects values
// (RGBA16F; the volumetric pass fills in its light, the resolve upsamples them).
//
// BLUR_STAGE 3 (BLUR_EFFECTS only; RenderSettings.ao_upscale_blur_2d): both axes in one
// run over the (2 BLUR_RADIUS + 1)^2 texels around the centre, with the same weights as
// a tap of the separable pair, and writes the effects values. At radius 1 that is 8
// neighbour fetches and one draw, where the separable pair at radius 2 costs 8 fetches,
// two draws and an RGBA32UI round trip (llvmpipe pays per draw and per written pixel).
#ifndef BLUR_EFFECTS
#define BLUR_EFFECTS 0
#endif
#if BLUR_STAGE == 3
#define BLUR_Y_RADIUS BLUR_RADIUS
#else
#define BLUR_Y_RADIUS 0
#endif
#include "common/camera.glsl"
#include "common/packing.glsl"
#if BLUR_EFFECTS
#include "common/pack.glsl"
#define TAP_AO(t) pk_unhalf2x16(t.y).x
#define TAP_NORMAL(t) unpack_normal(t.w)
#define TAP_PX(q) ((q) * BLUR_SCALE)
#else
#define TAP_AO(t) pk_unhalf2x16(t.y).x
#define TAP_NORMAL(t) vec3(pk_unhalf2x16(t.z), pk_unhalf2x16(t.y).y)
#define TAP_PX(q) (q)
#endif

uniform mat4 u_inv_proj;
uniform vec2 u_size;
uniform ivec2 u_axis;
uniform float u_far;

#if BLUR_STAGE == 0
uniform sampler2D u_src;
uniform sampler2D u_depth;
uniform sampler2D u_normal;
out uvec4 f_pack;
void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    float a = texelFetch(u_src, px, 0).r;
    float d = texelFetch(u_depth, px, 0).r;
    vec3 n = texelFetch(u_normal, px, 0).xyz;
    f_pack = uvec4(floatBitsToUint(d), pk_half2x16(vec2(a, n.z)), pk_half2x16(n.xy), 0u);
}
#else
uniform usampler2D u_pack;
#if BLUR_STAGE == 1
out uvec4 f_pack;
#elif BLUR_EFFECTS
out vec4 f_value;
#else
out float f_ao;
#endif

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    uvec4 t0 = texelFetch(u_pack, px, 0);
    float d0 = uintBitsToFloat(t0.x);
    float a0 = TAP_AO(t0);
    float result;
    if (d0 >= 0.999 * u_far) {
        result = a0;
    } else {
        // The view ray is affine in the pixel coordinate, so one step along the axis is
        // a constant increment: no matrix product per tap.
        vec2 ndc0 = camera_pixel_ndc(TAP_PX(px), u_size);
        vec3 ray0 = camera_view_ray(ndc0, u_inv_proj);
#if BLUR_STAGE == 3
        vec3 ray_sx = camera_view_ray(ndc0 + 2.0 * vec2(TAP_PX(ivec2(1, 0))) / u_size, u_inv_proj) - ray0;
        vec3 ray_sy = camera_view_ray(ndc0 + 2.0 * vec2(TAP_PX(ivec2(0, 1))) / u_size, u_inv_proj) - ray0;
#else
        vec3 ray_sx = camera_view_ray(ndc0 + 2.0 * vec2(TAP_PX(u_axis)) / u_size, u_inv_proj) - ray0;
        vec3 ray_sy = vec3(0.0);
#endif
        vec3 p0 = ray0 * d0;
        vec3 n0 = TAP_NORMAL(t0);
        ivec2 hi = textureSize(u_pack, 0) - 1;
        float tol = BLUR_PLANE_TOL * d0;

        float wsum = 1.0, asum = a0;
        for (int j = -BLUR_Y_RADIUS; j <= BLUR_Y_RADIUS; ++j) {
            for (int i = -BLUR_RADIUS; i <= BLUR_RADIUS; ++i) {
                if (i == 0 && j == 0) continue;
#if BLUR_STAGE == 3
                ivec2 q = px + ivec2(i, j);
#else
                ivec2 q = px + i * u_axis;
#endif
                if (any(lessThan(q, ivec2(0))) || any(greaterThan(q, hi))) continue;
                uvec4 t = texelFetch(u_pack, q, 0);
                float d = uintBitsToFloat(t.x);
                vec3 p = (ray0 + float(i) * ray_sx + float(j) * ray_sy) * d;
                vec3 n = TAP_NORMAL(t);
                // folded: i and j are unrolled; in 2D the product of the two axes' weights
                float g = exp(-float(i * i + j * j) / (2.0 * BLUR_SIGMA * BLUR_SIGMA));
                float w_plane = max(0.0, 1.0 - abs(dot(p - p0, n0)) / tol);
                float c = max(0.0, dot(n, n0));
                c *= c; c *= c; c *= c;     // cos^8: 30 degrees apart keeps 0.32, 60 degrees 0.004
                float w = g * w_plane * c;
                wsum += w;
                asum += w * TAP_AO(t);
            }
        }
        result = asum / wsum;
    }
#if BLUR_STAGE == 1 && BLUR_EFFECTS
    f_pack = uvec4(t0.x, pk_half2x16(vec2(result, 0.0)), t0.z, t0.w);
#elif BLUR_STAGE == 1
    f_pack = uvec4(t0.x, pk_half2x16(vec2(result, pk_unhalf2x16(t0.y).y)), t0.z, 0u);
#elif BLUR_EFFECTS
    f_value = vec4(result, 0.0, 0.0, 0.0);
#else
    f_ao = result;
#endif
}
#endif

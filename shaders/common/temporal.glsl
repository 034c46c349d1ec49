// Temporal reprojection shared by the AO and volumetric accumulation.
//
// A pixel's surface point, moved into last frame's view (p_prev, n_prev), is looked up
// in last frame's history texels (the effects texel of common/pack.glsl) with bilinear
// weights over the 2x2 texels around it. A texel counts only if it saw the same
// surface: it lies within TEMPORAL_PLANE_TOL x depth of the point's tangent plane and
// its normal agrees (octahedral coordinates within TEMPORAL_NORMAL_TOL, about 8
// degrees). Anything else (a box that moved away, a surface coming out from behind
// another, the screen edge) is disocclusion, and the history there is rejected rather
// than smeared into a ghost.
//
// Straight-line and vectorised over the four texels (llvmpipe runs both sides of every
// branch and spills arrays to memory). Each tap costs one integer-texture fetch, about
// as much as the rest of the accumulation on llvmpipe; a nearest-texel lookup would
// save three of them but jitters under a moving camera (measured: 1.16x baseline's
// moving error against 0.74x, bench/frame.py).
// Needs: common/pack.glsl.

#include "common/packing.glsl"

#ifndef TEMPORAL_PLANE_TOL
#define TEMPORAL_PLANE_TOL 0.03
#endif
#ifndef TEMPORAL_NORMAL_TOL
#define TEMPORAL_NORMAL_TOL 0.1
#endif

// Weights of the four history texels (textureGather order: (0,1), (1,1), (1,0), (0,0)
// from the footprint's lower-left texel; 0 where rejected; they sum to at most 1) for
// the view-space point p_prev of last frame's view with normal n_prev (ignored on the
// background: depth >= 0.999 far, matched by depth alone). g1, g2: components y, z of
// those texels. scale: full-resolution pixels per history texel (texel c stands for
// full-resolution pixel c * scale). prev_ray0 + q.x prev_ray_dx + q.y prev_ray_dy is
// last frame's view ray (z = -1) of full-resolution pixel q.
vec4 temporal_weights(usampler2D hist, vec3 p_prev, vec3 n_prev, mat4 prev_proj, vec3 prev_ray0,
                      vec3 prev_ray_dx, vec3 prev_ray_dy, vec2 full_size, int scale, float far,
                      out uvec4 g1, out uvec4 g2) {
    vec4 clip = prev_proj * vec4(p_prev, 1.0);
    float inv_w = 1.0 / max(clip.w, 1e-6);
    vec2 full = (clip.xy * inv_w * 0.5 + 0.5) * full_size;   // continuous full-res coords
    vec2 u = (full - 0.5) / float(scale);                     // texel c's centre at c
    vec2 c0 = floor(u);
    vec2 f = u - c0;
    vec2 hsize = vec2(textureSize(hist, 0));
    // four texel fetches, transposed into the gather order (texelFetch of a whole texel
    // is cheaper than textureGather of one component on llvmpipe's integer textures)
    ivec2 hi = ivec2(hsize) - 1;
    ivec2 i0 = clamp(ivec2(c0), ivec2(0), hi), i1 = clamp(ivec2(c0) + 1, ivec2(0), hi);
    uvec4 t01 = texelFetch(hist, ivec2(i0.x, i1.y), 0), t11 = texelFetch(hist, i1, 0);
    uvec4 t10 = texelFetch(hist, ivec2(i1.x, i0.y), 0), t00 = texelFetch(hist, i0, 0);
    uvec4 g0 = uvec4(t01.x, t11.x, t10.x, t00.x);
    g1 = uvec4(t01.y, t11.y, t10.y, t00.y);
    g2 = uvec4(t01.z, t11.z, t10.z, t00.z);
    uvec4 g3 = uvec4(t01.w, t11.w, t10.w, t00.w);
    vec4 d = uintBitsToFloat(g0);
    // positions and plane distances, in the gather order
    float s = float(scale);
    vec3 r00 = prev_ray0 + (s * c0.x) * prev_ray_dx + (s * c0.y) * prev_ray_dy;
    vec3 sx = s * prev_ray_dx, sy = s * prev_ray_dy;
    vec4 rn = vec4(dot(r00 + sy, n_prev), dot(r00 + sx + sy, n_prev), dot(r00 + sx, n_prev),
                   dot(r00, n_prev));
    float z = -p_prev.z;
    vec4 plane = abs(d * rn - dot(p_prev, n_prev));
    vec2 e = pk_unsnorm2x16(pack_normal(n_prev));
    vec4 ne = vec4(distance(pk_unsnorm2x16(g3.x), e), distance(pk_unsnorm2x16(g3.y), e),
                   distance(pk_unsnorm2x16(g3.z), e), distance(pk_unsnorm2x16(g3.w), e));
    vec4 tap_bg = step(0.999 * far, d);
    vec4 same = step(plane, vec4(TEMPORAL_PLANE_TOL * z)) * step(ne, vec4(TEMPORAL_NORMAL_TOL))
                * step(1e-30, d) * (1.0 - tap_bg);
    if (z >= 0.999 * far) same = tap_bg;
    // texels outside the history (clamped by the sampler) and points behind the camera
    vec4 cx = vec4(c0.x, c0.x + 1.0, c0.x + 1.0, c0.x), cy = vec4(c0.y + 1.0, c0.y + 1.0, c0.y, c0.y);
    vec4 inside = step(0.0, cx) * step(cx, vec4(hsize.x - 1.0)) * step(0.0, cy) * step(cy, vec4(hsize.y - 1.0));
    vec4 bil = vec4((1.0 - f.x) * f.y, f.x * f.y, f.x * (1.0 - f.y), (1.0 - f.x) * (1.0 - f.y));
    return clip.w > 0.0 ? bil * same * inside : vec4(0.0);
}

// The camera did not move since the history was drawn (RenderSettings.temporal_same_view
// and ViewInfo.same_camera): the point of history texel c is the point this texel
// stands for, so only texel c is looked at (one fetch instead of four, no projection),
// with the same tests. Returns its weight (0 or 1) and the texel. p, n: the view-space
// point and normal of texel c's full-resolution pixel (z = -p.z its linear depth).
float temporal_weight_same(usampler2D hist, ivec2 c, vec3 p, vec3 n, float far, out uvec4 t) {
    t = texelFetch(hist, c, 0);
    float d = uintBitsToFloat(t.x);
    float z = -p.z;
    // texel c's point is p's ray times its depth d: its distance to p's tangent plane
    float plane = abs((d - z) * dot(p, n) / z);
    float ne = distance(pk_unsnorm2x16(t.w), pk_unsnorm2x16(pack_normal(n)));
    float same = step(plane, TEMPORAL_PLANE_TOL * z) * step(ne, TEMPORAL_NORMAL_TOL)
                 * step(1e-30, d) * (1.0 - step(0.999 * far, d));
    return z >= 0.999 * far ? step(0.999 * far, d) : same;
}

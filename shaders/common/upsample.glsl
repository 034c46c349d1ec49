// Depth- and normal-aware upsampling of the half-resolution effects (AO, volumetric rgb)
// to a full-resolution pixel. The 2x2 half-resolution texels around the pixel are
// weighted bilinearly and by how well each texel's point lies on the pixel's surface:
// its distance to the pixel's tangent plane (which carries the pixel's normal), relative
// to UP_PLANE_TOL x depth, through a Gaussian. A texel on the far floor therefore gives
// nothing to a pixel of the box edge in front of it, and the reverse: no halo at
// silhouettes. A pixel none of whose texels fits (a sliver thinner than the grid) takes
// the best-fitting one.
//
// Cost (llvmpipe pays per fetch and per instruction, and runs both sides of a branch):
// one textureGather of the half-resolution depth gives the four texels' depths, and one
// bilinear fetch of the values at a shifted coordinate applies the weights: the
// bilateral weights w (bilinear x fit) are turned into the bilinear fractions that put
// the same mass on the right column and the top row. That is exact whenever w is
// separable (an edge along a row or a column of the grid: one column or row weighs 0)
// and close for a diagonal one. Straight-line code, no per-texel fetches.
// UP_NORMALS 0 (RenderSettings.upsample_normals off): the fit compares depths alone,
// relative to UP_DEPTH_TOL x depth, and the pixel's normal is not fetched (one
// full-resolution fetch less; silhouettes still separate, only a crease between two
// faces at one depth blends over a pixel).
// UP_NEAREST_DEPTH 1 (RenderSettings.upsample_nearest_depth, with UP_NORMALS 0): the
// bilinear weights of the texels whose depth lies within UP_EDGE_TOL x depth of the
// pixel's, the others 0 (all four on the pixel's surface: plain bilinear); where none
// does (a sliver thinner than the grid), the texel nearest in depth alone. The same
// separation at silhouettes without the four exponentials and the best-fit search
// (issue 22: about 2 of the resolve's 19 CPU ms at 960x540 on llvmpipe). All four
// texels or the nearest alone, cut at 3 %, left rows of dots on a floor seen at a
// grazing angle; per texel at 5 %, the errors against the converged frame are the
// Gaussian's (bench/frame.py on the warehouse).
// Texel c stands for full-resolution pixel 2c (UP_SCALE = 2).

#ifndef UP_SCALE
#define UP_SCALE 2
#endif
#ifndef UP_PLANE_TOL
#define UP_PLANE_TOL 0.01
#endif
#ifndef UP_NORMALS
#define UP_NORMALS 1
#endif
#ifndef UP_NEAREST_DEPTH
#define UP_NEAREST_DEPTH 0
#endif
#define UP_DEPTH_TOL 0.03
#ifndef UP_EDGE_TOL
#define UP_EDGE_TOL 0.05
#endif

// (ao, volumetric rgb) at full-resolution pixel px (view position P, normal n, linear
// depth z; background when z >= 0.999 far). The view ray (z = -1) of pixel q is
// ray0 + q.x ray_dx + q.y ray_dy: affine in the pixel for a perspective projection, so a
// texel's position costs no matrix product. values: linear filtering; depths: nearest.
// The coordinate of that one bilinear fetch: any half-resolution target on the effects'
// grid (the effects values, the half-resolution direct light) is upsampled by a filtered
// fetch there with the same weights.
vec2 upsample_coord(sampler2D depths, ivec2 px, vec3 P, vec3 n, float z,
                    vec3 ray0, vec3 ray_dx, vec3 ray_dy, float far) {
    vec2 hsize = vec2(textureSize(depths, 0));
    vec2 u = vec2(px) / float(UP_SCALE);          // texel c's centre sits at u = c
    vec2 c0 = floor(u);
    vec2 f = u - c0;
    // the footprint of a bilinear fetch at (c0 + 0.5) / hsize is texels c0 .. c0 + 1;
    // gather order: (0,1), (1,1), (1,0), (0,0)
    vec4 d4 = textureGather(depths, (c0 + 0.5) / hsize, 0);
#if UP_NEAREST_DEPTH && !UP_NORMALS
    // bilinear weights over the texels within UP_EDGE_TOL x depth of the pixel's (all
    // four on one surface: plain bilinear); none (a sliver): the nearest in depth alone
    vec4 e = abs(d4 - z);
    float m = min(min(e.x, e.y), min(e.z, e.w));
    // gather order (0,1), (1,1), (1,0), (0,0): the offset of the nearest texel
    vec2 q = e.w == m ? vec2(0.0) : e.z == m ? vec2(1.0, 0.0) : e.y == m ? vec2(1.0) : vec2(0.0, 1.0);
    vec4 w = vec4((1.0 - f.x) * f.y, f.x * f.y, f.x * (1.0 - f.y), (1.0 - f.x) * (1.0 - f.y))
             * step(e, vec4(UP_EDGE_TOL * z));
    float wsum = w.x + w.y + w.z + w.w;
    vec2 g = vec2(w.y + w.z, w.x + w.y) / max(wsum, 1e-6);   // as below
    return (c0 + 0.5 + (wsum > 1e-4 ? g : q)) / hsize;
#else
    vec3 r00 = ray0 + (float(UP_SCALE) * c0.x) * ray_dx + (float(UP_SCALE) * c0.y) * ray_dy;
    vec3 sx = float(UP_SCALE) * ray_dx, sy = float(UP_SCALE) * ray_dy;
#if UP_NORMALS
    // distance of each texel's point (ray * depth) to the pixel's tangent plane
    vec4 rn = vec4(dot(r00 + sy, n), dot(r00 + sx + sy, n), dot(r00 + sx, n), dot(r00, n));
    vec4 dist = (d4 * rn - dot(P, n)) / (UP_PLANE_TOL * z);
#else
    // depth alone: relative difference (neighbours on one surface differ by ~1 % even
    // on a floor at a grazing angle; a silhouette by far more)
    vec4 dist = (d4 - z) / (UP_DEPTH_TOL * z);
#endif
    vec4 fit = exp(-dist * dist);
    vec4 tap_bg = step(0.999 * far, d4);
    fit = z >= 0.999 * far ? tap_bg : fit * (1.0 - tap_bg);
    vec4 w = vec4((1.0 - f.x) * f.y, f.x * f.y, f.x * (1.0 - f.y), (1.0 - f.x) * (1.0 - f.y)) * fit;
    float wsum = w.x + w.y + w.z + w.w;
    // No texel fits (a sliver thinner than the grid): the best-fitting one alone.
    float m = max(max(fit.x, fit.y), max(fit.z, fit.w));
    vec4 best = step(m, fit);
    w = wsum > 1e-4 ? w : best;
    wsum = max(w.x + w.y + w.z + w.w, 1e-12);
    vec2 g = vec2(w.y + w.z, w.x + w.y) / wsum;   // mass on the right column, the top row
    return (c0 + 0.5 + g) / hsize;
#endif
}

vec4 upsample_effects(sampler2D values, sampler2D depths, ivec2 px, vec3 P, vec3 n, float z,
                      vec3 ray0, vec3 ray_dx, vec3 ray_dy, float far) {
    return texture(values, upsample_coord(depths, px, P, n, z, ray0, ray_dx, ray_dy, far));
}

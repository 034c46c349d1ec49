// Depth- and normal-aware upsampling of the half-resolution effects (AO, volumetric rgb)
// to a full-resolution pixel. The 2x2 half-resolution texels around the pixel are
// weighted bilinearly and by how well each texel's point lies on the pixel's surface:
// its distance to the pixel's tangent plane (which carries the pixel's normal), relative
// to UP_PLANE_TOL x depth, through a Gaussian. A texel on the far floor therefore gives
// nothing to a pixel of the box edge in front of it, and the reverse: no halo at
// silhouettes. A pixel none of whose texels fits (a sliver thinner than the grid) takes
// the best-fitting one.
//
// Cost (llvmpipe pays per fetch and per instruction): one textureGather of the
// half-resolution depth gives the four texels' depths; where all four are within
// UP_FAST_TOL of the pixel's depth (the inside of every surface, nearly every pixel:
// neighbours two pixels apart differ by ~1 % even on a floor seen at a grazing angle),
// the hardware's bilinear fetch of the values is the answer, and only pixels near a
// depth edge weigh and fetch the four texels one by one.
// Texel c stands for full-resolution pixel 2c (UP_SCALE = 2).

#ifndef UP_SCALE
#define UP_SCALE 2
#endif
#ifndef UP_PLANE_TOL
#define UP_PLANE_TOL 0.01
#endif
#define UP_FAST_TOL 0.03    // relative depth spread below which plain bilinear is used

// (ao, volumetric rgb) at full-resolution pixel px (view position P, normal n, linear
// depth z; background when z >= 0.999 far). The view ray (z = -1) of pixel q is
// ray0 + q.x ray_dx + q.y ray_dy: affine in the pixel for a perspective projection, so a
// texel's position costs no matrix product. values: linear filtering; depths: nearest.
vec4 upsample_effects(sampler2D values, sampler2D depths, ivec2 px, vec3 P, vec3 n, float z,
                      vec3 ray0, vec3 ray_dx, vec3 ray_dy, float far) {
    vec2 hsize = vec2(textureSize(depths, 0));
    // texel c's centre is where full-resolution pixel 2c's centre is
    vec2 uv = (vec2(px) / float(UP_SCALE) + 0.5) / hsize;
    vec4 d4 = textureGather(depths, uv, 0);
    // gather order: (0,1), (1,1), (1,0), (0,0) relative to the footprint's lower-left texel
    ivec2 c0 = ivec2(floor(vec2(px) / float(UP_SCALE)));
    vec2 f = vec2(px) / float(UP_SCALE) - vec2(c0);
    // Texel offsets of the footprint: it starts at floor(u - 0.5) in texel units, which
    // is c0 (f = 0 lands exactly on a centre: the second column/row has weight 0).
    const ivec2 offs[4] = ivec2[4](ivec2(0, 1), ivec2(1, 1), ivec2(1, 0), ivec2(0, 0));
    bool bg = z >= 0.999 * far;
    vec4 dd = abs(d4 - z);
    if (max(max(dd.x, dd.y), max(dd.z, dd.w)) < UP_FAST_TOL * z) return texture(values, uv);
    float fit[4];
    for (int i = 0; i < 4; ++i) {
        float d = d4[i];
        float ft;
        if (bg) {
            ft = d >= 0.999 * far ? 1.0 : 0.0;
        } else if (d >= 0.999 * far) {
            ft = 0.0;
        } else {
            vec2 q = vec2((c0 + offs[i]) * UP_SCALE);
            vec3 pt = (ray0 + q.x * ray_dx + q.y * ray_dy) * d;
            float r = dot(pt - P, n) / (UP_PLANE_TOL * z);
            ft = exp(-r * r);
        }
        fit[i] = ft;
    }
    ivec2 hi = ivec2(hsize) - 1;
    vec4 sum = vec4(0.0);
    float wsum = 0.0, best_fit = -1.0;
    vec4 best = vec4(1.0, 0.0, 0.0, 0.0);
    for (int i = 0; i < 4; ++i) {
        ivec2 o = offs[i];
        vec4 v = texelFetch(values, min(c0 + o, hi), 0);
        float bil = (o.x == 1 ? f.x : 1.0 - f.x) * (o.y == 1 ? f.y : 1.0 - f.y);
        if (fit[i] > best_fit) { best_fit = fit[i]; best = v; }
        sum += bil * fit[i] * v;
        wsum += bil * fit[i];
    }
    return wsum > 1e-4 ? sum / wsum : best;
}

// Temporal reprojection shared by the AO and volumetric accumulation.
//
// A pixel's surface point, moved into last frame's view (p_prev, n_prev), is looked up
// in last frame's history texels (the effects texel of common/pack.glsl) with bilinear
// weights over the 2x2 texels around it. A texel counts only if it saw the same
// surface: p_prev lies within TEMPORAL_PLANE_TOL x depth of that texel's tangent plane
// and the normals agree to TEMPORAL_NORMAL_COS. Anything else (a box that moved away,
// a surface coming out from behind another, the screen edge) is disocclusion, and the
// history there is rejected rather than smeared into a ghost.
// Needs: common/pack.glsl.

#ifndef TEMPORAL_PLANE_TOL
#define TEMPORAL_PLANE_TOL 0.03
#endif
#ifndef TEMPORAL_NORMAL_COS
#define TEMPORAL_NORMAL_COS 0.9
#endif

// Bilinear 2x2 history taps of the view-space point p_prev (last frame's view) with
// normal n_prev (ignored on the background: depth >= 0.999 far). scale: full-resolution pixels per history texel (texel c stands for
// full-resolution pixel c * scale). Returns the taps and their weights (0 where
// rejected); the weights sum to at most 1.
// prev_ray0 + q.x prev_ray_dx + q.y prev_ray_dy is last frame's view ray (z = -1) of
// full-resolution pixel q (affine: no matrix product per tap).
void temporal_taps(usampler2D hist, vec3 p_prev, vec3 n_prev, mat4 prev_proj, vec3 prev_ray0,
                   vec3 prev_ray_dx, vec3 prev_ray_dy, vec2 full_size, int scale, float far,
                   out uvec4 taps[4], out float w[4]) {
    vec4 clip = prev_proj * vec4(p_prev, 1.0);
    for (int i = 0; i < 4; ++i) { w[i] = 0.0; taps[i] = uvec4(0u); }
    if (clip.w <= 0.0) return;
    vec2 full = (clip.xy / clip.w * 0.5 + 0.5) * full_size;   // continuous full-res coords
    vec2 u = (full - 0.5) / float(scale);                     // texel c's centre at c
    ivec2 c0 = ivec2(floor(u));
    vec2 f = u - vec2(c0);
    ivec2 hi = textureSize(hist, 0) - 1;
    float z = -p_prev.z;
    for (int i = 0; i < 4; ++i) {
        ivec2 o = ivec2(i & 1, i >> 1);
        ivec2 c = c0 + o;
        if (any(lessThan(c, ivec2(0))) || any(greaterThan(c, hi))) continue;
        float bil = (o.x == 1 ? f.x : 1.0 - f.x) * (o.y == 1 ? f.y : 1.0 - f.y);
        uvec4 t = texelFetch(hist, c, 0);
        float d = unpack_depth(t);
        vec3 n = unpack_normal(t.w);
        vec2 q = vec2(c * scale);
        vec3 p = (prev_ray0 + q.x * prev_ray_dx + q.y * prev_ray_dy) * d;
        bool same;
        if (z >= 0.999 * far)        // background (volumetric beams before the sky): depth alone
            same = d >= 0.999 * far;
        else
            same = d > 0.0 && d < 0.999 * far && abs(dot(p_prev - p, n)) < TEMPORAL_PLANE_TOL * z
                   && dot(n, n_prev) > TEMPORAL_NORMAL_COS;
        taps[i] = t;
        w[i] = same ? bil : 0.0;
    }
}

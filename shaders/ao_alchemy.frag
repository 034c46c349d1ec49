// Alchemy ambient obscurance (McGuire et al. 2011; the seed report, eq. 1):
//
//   A = max(0, 1 - 2 sigma / s * sum_i max(0, v_i . n + z_C beta) / (v_i . v_i + epsilon))^k
//
// v_i = P_i - C from the shaded point C to the i-th sample P_i, the view-space point
// seen at a pixel drawn from the disc of world radius r projected to the screen; only
// samples inside the ball of radius r count. z_C is C's view-space z, which is
// negative (-linear depth), so "+ z_C beta" *subtracts* beta * depth: the bias grows
// with distance like the depth error, and stops flat surfaces occluding themselves.
// Constants are #defines injected from RenderSettings (engine/gl/passes/ao.py):
// AO_SAMPLES (s), AO_SIGMA, AO_BETA, AO_EPSILON, AO_CONTRAST (k), AO_RADIUS (r),
// AO_PATTERN (0: the seed's independent samples, 1: stratified; RenderSettings.ao_pattern).
// Both draw every random number from the seed's chained fract(sin) sequence seeded by
// the pixel position, so the noise is a pure function of the pixel (stationary).
//
// AO_SCALE 2 (the reduced-resolution pipeline): one fragment per 2x2 block, standing for
// full-resolution pixel 2 * fragment (its depth, normal and sample disc, in full-res
// pixels); it writes the effects texel (common/pack.glsl) for the half-resolution blur
// and the depth into effects_depth (for the upsample); with AO_WRITE_VALUES (no blur)
// also the effects values (ao, 0, 0, 0) themselves. With AO_TEMPORAL the pixel's seed is
// shifted every frame (u_seed_shift) and the result is blended with last frame's
// reprojected history (common/temporal.glsl): the texel's second half then holds the
// history length k, and the blend weight of this frame is 1 / min(k, AO_TEMPORAL_N).
#ifndef AO_SCALE
#define AO_SCALE 1
#endif
#ifndef AO_WRITE_VALUES
#define AO_WRITE_VALUES 0
#endif
// AO_CLEAR_VL (RenderSettings.vl_unlit_from_ao, with AO_WRITE_VALUES): the values go to
// the volumetric accumulation's effects values, which then only adds the light where a
// volume was marched, and this texel's volumetric history is written empty (depth 0),
// as the accumulation's draw over the unlit texels wrote it.
#ifndef AO_CLEAR_VL
#define AO_CLEAR_VL 0
#endif
#ifndef AO_TEMPORAL
#define AO_TEMPORAL 0
#endif
// AO_FIRST_K (RenderSettings.ao_fresh_frames, on a frame without history): the history
// length this frame's estimate counts for (its AO_SAMPLES are that many frames' worth).
// AO_SAME_VIEW (RenderSettings.temporal_same_view, on a frame whose camera did not move):
// the history is this texel's own (common/temporal.glsl, temporal_weight_same).
#ifndef AO_SAME_VIEW
#define AO_SAME_VIEW 0
#endif
// AO_STRAIGHT (RenderSettings.ao_straight): the estimator's loop without `continue`
// (llvmpipe keeps masks for a loop that can continue): each sample's term times 0 or 1.
#ifndef AO_STRAIGHT
#define AO_STRAIGHT 0
#endif
#ifndef AO_FIRST_K
#define AO_FIRST_K 1
#endif
// AO_SPIRAL_STEP (RenderSettings.ao_spiral_step, stratified pattern): each sample's
// direction is the last one's turned by the golden angle (a constant rotation: four
// multiply-adds) instead of a cosine and a sine of its own angle; the same directions to
// float rounding. llvmpipe evaluates every sine and cosine as a long polynomial.
#ifndef AO_SPIRAL_STEP
#define AO_SPIRAL_STEP 0
#endif
#define AO_GOLDEN_TURN 3.88322207745   // 2 pi x 0.61803398875, the spiral's step
#include "common/camera.glsl"
#include "common/random.glsl"
#if AO_SCALE > 1
#include "common/pack.glsl"
#include "common/temporal.glsl"
// The view ray (z = -1) of full-resolution pixel q is affine in q: no matrix product
// per sample (the full-resolution path keeps the inverse projection, bit for bit).
uniform vec3 u_ray0;
uniform vec3 u_ray_dx;
uniform vec3 u_ray_dy;
#define AO_VIEW_POS(q, d) ((u_ray0 + float((q).x) * u_ray_dx + float((q).y) * u_ray_dy) * (d))
#else
#define AO_VIEW_POS(q, d) camera_view_position(q, d, u_size, u_inv_proj)
#endif

uniform sampler2D u_depth;
uniform sampler2D u_normal;
uniform mat4 u_inv_proj;
uniform vec2 u_size;
uniform float u_proj_scale;   // pixels per metre at depth 1: proj[1][1] * h / 2
uniform float u_far;

#if AO_SCALE == 1
out float f_ao;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    float depth = texelFetch(u_depth, px, 0).r;
    if (depth >= 0.999 * u_far) { f_ao = 1.0; return; }   // background: nothing to occlude
    vec3 C = camera_view_position(px, depth, u_size, u_inv_proj);
    vec3 n = texelFetch(u_normal, px, 0).xyz;
    vec2 a = gl_FragCoord.xy;                         // seed: the pixel position
#else
layout(location = 0) out uvec4 f_pack;
layout(location = 1) out float f_depth;   // effects_depth: the upsample gathers it
#if AO_WRITE_VALUES
layout(location = 2) out vec4 f_value;    // effects values (ao, 0, 0, 0): no blur runs
#if AO_CLEAR_VL
layout(location = 3) out uvec4 f_vl_history;
#endif
#endif
uniform vec2 u_seed_shift;         // per-frame shift of the seed's input (0 without temporal)
#if AO_TEMPORAL
uniform usampler2D u_history;      // last frame's effects texels (depth 0: no history)
uniform mat4 u_inv_view;
uniform mat4 u_prev_view;
uniform mat4 u_prev_proj;
uniform vec3 u_prev_ray0;
uniform vec3 u_prev_ray_dx;
uniform vec3 u_prev_ray_dy;
uniform float u_prev_far;
uniform int u_has_history;         // 0: first frame, cut, resize or reload
#endif

float ao_estimate(ivec2 px, float depth, vec3 C, vec3 n, vec2 a);

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy) * AO_SCALE;    // the full-res pixel this texel stands for
    float depth = texelFetch(u_depth, px, 0).r;
    vec3 n = texelFetch(u_normal, px, 0).xyz;
    f_depth = depth;
    if (depth >= 0.999 * u_far) {                     // background: nothing to occlude
        f_pack = pack_effects(depth, 1.0, vec3(0.0), n);
#if AO_CLEAR_VL
        f_vl_history = uvec4(0u);
#endif
#if AO_WRITE_VALUES
        f_value = vec4(1.0, 0.0, 0.0, 0.0);
#endif
        return;
    }
    vec3 C = AO_VIEW_POS(px, depth);
    float ao = ao_estimate(px, depth, C, n, gl_FragCoord.xy + u_seed_shift);
    float k = float(AO_FIRST_K);
#if AO_TEMPORAL
    if (u_has_history != 0) {
#if AO_SAME_VIEW
    // the camera did not move: this texel's own history (common/temporal.glsl)
    uvec4 th;
    float wsum = temporal_weight_same(u_history, ivec2(gl_FragCoord.xy), C, n, u_prev_far, th);
    vec2 t0 = pk_unhalf2x16(th.y);
    float hist = t0.x, hk = t0.y * wsum;
#else
    vec3 pw = (u_inv_view * vec4(C, 1.0)).xyz;
    vec3 p_prev = (u_prev_view * vec4(pw, 1.0)).xyz;
    vec3 n_prev = mat3(u_prev_view) * (mat3(u_inv_view) * n);
    uvec4 g1, g2;
    vec4 w = temporal_weights(u_history, p_prev, n_prev, u_prev_proj, u_prev_ray0, u_prev_ray_dx,
                              u_prev_ray_dy, u_size, AO_SCALE, u_prev_far, g1, g2);
    vec2 t0 = pk_unhalf2x16(g1.x), t1 = pk_unhalf2x16(g1.y);
    vec2 t2 = pk_unhalf2x16(g1.z), t3 = pk_unhalf2x16(g1.w);
    float wsum = w.x + w.y + w.z + w.w;
    // (ao, history length) of the accepted texels; a partly rejected neighbourhood keeps
    // proportionally less of its history (k = 1: this frame alone)
    float hist = dot(w, vec4(t0.x, t1.x, t2.x, t3.x)) / max(wsum, 1e-6);
    float hk = dot(w, vec4(t0.y, t1.y, t2.y, t3.y)) / max(wsum, 1e-6);
#endif
    k = min(hk * min(1.0, wsum / 0.75), float(AO_TEMPORAL_N - 1)) + 1.0;
    ao = mix(hist, ao, 1.0 / k);
    }
#endif
    f_pack = pack_effects(depth, ao, vec3(k, 0.0, 0.0), n);
#if AO_CLEAR_VL
    f_vl_history = uvec4(0u);
#endif
#if AO_WRITE_VALUES
    f_value = vec4(ao, 0.0, 0.0, 0.0);
#endif
}

float ao_estimate(ivec2 px, float depth, vec3 C, vec3 n, vec2 a) {
    if (AO_SAMPLES == 0) return 1.0;                  // AO off: the texel carries depth, normal
#endif
    float z_c = -depth;

    float r_px = AO_RADIUS * u_proj_scale / depth;   // disc radius on screen
    ivec2 hi = ivec2(u_size) - 1;
    float sum = 0.0;
    float rot = 0.0;                                  // stratified: the pixel's spiral rotation
    vec2 dir = vec2(1.0, 0.0);                        // AO_SPIRAL_STEP: this sample's direction
    for (int i = 0; i < AO_SAMPLES; ++i) {
        vec2 x = seed_random2(a);
        a = x;                                        // next sample seeded by these two
#if AO_PATTERN == 0
        // seed: every sample independent, uniform over the disc's area
        float rad = r_px * sqrt(x.x);
        float ang = 6.28318530718 * x.y;
#else
        // stratified: sample i is jittered (x.x) inside the i-th of s equal-area annuli
        // and placed on a golden-angle spiral that the pixel's first value rotates.
        // Each sample is still uniform over its annulus, so the estimator's expectation
        // is unchanged; only the variance drops.
        if (i == 0) rot = x.y;
        float rad = r_px * sqrt((float(i) + x.x) / float(AO_SAMPLES));
#if AO_SPIRAL_STEP
        if (i == 0) {
            dir = vec2(cos(6.28318530718 * rot), sin(6.28318530718 * rot));
        } else {
            dir = vec2(dir.x * cos(AO_GOLDEN_TURN) - dir.y * sin(AO_GOLDEN_TURN),
                       dir.y * cos(AO_GOLDEN_TURN) + dir.x * sin(AO_GOLDEN_TURN));
        }
        vec2 d = dir;
#else
        float ang = 6.28318530718 * (float(i) * 0.61803398875 + rot);
#endif
#endif
#if AO_PATTERN == 0 || !AO_SPIRAL_STEP
        vec2 d = vec2(cos(ang), sin(ang));
#endif
        ivec2 q = px + ivec2(round(rad * d));
#if AO_STRAIGHT
        // the same sum without a branch: a sample off screen or outside the ball adds
        // 0 times its term (finite: vv + epsilon > 0), its fetch clamped to the screen
        float keep = float(all(greaterThanEqual(q, ivec2(0))) && all(lessThanEqual(q, hi)));
        q = clamp(q, ivec2(0), hi);
        vec3 v = AO_VIEW_POS(q, texelFetch(u_depth, q, 0).r) - C;
        float vv = dot(v, v);
        keep *= float(vv <= AO_RADIUS * AO_RADIUS);
        sum += keep * (max(0.0, dot(v, n) + z_c * AO_BETA) / (vv + AO_EPSILON));
#else
        // Off-screen samples carry no information; they count as unoccluded.
        if (any(lessThan(q, ivec2(0))) || any(greaterThan(q, hi))) continue;
        vec3 v = AO_VIEW_POS(q, texelFetch(u_depth, q, 0).r) - C;
        float vv = dot(v, v);
        if (vv > AO_RADIUS * AO_RADIUS) continue;     // outside the ball of radius r
        sum += max(0.0, dot(v, n) + z_c * AO_BETA) / (vv + AO_EPSILON);
#endif
    }
#if AO_SCALE == 1
    f_ao = pow(max(0.0, 1.0 - 2.0 * AO_SIGMA / float(AO_SAMPLES) * sum), AO_CONTRAST);
#else
    return pow(max(0.0, 1.0 - 2.0 * AO_SIGMA / float(max(AO_SAMPLES, 1)) * sum), AO_CONTRAST);
#endif
}

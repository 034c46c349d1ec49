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
#include "common/camera.glsl"
#include "common/random.glsl"

uniform sampler2D u_depth;
uniform sampler2D u_normal;
uniform mat4 u_inv_proj;
uniform vec2 u_size;
uniform float u_proj_scale;   // pixels per metre at depth 1: proj[1][1] * h / 2
uniform float u_far;

out float f_ao;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    float depth = texelFetch(u_depth, px, 0).r;
    if (depth >= 0.999 * u_far) { f_ao = 1.0; return; }   // background: nothing to occlude
    vec3 C = camera_view_position(px, depth, u_size, u_inv_proj);
    vec3 n = texelFetch(u_normal, px, 0).xyz;
    float z_c = -depth;

    float r_px = AO_RADIUS * u_proj_scale / depth;   // disc radius on screen
    ivec2 hi = ivec2(u_size) - 1;
    vec2 a = gl_FragCoord.xy;                         // seed: the pixel position
    float sum = 0.0;
    float rot = 0.0;                                  // stratified: the pixel's spiral rotation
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
        float ang = 6.28318530718 * (float(i) * 0.61803398875 + rot);
#endif
        ivec2 q = px + ivec2(round(rad * vec2(cos(ang), sin(ang))));
        // Off-screen samples carry no information; they count as unoccluded.
        if (any(lessThan(q, ivec2(0))) || any(greaterThan(q, hi))) continue;
        vec3 v = camera_view_position(q, texelFetch(u_depth, q, 0).r, u_size, u_inv_proj) - C;
        float vv = dot(v, v);
        if (vv > AO_RADIUS * AO_RADIUS) continue;     // outside the ball of radius r
        sum += max(0.0, dot(v, n) + z_c * AO_BETA) / (vv + AO_EPSILON);
    }
    f_ao = pow(max(0.0, 1.0 - 2.0 * AO_SIGMA / float(AO_SAMPLES) * sum), AO_CONTRAST);
}

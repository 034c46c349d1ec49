// Volumetric spotlight: single scattering along the view ray, one light per draw,
// added into the HDR target "volumetric_raw" (and the number of samples taken into
// "volumetric_count"). The integral, per unit light colour, is
//   L = sigma_s int_{t0}^{t1} I A(theta) D(d) V p(cos_s) exp(-sigma_t (t + d)) dt
// (see engine/volumetric_ref.py, its numpy reference). Everything is evaluated in the
// light's frame (apex at the origin, axis +z), as in cone.glsl.
//
// VL_METHOD selects the estimator, so that the benchmark compares variants of one
// shader:
//   0 naive:        VL_STEPS uniform midpoints from the camera to the depth buffer
//   1 clipped:      VL_STEPS uniform midpoints on the ray's segment inside the lit volume
//   2 jittered:     the seed's method: the clipped segment, randomised step sizes
//                   (stratified jitter) and a budget that adapts to the segment length
//   3 equiangular:  the clipped segment sampled in proportion to 1/(d^2 + 1)
//                   (equi-angular, Kulla & Fajardo 2012) on a randomly shifted grid of
//                   strata, with a budget from the angle the segment subtends at the lamp
// Other defines (injected from RenderSettings by engine/gl/passes/volumetric.py):
//   VL_STEPS, VL_MIN_STEPS  step budget (max and min samples per pixel per light)
//   VL_SCALE                1 full resolution, 2 half resolution
//   VL_FALLOFF              0 the game's windowed 1/(d^2+1), 1 plain 1/(d^2+1),
//                           2 plain 1/d^2 (test switches for the closed form)
//   VL_SHADOWS, VL_PHASE_HG, VL_EXTINCTION  features (0/1)
//   VL_TEMPORAL             1: shift the hash input by u_seed_shift every frame, so that
//                           temporal accumulation averages different sample patterns
// Alpha of the first output: 1 per light drawn with u_moved (a light that moved since
// last frame, or, with u_flag_only, where one was last frame), which makes the temporal
// accumulation drop its history there. VL_COUNT 1 (RenderSettings.stats): a second
// output, x = samples taken, y = the same flag.
#ifndef VL_TEMPORAL
#define VL_TEMPORAL 0
#endif
#include "common/camera.glsl"
#include "common/cone.glsl"
#include "common/shadow.glsl"
#include "common/random.glsl"
#include "common/phase.glsl"
#include "common/vl_sampling.glsl"

#define VL_NAIVE 0
#define VL_CLIPPED 1
#define VL_JITTERED 2
#define VL_EQUIANGULAR 3

// Seed generator parameters: k grows per step and with the distance to the cone, so
// the strata of one pixel get different offsets and the pattern changes as the lamp
// moves; the time shift of the hash input makes the grain move like dust in the air.
#define VL_K_STEP 13.7137
#define VL_K_DIST 3.1415
#define VL_NOISE_SPEED vec2(0.6180339, 0.4142136)
#define VL_NOISE_SHIFT 97.0
// 1/d^2 is infinite at the apex; the pure inverse-square test switch keeps rays away.
#define VL_MIN_D2 1e-8

#if VL_FALLOFF == 2
#define VL_SOFT 0.0
#else
#define VL_SOFT 1.0
#endif

uniform sampler2D u_depth;            // full-resolution linear view depth (metres)
uniform sampler2DShadow u_shadow_map;
uniform mat4 u_inv_proj;
uniform mat4 u_inv_view;
uniform mat4 u_light_view_proj;
uniform vec2 u_depth_size;            // full-resolution size (pixels)
uniform vec3 u_eye;                   // world
uniform vec3 u_light_pos;             // world
uniform vec3 u_light_axis;            // world, unit
uniform float u_cos_outer;
uniform float u_cos_inner;
uniform float u_sin_outer;
uniform float u_range;
uniform float u_intensity;
uniform vec3 u_color;
uniform float u_density;
uniform float u_extinction;
uniform float u_phase_g;
uniform float u_time;
uniform float u_moved;                // 1: this light moved since last frame
uniform int u_flag_only;              // 1: only flag the pixels (a light's old pose)
#if VL_TEMPORAL
uniform vec2 u_seed_shift;
#endif

#ifndef VL_COUNT
#define VL_COUNT 1
#endif
layout(location = 0) out vec4 f_scatter;
#if VL_COUNT
layout(location = 1) out vec4 f_count;
#endif

// Integrand per unit density at ray parameter t (x_l = o_l + t d_l, light frame).
float vl_integrand(float t, vec3 o_l, vec3 d_l, vec3 dir_w) {
    vec3 x = o_l + t * d_l;
    float d2 = dot(x, x);
    float d = sqrt(d2);
    float cos_t = d > 0.0 ? x.z / d : 1.0;
    float a = cone_angular_falloff(cos_t, u_cos_outer, u_cos_inner);
#if VL_FALLOFF == 0
    float D = cone_distance_falloff(d, u_range);
#elif VL_FALLOFF == 1
    float D = d <= u_range ? 1.0 / (d2 + 1.0) : 0.0;
#else
    float D = d <= u_range ? 1.0 / max(d2, VL_MIN_D2) : 0.0;
#endif
    float f = u_intensity * a * D;
    if (f <= 0.0) return 0.0;   // outside the lit volume: no shadow lookup
    float cos_s = d > 0.0 ? -dot(d_l, x) / d : 1.0;
#if VL_PHASE_HG
    f *= phase_hg(cos_s, u_phase_g);
#else
    f *= phase_isotropic();
#endif
#if VL_EXTINCTION
    f *= exp(-u_extinction * (t + d));   // camera -> x and x -> lamp
#endif
#if VL_SHADOWS
    f *= shadow_visibility(u_shadow_map, u_light_view_proj, u_eye + t * dir_w);
#endif
    return f;
}

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy) * VL_SCALE;   // full-res texel this pixel stands for
    float depth = texelFetch(u_depth, px, 0).r;
    vec3 ray_v = camera_view_ray(camera_pixel_ndc(px, u_depth_size), u_inv_proj);  // z = -1
    float len_v = length(ray_v);
    float t_max = depth * len_v;                    // linear depth -> distance along the ray
    vec3 dir_w = normalize(mat3(u_inv_view) * (ray_v / len_v));
    mat3 B = cone_basis(u_light_axis);
    vec3 o_l = B * (u_eye - u_light_pos);
    vec3 d_l = B * dir_w;

    float sum = 0.0;
    int n = 0;
    vec2 hash_in = gl_FragCoord.xy + VL_NOISE_SHIFT * fract(u_time * VL_NOISE_SPEED);
#if VL_TEMPORAL
    hash_in += u_seed_shift;
#endif
    float t0, t1;
    bool hit = cone_ray_segment_local(o_l, d_l, u_cos_outer, u_range, t_max, t0, t1);
    if (u_flag_only != 0) {
        if (!hit) discard;
        f_scatter = vec4(0.0, 0.0, 0.0, 1.0);
#if VL_COUNT
        f_count = vec4(0.0, 1.0, 0.0, 0.0);
#endif
        return;
    }

#if VL_METHOD == VL_NAIVE
    n = VL_STEPS;
    float dt = t_max / float(n);
    for (int i = 0; i < n; ++i)
        sum += vl_integrand((float(i) + 0.5) * dt, o_l, d_l, dir_w);
    sum *= dt;
#else
    if (!hit) discard;
#if VL_METHOD == VL_CLIPPED
    n = VL_STEPS;
    float dt = (t1 - t0) / float(n);
    for (int i = 0; i < n; ++i)
        sum += vl_integrand(t0 + (float(i) + 0.5) * dt, o_l, d_l, dir_w);
    sum *= dt;
#elif VL_METHOD == VL_JITTERED
    n = vl_budget_length(t1 - t0, u_range, u_sin_outer);
    float dt = (t1 - t0) / float(n);
    for (int i = 0; i < n; ++i) {
        float xi = seed_random(hash_in, RANDOM_K1 + VL_K_STEP * float(i) + VL_K_DIST * t0);
        sum += vl_integrand(t0 + (float(i) + xi) * dt, o_l, d_l, dir_w);
    }
    sum *= dt;
#elif VL_METHOD == VL_EQUIANGULAR
    float tc = -dot(o_l, d_l);
    vec3 perp = o_l + tc * d_l;
    float hp = max(sqrt(dot(perp, perp) + VL_SOFT), 1e-4);
    float th_a = atan(t0 - tc, hp);
    float th_b = atan(t1 - tc, hp);
    float dth = th_b - th_a;
    n = vl_budget_angle(dth);
    // One random rotation of the stratum grid per pixel (Cranley-Patterson) instead of a
    // jitter per stratum: after the equi-angular map the integrand is smooth and ~0 at
    // both ends of a segment that leaves through the cone's side or range (smoothstep
    // and window), where a shifted grid has the midpoint rule's O(1/n^2) error; shadow
    // edges still get unbiased noise rather than bands, moving with time as above.
    float xi = seed_random(hash_in, RANDOM_K1 + VL_K_DIST * t0);
    for (int i = 0; i < n; ++i) {
        float t = vl_equiangular_t(tc, hp, th_a + (float(i) + xi) / float(n) * dth);
        t = clamp(t, t0, t1);                       // tan() rounding at the ends
        vec3 x = o_l + t * d_l;
        // f / pdf with pdf = hp / (dth (hp^2 + (t - tc)^2)) and hp^2 + (t-tc)^2 = d^2 + e
        sum += vl_integrand(t, o_l, d_l, dir_w) * (dot(x, x) + VL_SOFT);
    }
    sum *= dth / (float(n) * hp);
#else
#error unknown VL_METHOD
#endif
#endif
    f_scatter = vec4(u_color * (u_density * sum), u_moved);
#if VL_COUNT
    f_count = vec4(float(n), u_moved, 0.0, 0.0);
#endif
}

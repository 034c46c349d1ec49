// Deferred spotlight: direct = colour * E(x) * max(0, n.l) * shadow, added into the
// HDR target. E(x) = I * A * D comes from common/cone.glsl (the mirror of engine/cone.py),
// evaluated in the light's frame (apex at the origin) so large coordinates do not cancel.
// Second output (target "shadow"): x += visibility, y += 1 for points inside the cone,
// so x / y is the shadow-map visibility where one light covers a pixel. SPOT_STATS 0
// (RenderSettings.stats off): no second output, one blended target less per
// fragment (the game never reads it; `umbra render --view shadow` and tests do).
#ifndef SPOT_STATS
#define SPOT_STATS 1
#endif
// SHADOW_GATHER 1 (RenderSettings.shadow_gather, with SHADOW_PCF 1): the 3x3 PCF from
// four comparison gathers (common/shadow.glsl), the same visibility.
#ifndef SHADOW_GATHER
#define SHADOW_GATHER 0
#endif
// DIRECT_SCALE 2 (RenderSettings.direct_scale): one fragment per texel of the effects'
// half-resolution grid, standing for full-resolution pixel 2 x texel (as the AO's), which
// the resolve upsamples; u_size stays the full resolution.
#ifndef DIRECT_SCALE
#define DIRECT_SCALE 1
#endif
#include "common/camera.glsl"
#include "common/cone.glsl"
#include "common/shadow.glsl"
#include "common/spot_light.glsl"

uniform sampler2D u_depth;
uniform sampler2D u_normal;
uniform sampler2DShadow u_shadow_map;
uniform mat4 u_inv_proj;
uniform mat4 u_inv_view;
uniform mat4 u_light_view_proj;
uniform vec2 u_size;
uniform float u_far;
uniform vec3 u_light_pos;     // view space
uniform vec3 u_light_axis;    // view space, unit
uniform float u_cos_outer;
uniform float u_cos_inner;
uniform float u_range;
uniform float u_intensity;
uniform vec3 u_color;
uniform float u_texel_angle;  // shadow-map texel size at distance 1 from the apex

layout(location = 0) out vec4 f_direct;
#if SPOT_STATS
layout(location = 1) out vec4 f_shadow;
#endif

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy) * DIRECT_SCALE;
    float depth = texelFetch(u_depth, px, 0).r;
    if (depth >= 0.999 * u_far) discard;
    vec3 P = camera_view_position(px, depth, u_size, u_inv_proj);
    vec3 n = texelFetch(u_normal, px, 0).xyz;
    vec3 Pn;
    float exposure;
    float e = spot_unshadowed(P, n, u_light_pos, u_light_axis, u_cos_outer, u_cos_inner,
                              u_range, u_intensity, u_texel_angle, Pn, exposure);
    if (exposure <= 0.0) discard;    // inside the bounding cone but outside the lit volume
    vec3 Pw = (u_inv_view * vec4(Pn, 1.0)).xyz;
#if SHADOW_GATHER && SHADOW_PCF == 1
    float vis = shadow_visibility_pcf_gather(u_shadow_map, u_light_view_proj, Pw);
#else
    float vis = shadow_visibility_pcf(u_shadow_map, u_light_view_proj, Pw, SHADOW_PCF);
#endif
    f_direct = vec4(u_color * (e * vis), 0.0);
#if SPOT_STATS
    f_shadow = vec4(vis, 1.0, 0.0, 0.0);
#endif
}

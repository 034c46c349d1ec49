// Spotlight shadow-map lookups. A shadow map is a depth24 texture with comparison
// enabled (sampler2DShadow, LINEAR filter => every tap is already a 2x2 bilinear PCF),
// rendered from the spotlight's apex with matrix light_view_proj. Slope-scaled bias is
// applied when the map is rendered (polygon offset); callers on a surface also push the
// point along its normal by about a texel (see spot_deferred.frag) so lit floors do not
// self-shadow at grazing light.

#ifndef SHADOW_DEPTH_BIAS
#define SHADOW_DEPTH_BIAS 0.00002   // window-space depth; the slope-scaled part is in the map
#endif

// Shadow-map coordinates (uv, window depth) of world point p; w <= 0 means behind the apex.
vec4 shadow_coords(mat4 light_view_proj, vec3 p_world) {
    vec4 c = light_view_proj * vec4(p_world, 1.0);
    if (c.w <= 0.0) return vec4(0.0, 0.0, 0.0, -1.0);
    return vec4(c.xyz / c.w * 0.5 + 0.5, 1.0);
}

// Fraction of the light reaching p_world (1 = lit), one filtered tap: cheap enough to
// call per sample of a volumetric march. Points outside the map's frustum are outside
// the cone, where the caller's falloff is 0 anyway: report them lit.
float shadow_visibility(sampler2DShadow map, mat4 light_view_proj, vec3 p_world) {
    vec4 s = shadow_coords(light_view_proj, p_world);
    if (s.w < 0.0 || any(lessThan(s.xy, vec2(0.0))) || any(greaterThan(s.xy, vec2(1.0))) || s.z >= 1.0)
        return 1.0;
    return texture(map, vec3(s.xy, s.z - SHADOW_DEPTH_BIAS));
}

// Soft lookup: (2 radius + 1)^2 bilinear taps one texel apart (radius 0 = one tap).
float shadow_visibility_pcf(sampler2DShadow map, mat4 light_view_proj, vec3 p_world, int radius) {
    vec4 s = shadow_coords(light_view_proj, p_world);
    if (s.w < 0.0 || any(lessThan(s.xy, vec2(0.0))) || any(greaterThan(s.xy, vec2(1.0))) || s.z >= 1.0)
        return 1.0;
    vec2 texel = 1.0 / vec2(textureSize(map, 0));
    float sum = 0.0;
    for (int j = -radius; j <= radius; ++j)
        for (int i = -radius; i <= radius; ++i)
            sum += texture(map, vec3(s.xy + vec2(i, j) * texel, s.z - SHADOW_DEPTH_BIAS));
    float n = float(2 * radius + 1);
    return sum / (n * n);
}

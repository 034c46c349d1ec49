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

// The same soft lookup at radius 1 from four comparison gathers instead of nine
// filtered taps (RenderSettings.shadow_gather). Nine bilinear taps one texel apart put
// separable weights (1 - f, 1, 1, f) on the 4x4 texels around the point (f: its
// bilinear fraction), so four gathers of those texels' comparisons, weighted so, give
// the same visibility (llvmpipe pays per texture call, and each filtered tap already
// compares four texels).
float shadow_visibility_pcf_gather(sampler2DShadow map, mat4 light_view_proj, vec3 p_world) {
    vec4 s = shadow_coords(light_view_proj, p_world);
    if (s.w < 0.0 || any(lessThan(s.xy, vec2(0.0))) || any(greaterThan(s.xy, vec2(1.0))) || s.z >= 1.0)
        return 1.0;
    vec2 size = vec2(textureSize(map, 0));
    vec2 u = s.xy * size - 0.5;
    vec2 b = floor(u);              // the centre tap's lower-left texel
    vec2 f = u - b;
    float ref = s.z - SHADOW_DEPTH_BIAS;
    // each gather at the corner shared by its 2x2 texels (no rounding picks a neighbour);
    // gather order: (0,1), (1,1), (1,0), (0,0)
    vec4 g00 = textureGather(map, b / size, ref);                        // texels b-1, b
    vec4 g10 = textureGather(map, (b + vec2(2.0, 0.0)) / size, ref);     // x: b+1, b+2
    vec4 g01 = textureGather(map, (b + vec2(0.0, 2.0)) / size, ref);     // y: b+1, b+2
    vec4 g11 = textureGather(map, (b + 2.0) / size, ref);
    vec2 lo = 1.0 - f;               // weight of the outer texel on the low side; high: f
    vec4 wx0 = vec4(lo.x, 1.0, 1.0, lo.x);   // columns b-1, b, b, b-1 in gather order
    vec4 wx1 = vec4(1.0, f.x, f.x, 1.0);     // columns b+1, b+2, b+2, b+1
    vec4 wy0 = vec4(1.0, 1.0, lo.y, lo.y);   // rows b, b, b-1, b-1
    vec4 wy1 = vec4(f.y, f.y, 1.0, 1.0);     // rows b+2, b+2, b+1, b+1
    float sum = dot(g00, wx0 * wy0) + dot(g10, wx1 * wy0) + dot(g01, wx0 * wy1) + dot(g11, wx1 * wy1);
    return sum / 9.0;
}

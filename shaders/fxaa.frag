// FXAA-style anti-aliasing of the tone-mapped image (after Lottes' "FXAA" 2009-2011,
// its cheapest variant): estimate the local edge direction from the luma of four
// diagonal half-texel taps, then average along that direction. Two averages are
// formed, over a short span (two taps) and a long one (four taps); the long one is
// kept unless its luma leaves the local luma range (it crossed into another edge).
// Pixels whose local contrast is below FXAA_EDGE_MIN or FXAA_EDGE_REL x the local
// maximum are left as they are (straight-line: the result is selected, not branched).
// The source is sampled with linear filtering, so each tap is a 2x2 average.

uniform sampler2D u_src;   // "ldr": sRGB-encoded RGBA8, linear filtering

out vec4 f_color;

float fxaa_luma(vec3 c) { return dot(c, vec3(0.299, 0.587, 0.114)); }

void main() {
    vec2 texel = 1.0 / vec2(textureSize(u_src, 0));
    vec2 uv = gl_FragCoord.xy * texel;
    vec3 rgb_m = texture(u_src, uv).rgb;
    float nw = fxaa_luma(texture(u_src, uv + vec2(-0.5, -0.5) * texel).rgb);
    float ne = fxaa_luma(texture(u_src, uv + vec2(0.5, -0.5) * texel).rgb);
    float sw = fxaa_luma(texture(u_src, uv + vec2(-0.5, 0.5) * texel).rgb);
    float se = fxaa_luma(texture(u_src, uv + vec2(0.5, 0.5) * texel).rgb);
    float m = fxaa_luma(rgb_m);
    float lo = min(m, min(min(nw, ne), min(sw, se)));
    float hi = max(m, max(max(nw, ne), max(sw, se)));
    // Edge direction: the luma gradient turned by 90 degrees.
    vec2 dir = vec2(-((nw + ne) - (sw + se)), (nw + sw) - (ne + se));
    float reduce = max((nw + ne + sw + se) * (0.25 * FXAA_REDUCE_MUL), FXAA_REDUCE_MIN);
    float scale = 1.0 / (min(abs(dir.x), abs(dir.y)) + reduce);
    dir = clamp(dir * scale, vec2(-FXAA_SPAN_MAX), vec2(FXAA_SPAN_MAX)) * texel;
    vec3 a = 0.5 * (texture(u_src, uv + dir * (1.0 / 3.0 - 0.5)).rgb
                  + texture(u_src, uv + dir * (2.0 / 3.0 - 0.5)).rgb);
    vec3 b = 0.5 * a + 0.25 * (texture(u_src, uv - 0.5 * dir).rgb + texture(u_src, uv + 0.5 * dir).rgb);
    float lb = fxaa_luma(b);
    vec3 aa = (lb < lo || lb > hi) ? a : b;
    bool edge = hi - lo >= max(FXAA_EDGE_MIN, hi * FXAA_EDGE_REL);
    f_color = vec4(edge ? aa : rgb_m, 1.0);
}

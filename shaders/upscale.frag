// The window pass: the 3D view (u_src, the renderer's final image at its internal size)
// brought to the window's size. It writes every pixel, so the window is not cleared
// (llvmpipe pays per window pixel for every pass; the HUD is blended after it, only on
// its tiles: game/view/overlay.py).
//
// UPSCALE_MODE 0: copy (the sizes are equal; one texelFetch).
//              1: stretch (one bilinear fetch: the old upscale, kept for the benchmark).
//              2: sharp, edge-aware (EASU-like, few taps): the 2x2 source texels around
//                 the pixel come from three textureGathers (R, G, B; on llvmpipe three
//                 gathers cost less than one bilinear fetch). Their luma's gradient
//                 against its range says how edge-like the cell is (edge: 1 for a
//                 straight step, about 0.7 at a corner, 0 for noise or a checker, which
//                 stays bilinear so noise is not sharpened into dots). The bilinear
//                 luma is steepened about the cell's mid level by UPSCALE_EDGE x edge:
//                 the mid-level contour of the bilinear interpolant follows the edge
//                 between the texels at any angle, so across the edge the ramp gets
//                 narrower (1 / (1 + UPSCALE_EDGE) of a texel) while along it nothing
//                 changes and a diagonal stays a line (steepening the coordinate about
//                 the cell centre instead made staircases). A light sharpen (RCAS-like)
//                 adds UPSCALE_SHARPEN x edge of the luma's distance to the cell's
//                 mean. The new luma is clamped to the four texels' range (nothing
//                 rings) and its change added to each channel (luma only: per-channel
//                 ranges cost a third more on llvmpipe). (Equal sizes copy: mode 0.)
#ifndef UPSCALE_MODE
#define UPSCALE_MODE 2
#endif
#ifndef UPSCALE_EDGE
#define UPSCALE_EDGE 0.8
#endif
#ifndef UPSCALE_SHARPEN
#define UPSCALE_SHARPEN 0.25
#endif
// UPSCALE_VARYING 1: the pixel's place in the source is the vertex stage's v_uv (0..1 over
// the viewport) interpolated; 0: computed from gl_FragCoord and u_origin (the way before).
// The same position to float rounding; on llvmpipe the interpolated one costs about a
// millisecond less per 960x540 draw (docs/benchmarks.md, issue 22). Copy uses gl_FragCoord.
#ifndef UPSCALE_VARYING
#define UPSCALE_VARYING 1
#endif
// luma range below which a cell counts as flat (sRGB-encoded, 0..1): about 5 of 255
#define UPSCALE_FLAT 0.02

uniform sampler2D u_src;
uniform vec2 u_src_size;   // source texels
uniform vec2 u_step;       // source texels per window pixel (x, y)
uniform vec2 u_origin;     // the viewport's lower left corner (window pixels)
in vec2 v_uv;              // 0..1 over the viewport (shaders/fullscreen.vert)
out vec4 f_color;

#if UPSCALE_MODE == 2
float min4(vec4 v) { return min(min(v.x, v.y), min(v.z, v.w)); }
float max4(vec4 v) { return max(max(v.x, v.y), max(v.z, v.w)); }

vec3 sharp_upscale(vec2 q) {
    // q: the pixel centre in source texel-centre coordinates (texel c's centre at q = c)
    vec2 c0 = floor(q);
    vec2 f = q - c0;
    vec2 uv = (c0 + 1.0) / u_src_size;        // the gather footprint: texels c0 .. c0 + 1
    // gather order: (0,1), (1,1), (1,0), (0,0)
    vec4 r = textureGather(u_src, uv, 0);
    vec4 g = textureGather(u_src, uv, 1);
    vec4 b = textureGather(u_src, uv, 2);
    vec4 L = r + 2.0 * g + b;                 // luma x 4
    float lo = min4(L), hi = max4(L);
    vec2 grad = vec2((L.y + L.z) - (L.x + L.w), (L.x + L.y) - (L.z + L.w));
    float edge = length(grad) / (2.0 * (hi - lo) + 4.0 * UPSCALE_FLAT);
    vec2 e = vec2(1.0 - f.x, f.x);
    vec4 w = vec4(e.x * f.y, e.y * f.y, e.y * (1.0 - f.y), e.x * (1.0 - f.y));
    vec3 c = vec3(dot(w, r), dot(w, g), dot(w, b));
    float lc = dot(w, L);
    float mid = 0.5 * (lo + hi);
    float mean = 0.25 * (L.x + L.y + L.z + L.w);
    float ls = mid + (lc - mid) * (1.0 + UPSCALE_EDGE * edge) + UPSCALE_SHARPEN * edge * (lc - mean);
    return clamp(c + 0.25 * (clamp(ls, lo, hi) - lc), 0.0, 1.0);
}
#endif

void main() {
#if UPSCALE_MODE == 0
    vec3 c = texelFetch(u_src, ivec2(gl_FragCoord.xy - u_origin), 0).rgb;
#elif UPSCALE_VARYING
  #if UPSCALE_MODE == 1
    vec3 c = texture(u_src, v_uv).rgb;
  #else
    vec3 c = sharp_upscale(v_uv * u_src_size - 0.5);
  #endif
#else
    vec2 px = gl_FragCoord.xy - u_origin;
  #if UPSCALE_MODE == 1
    vec3 c = texture(u_src, px * u_step / u_src_size).rgb;
  #else
    vec3 c = sharp_upscale(px * u_step - 0.5);
  #endif
#endif
    f_color = vec4(c, 1.0);
}

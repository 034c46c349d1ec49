// HDR -> display. ACES filmic fit (Narkowicz 2015): cheap, keeps highlights of the
// spotlight pools from clipping to flat white, then the exact sRGB transfer curve.
vec3 tonemap_aces(vec3 x) {
    const float a = 2.51, b = 0.03, c = 2.43, d = 0.59, e = 0.14;
    return clamp((x * (a * x + b)) / (x * (c * x + d) + e), 0.0, 1.0);
}

vec3 linear_to_srgb(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}

// SRGB_FAST 1 (RenderSettings.fast_srgb): above c = 0.0031308 the transfer curve as
// A c^(1/2) + B c^(1/4) + C c^(1/8) + D c^(1/16) + E c + F, the SRGB_FIT_* constants of
// engine/gl/passes/resolve.py (within 0.001 of an 8-bit level): four square roots, one
// instruction each on llvmpipe, where pow costs a log2 and an exp2 per channel.
vec3 linear_to_srgb_fast(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    vec3 s2 = sqrt(c), s4 = sqrt(s2), s8 = sqrt(s4), s16 = sqrt(s8);
    vec3 hi = SRGB_FIT_A * s2 + SRGB_FIT_B * s4 + SRGB_FIT_C * s8 + SRGB_FIT_D * s16
              + SRGB_FIT_E * c + SRGB_FIT_F;
    return mix(c * 12.92, hi, step(0.0031308, c));
}

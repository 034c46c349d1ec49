// The albedo and the hemisphere ambient's input beside the linear depth in one texel
// (RenderSettings.albedo_in_depth): the G-buffer's `albedo` is then RG32F, so the
// resolve fetches one texel for depth and albedo (llvmpipe pays per fetch, not per
// byte). The four 8-bit values (as an RGBA8 target rounds them) go into the bits of the
// two floats:
//   y mantissa (bits 0-22): red (8 bits), green (8), blue's low 7 bits
//   y sign (bit 31):        blue's top bit
//   y exponent (23-30):     1 + the hemisphere input's top 7 bits (1..128)
//   x:                      the linear depth, its lowest mantissa bit replaced by the
//                           hemisphere input's lowest bit (a relative change of at most
//                           1.2e-7)
// y's exponent is never 0 or 255, so y is always a normal, finite float: no NaN or
// infinity a store could rewrite, no denormal that llvmpipe's flush-to-zero would
// clear. A cleared texel (far, 0) reads as black.

vec2 pack_albedo_depth(float depth, vec4 a) {
    uvec4 q = uvec4(round(clamp(a, 0.0, 1.0) * 255.0));
    uint y = q.r | (q.g << 8) | ((q.b & 127u) << 16) | ((1u + (q.a >> 1)) << 23) | ((q.b & 128u) << 24);
    uint x = (floatBitsToUint(depth) & ~1u) | (q.a & 1u);
    return vec2(uintBitsToFloat(x), uintBitsToFloat(y));
}

// The albedo (rgb) and the hemisphere input (a) of a packed texel t.
vec4 unpack_albedo(vec2 t) {
    uint x = floatBitsToUint(t.x), y = floatBitsToUint(t.y);
    uvec3 c = uvec3(y & 255u, (y >> 8) & 255u, ((y >> 16) & 127u) | ((y >> 24) & 128u));
    float e = float((y >> 23) & 255u);
    return vec4(vec3(c), 2.0 * (e - 1.0) + float(x & 1u)) * (1.0 / 255.0);
}

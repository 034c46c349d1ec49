// The albedo and the hemisphere ambient's input beside the linear depth in one texel
// (RenderSettings.albedo_in_depth): the G-buffer's `albedo` is then RG32F, x the linear
// depth, y these four values in the bits of one float, so the resolve fetches one texel
// for depth and albedo (llvmpipe pays per fetch, not per byte).
//   mantissa (bits 0-22): red (8 bits), green (8), blue's low 7 bits
//   exponent (bits 23-30): 1 + the hemisphere input in ALB_HEMI_LEVELS steps (1..254)
//   sign (bit 31): blue's top bit
// The exponent is never 0 or 255, so every value is a normal, finite float: no NaN or
// infinity a store could rewrite, no denormal that llvmpipe's flush-to-zero would
// clear. Red, green and blue round as an RGBA8 target rounds them (the same bits); the
// hemisphere input has 254 levels instead of 256. The cleared texel (y = 0) reads as
// black with the input at -1 / ALB_HEMI_LEVELS (the background's albedo is 0 either way).
#define ALB_HEMI_LEVELS 253.0

float pack_albedo(vec4 a) {
    uvec4 q = uvec4(round(clamp(a, 0.0, 1.0) * vec4(255.0, 255.0, 255.0, ALB_HEMI_LEVELS)));
    uint bits = q.r | (q.g << 8) | ((q.b & 127u) << 16) | ((q.a + 1u) << 23) | ((q.b & 128u) << 24);
    return uintBitsToFloat(bits);
}

vec4 unpack_albedo(float f) {
    uint u = floatBitsToUint(f);
    uvec3 c = uvec3(u & 255u, (u >> 8) & 255u, ((u >> 16) & 127u) | ((u >> 24) & 128u));
    float e = float((u >> 23) & 255u);
    return vec4(vec3(c) * (1.0 / 255.0), (e - 1.0) * (1.0 / ALB_HEMI_LEVELS));
}

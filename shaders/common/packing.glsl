// The GLSL 4.20 packing built-ins (packHalf2x16, packSnorm2x16 and their unpacks) for a
// GLSL 4.10 core program. Where the driver has GL_ARB_shading_language_packing (Mesa,
// most GL 4.1 drivers but not macOS's) the built-ins are used; elsewhere, or with
// UMBRA_NO_PACKING_EXT defined (the tests), bit-exact versions in integer arithmetic:
// half floats rounded to nearest, ties to even, with subnormals, infinities and NaN;
// snorm16 as round-to-even(clamp(v, -1, 1) * 32767). The first component is in the low
// 16 bits, as the built-ins have it.

#if defined(GL_ARB_shading_language_packing) && !defined(UMBRA_NO_PACKING_EXT)

uint pk_half2x16(vec2 v) { return packHalf2x16(v); }
vec2 pk_unhalf2x16(uint u) { return unpackHalf2x16(u); }
uint pk_snorm2x16(vec2 v) { return packSnorm2x16(v); }
vec2 pk_unsnorm2x16(uint u) { return unpackSnorm2x16(u); }

#else

uint pk_half1(float x) {
    uint f = floatBitsToUint(x);
    uint sign = (f >> 16) & 0x8000u;
    uint fe = (f >> 23) & 0xffu;
    uint m = f & 0x7fffffu;
    if (fe == 0xffu) return sign | 0x7c00u | (m != 0u ? 0x200u : 0u);   // inf, NaN
    int e = int(fe) - 112;                                             // half exponent
    if (e >= 31) return sign | 0x7c00u;                                // overflow
    if (e >= 1) {
        uint h = (uint(e) << 10) | (m >> 13);
        uint rest = m & 0x1fffu;
        if (rest > 0x1000u || (rest == 0x1000u && (h & 1u) == 1u)) h += 1u;   // may carry to inf
        return sign | min(h, 0x7c00u);
    }
    if (e < -10) return sign;                                          // rounds to zero
    uint mf = m | 0x800000u;
    uint shift = uint(14 - e);
    uint h = mf >> shift;
    uint rest = mf & ((1u << shift) - 1u);
    uint half_point = 1u << (shift - 1u);
    if (rest > half_point || (rest == half_point && (h & 1u) == 1u)) h += 1u;
    return sign | h;
}

float pk_unhalf1(uint h) {
    uint sign = (h & 0x8000u) << 16;
    uint e = (h >> 10) & 0x1fu;
    uint m = h & 0x3ffu;
    if (e == 0u) return (sign != 0u ? -1.0 : 1.0) * float(m) * 5.9604644775390625e-8;   // 2^-24
    if (e == 31u) return uintBitsToFloat(sign | 0x7f800000u | (m << 13));
    return uintBitsToFloat(sign | ((e + 112u) << 23) | (m << 13));
}

uint pk_half2x16(vec2 v) { return pk_half1(v.x) | (pk_half1(v.y) << 16); }
vec2 pk_unhalf2x16(uint u) { return vec2(pk_unhalf1(u & 0xffffu), pk_unhalf1(u >> 16)); }

uint pk_snorm1(float x) { return uint(int(roundEven(clamp(x, -1.0, 1.0) * 32767.0))) & 0xffffu; }
uint pk_snorm2x16(vec2 v) { return pk_snorm1(v.x) | (pk_snorm1(v.y) << 16); }
vec2 pk_unsnorm2x16(uint u) {
    ivec2 s = ivec2(int(u << 16) >> 16, int(u) >> 16);   // sign-extend each half
    return clamp(vec2(s) / 32767.0, -1.0, 1.0);
}

#endif

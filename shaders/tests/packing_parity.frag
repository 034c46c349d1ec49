// Test shader: the packing of shaders/common/packing.glsl on 4096 float bit patterns
// (one per pixel of a 64x64 target: every exponent, with mantissas that round both ways
// and tie), so a test can compare the built-ins' and the fallback's bits.
#include "common/packing.glsl"
out uvec4 f_out;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    uint i = uint(p.y * 64 + p.x);
    // exponent from i's top bits, mantissa from a hash plus the tie patterns
    uint expo = (i * 7u) & 0xffu;
    uint mant = (i * 2654435761u) >> 9;
    if ((i & 3u) == 1u) mant = (mant & ~0x1fffu) | 0x1000u;   // exactly half a half-ulp
    uint bits = ((i & 8u) << 28) | (expo << 23) | (mant & 0x7fffffu);
    float x = uintBitsToFloat(bits);
    float y = float(int(i) - 2048) / 2047.5;                    // snorm range, past +-1 too
    uint h = pk_half2x16(vec2(x, -x));
    uint s = pk_snorm2x16(vec2(y, -0.37 * y));
    vec2 uh = pk_unhalf2x16(h);
    vec2 us = pk_unsnorm2x16(s);
    f_out = uvec4(h, s, floatBitsToUint(uh.x), floatBitsToUint(us.x) ^ floatBitsToUint(us.y));
}

// The "effects texel" of the reduced-resolution pipeline: everything the half-resolution
// passes and the upsample need about one pixel in one RGBA32UI texel, so every tap of a
// filter is one fetch (llvmpipe pays per fetch, not per byte):
//   x: linear depth (float bits, lossless)
//   y: half(ao) | half(a) << 16       a: volumetric red, or the AO history length
//   z: half(vol.g) | half(vol.b) << 16
//   w: view-space normal, octahedral, two snorm16
// Octahedral normals (Cigolle et al. 2014) keep 16-bit precision in every direction,
// where dropping n.z would lose its sign on surfaces seen edge-on.

#include "common/packing.glsl"

vec2 pack_oct_wrap(vec2 v) {
    return (1.0 - abs(v.yx)) * vec2(v.x >= 0.0 ? 1.0 : -1.0, v.y >= 0.0 ? 1.0 : -1.0);
}

uint pack_normal(vec3 n) {
    n /= max(abs(n.x) + abs(n.y) + abs(n.z), 1e-12);
    vec2 e = n.z >= 0.0 ? n.xy : pack_oct_wrap(n.xy);
    return pk_snorm2x16(e);
}

vec3 unpack_normal(uint u) {
    vec2 e = pk_unsnorm2x16(u);
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    if (n.z < 0.0) n.xy = pack_oct_wrap(n.xy);
    return normalize(n);
}

uvec4 pack_effects(float depth, float ao, vec3 vol, vec3 n) {
    return uvec4(floatBitsToUint(depth), pk_half2x16(vec2(ao, vol.r)),
                 pk_half2x16(vol.gb), pack_normal(n));
}

float unpack_depth(uvec4 t) { return uintBitsToFloat(t.x); }
vec2 unpack_ao_a(uvec4 t) { return pk_unhalf2x16(t.y); }
vec3 unpack_vol(uvec4 t) { return vec3(pk_unhalf2x16(t.y).y, pk_unhalf2x16(t.z)); }

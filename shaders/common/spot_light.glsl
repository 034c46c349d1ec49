// One spotlight's unshadowed direct light at a view-space surface point, and the point
// its shadow is looked up at: E(x) * max(0, n.l) with E from common/cone.glsl (evaluated
// in the light's frame, apex at the origin, so large coordinates do not cancel). Shared
// by the deferred cone volumes (spot_deferred.frag) and the one-pass lighting in the
// resolve (resolve.frag with LIGHTS_INLINE). Needs common/cone.glsl and
// SHADOW_NORMAL_OFFSET (shadow texels).

// Returns e * n.l (0 outside the lit volume), e alone in `exposure`; Pn: P pushed along n by ~1.5 shadow
// texels (their footprint grows with the distance), where the shadow map is read, so
// surfaces do not shadow themselves where the light grazes them.
float spot_unshadowed(vec3 P, vec3 n, vec3 light_pos, vec3 light_axis, float cos_outer,
                      float cos_inner, float range, float intensity, float texel_angle,
                      out vec3 Pn, out float exposure) {
    vec3 local = cone_basis(light_axis) * (P - light_pos);
    float e = cone_exposure_local(local, cos_outer, cos_inner, range, intensity);
    exposure = e;
    vec3 L = light_pos - P;
    float dist = length(L);
    float ndl = max(0.0, dot(n, L / max(dist, 1e-6)));
    Pn = P + n * (SHADOW_NORMAL_OFFSET * texel_angle * dist);
    return e * ndl;
}

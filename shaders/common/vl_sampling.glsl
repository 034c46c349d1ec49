// Sample placement of the volumetric march (volumetric.frag): step budgets and the
// equi-angular map. Pure functions of their arguments so that the numpy twin in the
// tests and the shader cannot drift apart in meaning.
#ifndef VL_SAMPLING_GLSL
#define VL_SAMPLING_GLSL

#define VL_PI 3.14159265358979

// Budget of the seed's clipped march: proportional to the segment length relative to
// the longest chord of the lit volume (R, or the base diameter 2 R sin(outer) for wide
// cones), so short grazing segments are not sampled as densely as a beam seen
// lengthwise. At least VL_MIN_STEPS, at most VL_STEPS.
int vl_budget_length(float seg_len, float range, float sin_outer) {
    float chord = range * max(1.0, 2.0 * sin_outer);
    return clamp(int(ceil(float(VL_STEPS) * seg_len / chord)), VL_MIN_STEPS, VL_STEPS);
}

// Budget of the equi-angular march: proportional to the angle the segment subtends at
// the apex. Equi-angular samples are uniform in that angle, and the shadow map
// resolves the same angle, so this is the number of shadow features the ray can meet;
// a segment passing right by the lamp spans nearly pi and gets the whole budget.
int vl_budget_angle(float dtheta) {
    return clamp(int(ceil(float(VL_STEPS) * sqrt(dtheta / VL_PI))), VL_MIN_STEPS, VL_STEPS);
}

// Equi-angular sampling (Kulla & Fajardo 2012): t with density proportional to
// 1 / (hp^2 + (t - tc)^2) on the segment, from the angle theta in [theta_a, theta_b]:
// t = tc + hp tan(theta). hp = sqrt(h^2 + e) (e = 1 for the 1/(d^2 + 1) falloff).
float vl_equiangular_t(float tc, float hp, float theta) {
    return tc + hp * tan(theta);
}

#endif // VL_SAMPLING_GLSL

// Phase functions of single scattering (per steradian, normalised over the sphere).
// cos_s is the cosine of the scattering angle between the light's travel direction
// and the direction towards the viewer: 1 = looking straight into the light.
// Mirror of engine/volumetric_ref.py phase_hg.
#ifndef PHASE_GLSL
#define PHASE_GLSL

#define PHASE_INV_4PI 0.0795774715459

float phase_isotropic() {
    return PHASE_INV_4PI;
}

// Henyey-Greenstein; g in (-1, 1), g > 0 scatters forward (halo around the lamp).
float phase_hg(float cos_s, float g) {
    float denom = 1.0 + g * g - 2.0 * g * cos_s;
    return (1.0 - g * g) * PHASE_INV_4PI / (denom * sqrt(denom));
}

#endif // PHASE_GLSL

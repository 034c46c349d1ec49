// The seed's pseudo-random generator (report, eq. 2): X = fract(sin(a . b) * k).
//
// a is the input 2-vector, b a constant 2-vector, k a scalar. The report writes the
// scalar outside the fract; taken literally, two values drawn from the same a with two
// k would be proportional (radius and angle of every sample perfectly correlated, all
// samples on one ray), so k is the large multiplier inside the fract, as in the
// classic shader hash this formula comes from. Different k give decorrelated values.
// Chaining a_{i+1} = (X1_i, X2_i) from a_0 = pixel position makes the sequence a pure
// function of the pixel: AO noise stays put on screen from frame to frame.

#define RANDOM_B vec2(12.9898, 78.233)
#define RANDOM_K1 43758.5453
#define RANDOM_K2 22578.1459

float seed_random(vec2 a, float k) {
    return fract(sin(dot(a, RANDOM_B)) * k);
}

// Two decorrelated values in [0, 1) from a; the caller feeds them back in as the next a.
vec2 seed_random2(vec2 a) {
    return vec2(seed_random(a, RANDOM_K1), seed_random(a, RANDOM_K2));
}

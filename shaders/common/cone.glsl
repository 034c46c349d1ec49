// Spotlight cone model: line-for-line twin of engine/cone.py (see its docstrings for
// the maths). Everything is in the light's frame: apex at the origin, axis along +z;
// transform with  local = cone_basis(axis) * (x - apex)  first, so world coordinates
// far from the origin do not cancel in float32.
//
// Variables are `precise` so the compiler may neither reorder nor fuse a*b+c into an
// fma: numpy's float32 path rounds every operation, and tests/test_cone_glsl.py
// compares the two bit for bit on the easy cases.
#ifndef CONE_GLSL
#define CONE_GLSL

// Rows (u, v, axis) of the frame of Spotlight.basis() (Duff et al. 2017, "Building an
// orthonormal basis, revisited"). transpose(mat3(u, v, a)) so that M * x is
// (dot(u, x), dot(v, x), dot(a, x)). `>= 0.0`, not sign(): sign(0.0) is 0.
mat3 cone_basis(vec3 axis)
{
    precise float s = axis.z >= 0.0 ? 1.0 : -1.0;
    precise float a = -1.0 / (s + axis.z);
    precise float b = axis.x * axis.y * a;
    precise vec3 u = vec3(1.0 + s * axis.x * axis.x * a, s * b, -s * axis.x);
    precise vec3 v = vec3(b, s + axis.y * axis.y * a, -axis.y);
    return transpose(mat3(u, v, axis));
}

// smoothstep(cos_outer, cos_inner, cos_theta); a step when the two are equal (GLSL's
// smoothstep is undefined for equal edges).
float cone_angular_falloff(float cos_theta, float cos_outer, float cos_inner)
{
    if (cos_inner == cos_outer)
        return cos_theta >= cos_outer ? 1.0 : 0.0;
    precise float t = clamp((cos_theta - cos_outer) / (cos_inner - cos_outer), 0.0, 1.0);
    precise float r = t * t * (3.0 - 2.0 * t);
    return r;
}

// clamp(1 - (d/R)^4, 0, 1)^2 / (d^2 + 1): windowed inverse square, exactly 0 at R.
float cone_distance_falloff(float d, float range)
{
    precise float r = d / range;
    precise float r2 = r * r;
    precise float w = clamp(1.0 - r2 * r2, 0.0, 1.0);
    precise float f = w * w / (d * d + 1.0);
    return f;
}

// Unoccluded irradiance I * A * D at x_local; the apex itself counts as on the axis.
float cone_exposure_local(vec3 x_local, float cos_outer, float cos_inner, float range,
                          float intensity)
{
    precise float d2 = (x_local.x * x_local.x + x_local.y * x_local.y) + x_local.z * x_local.z;
    precise float d = sqrt(d2);
    precise float cos_t = d > 0.0 ? x_local.z / d : 1.0;
    precise float a = cone_angular_falloff(cos_t, cos_outer, cos_inner);
    precise float e = (intensity * a) * cone_distance_falloff(d, range);
    return e;
}

// Segment [t_enter, t_exit] of the ray o + t d (d normalised), t in [0, t_max], inside
// the front nappe of the cone of half-angle acos(cos_outer) cut by the ball |x| <= range.
// Returns false (and t_enter = t_exit = 0) where the ray spends no length inside.
// Works in s = t - t0, t0 the ray's closest approach to the apex; unbounded ends are
// clamped to +-2 range, which the ball then cuts (see engine/cone.py _segment_local).
bool cone_ray_segment_local(vec3 o_local, vec3 d_local, float cos_outer, float range,
                            float t_max, out float t_enter, out float t_exit)
{
    precise float t0 = -((o_local.x * d_local.x + o_local.y * d_local.y) + o_local.z * d_local.z);
    precise float px = o_local.x + t0 * d_local.x;
    precise float py = o_local.y + t0 * d_local.y;
    precise float pz = o_local.z + t0 * d_local.z;
    float dx = d_local.x, dy = d_local.y, dz = d_local.z;
    precise float big = 2.0 * range;

    // ball: s in [-sb, sb]
    precise float h2 = (px * px + py * py) + pz * pz;
    precise float disc_b = range * range - h2;
    bool ball_ok = disc_b >= 0.0;
    precise float sb = sqrt(max(disc_b, 0.0));

    // double cone sin^2 z^2 - cos^2 (x^2 + y^2) >= 0 as A s^2 + 2 B s + C
    precise float s2 = (1.0 - cos_outer) * (1.0 + cos_outer);
    precise float c2 = cos_outer * cos_outer;
    precise float A = s2 * (dz * dz) - c2 * (dx * dx + dy * dy);
    precise float B = s2 * (pz * dz) - c2 * (px * dx + py * dy);
    precise float C = s2 * (pz * pz) - c2 * (px * px + py * py);
    precise float disc = B * B - A * C;
    precise float sq = sqrt(max(disc, 0.0));
    precise float q = -(B + (B >= 0.0 ? sq : -sq));
    precise float near = q != 0.0 ? C / q : 0.0;
    bool far_ok = abs(q) < big * abs(A);
    precise float far = far_ok ? q / A : (((A > 0.0) == (q >= 0.0)) ? big : -big);
    precise float lo_r = min(near, far);
    precise float hi_r = max(near, far);

    precise float cl, ch;
    if (A > 0.0) {
        // direction inside the double cone: keep the half-line where z grows;
        // disc < 0 is rounding on a line through the apex.
        if (disc < 0.0)     { cl = -big; ch = big; }
        else if (dz > 0.0)  { cl = hi_r; ch = big; }
        else                { cl = -big; ch = lo_r; }
    } else if (A == 0.0 && B == 0.0) {
        if (C >= 0.0) { cl = -big; ch = big; } else { cl = big; ch = -big; }
    } else {
        if (disc < 0.0) { cl = big; ch = -big; } else { cl = lo_r; ch = hi_r; }
    }

    // front nappe: z = pz + s dz >= 0
    bool zr_ok = abs(pz) < big * abs(dz);
    precise float zr = zr_ok ? -pz / dz : (((pz > 0.0) == (dz > 0.0)) ? -big : big);
    precise float hl, hh;
    if (dz > 0.0)      { hl = zr; hh = big; }
    else if (dz < 0.0) { hl = -big; hh = zr; }
    else if (pz >= 0.0) { hl = -big; hh = big; }
    else               { hl = big; hh = -big; }

    precise float lo = max(max(-sb, cl), hl);
    precise float hi = min(min(sb, ch), hh);
    precise float te = max(t0 + lo, 0.0);
    precise float tx = min(t0 + hi, t_max);
    bool hit = ball_ok && tx > te;
    t_enter = hit ? te : 0.0;
    t_exit = hit ? tx : 0.0;
    return hit;
}

#endif // CONE_GLSL

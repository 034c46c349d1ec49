"""Hard cases of ``umbra.engine.cone.ray_segment``, each against a reference computed
another way: closed-form geometry where one exists, and always the mpmath
margin-function reference of ``test_cone_reference.py``.

Tolerances
----------
The reference is exact to ~1e-35; what the tests bound is the implementation's
rounding. We state it as a backward error ``dm`` on the membership margin (metres)
and let ``RefSegment.tolerance`` turn it into a bound on t through the slope of the
margin at the crossing (forward error = condition number x backward error):

* float64: ``DM64 = 1e-13 * scale`` (scale = max(1, R, |o - p|)): ~500 ulp of the
  scale; the quadratic path rounds ~30 times, and the squared terms of the
  discriminant double the relative error; measured backward errors are 10-100x
  below this.
* float32: ``DM32 = 2e-6 * scale``: ~30 ulp of float32 for the same reasons; that is
  0.02 mm on a 10 m light, far below a pixel at any sane view distance.

Closed-form checks on well-conditioned cases use a plain absolute tolerance given
next to them.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st
from test_cone_reference import assert_segment_close, ref_segment

from umbra.engine.cone import MAX_MAGNITUDE_F32, MAX_MAGNITUDE_F64, Spotlight, ray_segment

EPS64 = 1e-13
EPS32 = 2e-6
DEG = math.pi / 180


def light(outer=30.0, inner=None, rng=10.0, pos=(0, 0, 0), axis=(0, 0, 1)):
    return Spotlight(position=pos, direction=axis, outer_angle=outer * DEG,
                     inner_angle=(inner if inner is not None else outer) * DEG, range=rng)


def unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def gen(alpha_deg, sign=1.0):
    """Generator direction of the cone in the xz-plane."""
    a = alpha_deg * DEG
    return np.array([sign * math.sin(a), 0.0, math.cos(a)])


def ball_exit(o, d, R):
    """Larger root of |o + t d| = R (d unit), a closed form for the exit through the ball."""
    o, d = np.asarray(o, float), unit(d)
    b = o @ d
    return -b + math.sqrt(b * b - (o @ o - R * R))


def chord(z, h, alpha_deg, x0):
    """Horizontal ray (+x) at height z and lateral offset h, starting at x = x0: the
    cone's cross-section there is the disc of radius z tan(alpha). Evaluated in
    mpmath from the same float64 cos(alpha) the light stores, because near-tangent
    chords amplify any rounding by r / half ~ 1e6."""
    with mpmath.workdps(40):
        c = mpmath.mpf(float(np.cos(alpha_deg * DEG)))
        r = mpmath.mpf(z) * mpmath.sqrt(1 - c * c) / c
        half = mpmath.sqrt(r * r - mpmath.mpf(h) ** 2)
        return float(-x0 - half), float(-x0 + half)


# (name, light kwargs, origin, direction, t_max, expected) with expected
# None: no hit; (t_enter, t_exit) from a closed form; "ref": reference only.
_A30 = 30.0
_TAN30 = math.tan(30 * DEG)
CASES = [
    ("axis from behind the apex", {}, (0, 0, -5), (0, 0, 1), math.inf, (5.0, 15.0)),
    ("axis from inside", {}, (0, 0, 2), (0, 0, 1), math.inf, (0.0, 8.0)),
    ("inside looking back at the apex", {}, (0, 0, 5), (0, 0, -1), math.inf, (0.0, 5.0)),
    ("axis behind apex looking away", {}, (0, 0, -1), (0, 0, -1), math.inf, None),
    ("apex origin, inside direction", {}, (0, 0, 0), unit((0.1, 0, 1)), math.inf, (0.0, 10.0)),
    ("apex origin, outside direction", {}, (0, 0, 0), unit((1, 0, 0.1)), math.inf, None),
    ("apex origin, into the mirror", {}, (0, 0, 0), (0, 0, -1), math.inf, None),
    ("apex origin, perpendicular", {}, (0, 0, 0), (0, 1, 0), math.inf, None),
    ("apex origin, along a generator", {}, (0, 0, 0), gen(_A30), math.inf, "ref"),
    ("generator-parallel, inside", {}, (0, 0, 1), gen(_A30), math.inf,
     (0.0, ball_exit((0, 0, 1), gen(_A30), 10.0))),
    ("generator-parallel, outside", {}, (1, 0, 0), gen(_A30), math.inf, None),
    ("generator-parallel, enters from outside", {}, (-5, 0, 0), gen(_A30), math.inf,
     (5.0, ball_exit((-5, 0, 0), gen(_A30), 10.0))),
    ("generator-parallel, from the mirrored nappe", {}, (0, 0, -2), gen(_A30), math.inf, None),
    ("generator-parallel, mirrored nappe, other side", {}, (0.5, 0, -3), gen(_A30, -1),
     math.inf, None),
    ("generator-parallel, down the mirror", {}, (0, 0, -2), -gen(_A30), math.inf, None),
    ("crosses only the mirrored nappe", {}, (-20, 0, -4), (1, 0, 0), math.inf, None),
    ("crosses the mirror, misses the front", {}, (-3, 0, -4), unit((1, 0, 0.3)), math.inf, "ref"),
    ("crosses both nappes", {}, (0, 0, -4), unit((0.2, 0, 1)), math.inf, "ref"),
    ("both nappes, steep", {}, (0.3, 0.1, -4), unit((0.05, -0.02, 1)), math.inf, "ref"),
    ("perpendicular through the apex", {}, (-5, 0, 0), (1, 0, 0), math.inf, None),
    ("perpendicular 1e-9 above the apex", {}, (-5, 0, 1e-9), (1, 0, 0), math.inf,
     chord(1e-9, 0.0, _A30, -5.0)),
    ("perpendicular 1e-9 below the apex", {}, (-5, 0, -1e-9), (1, 0, 0), math.inf, None),
    ("perpendicular near apex, offset", {}, (-5, 0.3, 0.6), (1, 0, 0), math.inf,
     chord(0.6, 0.3, _A30, -5.0)),
    ("near-tangent inside (disc ~ 1e-12)", {}, (-20, 4 * _TAN30 * (1 - 1e-12), 4),
     (1, 0, 0), math.inf, chord(4, 4 * _TAN30 * (1 - 1e-12), _A30, -20.0)),
    ("near-tangent outside (disc ~ -1e-12)", {}, (-20, 4 * _TAN30 * (1 + 1e-12), 4),
     (1, 0, 0), math.inf, None),
    ("narrow 0.1 deg, axis", {"outer": 0.1}, (0, 0, -1), (0, 0, 1), math.inf, (1.0, 11.0)),
    ("narrow 0.1 deg, chord", {"outer": 0.1}, (-1, 0.005, 5), (1, 0, 0), math.inf,
     chord(5, 0.005, 0.1, -1.0)),
    ("narrow 0.1 deg, miss", {"outer": 0.1}, (-1, 0.01, 5), (1, 0, 0), math.inf, None),
    ("narrow 0.1 deg, slanted", {"outer": 0.1}, (0.01, 0.0, 0.0), unit((-0.002, 0.0, 1)),
     math.inf, "ref"),
    ("wide 89 deg, chord", {"outer": 89.0}, (-30, 0, 0.1), (1, 0, 0), math.inf,
     chord(0.1, 0, 89.0, -30.0)),
    ("wide 89 deg, ball-limited chord", {"outer": 89.0}, (-30, 0, 1.0), (1, 0, 0),
     math.inf, (30 - math.sqrt(99.0), 30 + math.sqrt(99.0))),
    ("wide 89 deg, just below the rim", {"outer": 89.0}, (-30, 0, -0.01), (1, 0, 0),
     math.inf, None),
    ("wide 89 deg, slanted", {"outer": 89.0}, (2, 3, -1), unit((0.3, -0.5, 1)), math.inf, "ref"),
    ("t_max before entry", {}, (0, 0, -5), (0, 0, 1), 4.0, None),
    ("t_max exactly at entry", {}, (0, 0, -5), (0, 0, 1), 5.0, None),
    ("t_max inside", {}, (0, 0, -5), (0, 0, 1), 7.5, (5.0, 7.5)),
    ("t_max inside, origin inside", {}, (0, 0, 1), unit((0.1, 0, 1)), 2.0, (0.0, 2.0)),
    ("negative t_max", {}, (0, 0, 1), (0, 0, 1), -1.0, None),
    ("origin inside, slanted", {}, (0.5, 0.2, 3), unit((1, 0.4, 0.1)), math.inf, "ref"),
    ("exit through the ball", {}, (0, 0, 9), unit((0.1, 0, 1)), math.inf,
     (0.0, ball_exit((0, 0, 9), unit((0.1, 0, 1)), 10.0))),
    ("enters through the ball", {}, (0, 0, 30), (0, 0, -1), math.inf, (20.0, 30.0)),
    ("misses the ball", {}, (0, 0, 30), unit((0.5, 0, -1)), math.inf, "ref"),
    ("origin far away", {}, (0, -300, 4), (0, 1, 0), math.inf,
     (300 - 4 * _TAN30, 300 + 4 * _TAN30)),
]
IDS = [c[0] for c in CASES]


def _rigid(seed):
    """A random rotation (rows) and translation, so every case also runs in a frame
    where the light axis is not +z and the apex is not at the origin."""
    rng = np.random.default_rng(seed)
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q, rng.uniform(-50, 50, size=3)


def _place(case, seed):
    name, lkw, o, d, tmax, expected = case
    o, d = np.asarray(o, float), np.asarray(d, float)
    if seed is None:
        return light(**lkw), o, d, tmax, expected
    rot, shift = _rigid(seed)
    kw = dict(lkw)
    kw["pos"] = shift
    kw["axis"] = rot @ np.array([0, 0, 1.0])
    return light(**kw), rot @ o + shift, rot @ d, tmax, expected


@pytest.mark.parametrize("seed", [None, 1, 2], ids=["canonical", "rigid1", "rigid2"])
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_hard_case_float64(case, seed):
    L, o, d, tmax, expected = _place(case, seed)
    got = ray_segment(L, o, d, tmax)
    ref = ref_segment(L, o, d, tmax)
    dm = EPS64 * ref.scale
    assert_segment_close(got, ref, dm, case[0])
    if expected is None:
        # The reference must agree that there is nothing (or only a point) to hit.
        assert not got[2] or got[1] - got[0] <= 1e-9, (case[0], got)
        assert not ref.hit or ref.t_exit - ref.t_enter <= 1e-12
    elif expected != "ref":
        # Closed forms are evaluated in float64 from rounded inputs; 1e-9 m covers
        # their own rounding for the rotated placements (|shift| <= 50 m).
        te, tx = expected
        if seed is not None and "near-tangent" in case[0]:
            return  # condition ~1e6 x rounding of the rotated inputs: reference only
        tol = 1e-9 if seed is not None else 1e-12 * max(1.0, tx)
        if "near-tangent" in case[0]:
            # C = s2 z^2 - c2 h^2 cancels to 2e-12 of its terms: 1e-16 / 2e-12 relative
            # error, halved by the sqrt, on a 3e-6 m half chord: ~1e-10 m.
            tol = 1e-9
        assert got[2], case[0]
        assert got[0] == pytest.approx(te, abs=tol)
        assert got[1] == pytest.approx(tx, abs=tol)


@pytest.mark.parametrize("seed", [None, 3], ids=["canonical", "rigid"])
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_hard_case_float32(case, seed):
    """The float32 path (the GPU's arithmetic) against the exact answer for the
    float32-rounded inputs."""
    L, o, d, tmax, _ = _place(case, seed)
    o32 = o.astype(np.float32).astype(float)
    # The float32 path rounds the apex as the GPU receives it; the reference takes the
    # same rounded apex so that only the arithmetic is measured.
    L32 = Spotlight(position=L.position.astype(np.float32).astype(float),
                    direction=L.direction, outer_angle=L.outer_angle,
                    inner_angle=L.inner_angle, range=L.range)
    got = ray_segment(L32, o32, d, tmax, dtype=np.float32)
    assert got[0].dtype == np.float32
    ref = ref_segment(L32, o32, d, tmax)
    assert_segment_close(got, ref, EPS32 * ref.scale, case[0])


def test_tangent_pair_decides_hit():
    """The 1e-12 near-tangent pair must land on the right sides in float64: inside
    gives a ~1e-6 m long chord, outside nothing."""
    L = light()
    y = 4 * _TAN30
    te, tx, hit = ray_segment(L, [[-20, y * (1 - 1e-12), 4], [-20, y * (1 + 1e-12), 4]],
                              [1, 0, 0])
    assert hit.tolist() == [True, False]
    half = y * math.sqrt(1 - (1 - 1e-12) ** 2)
    # Condition number of the chord ~ r / half ~ 1e6: 1e-16 * 20 m * 1e6 ~ 2e-9.
    assert tx[0] - te[0] == pytest.approx(2 * half, abs=1e-8)
    assert te[1] == tx[1] == 0.0


def test_far_coordinates_float32():
    """A light 1e4 m from the world origin: float32 keeps ~1 mm absolute resolution
    there, yet after the exact float32 subtraction in the light frame the segment
    error is that of a light at the origin (DM32 relative to the local scale)."""
    rng = np.random.default_rng(7)
    pos = np.array([1.0e4, 12.5, -1.0e4], dtype=np.float32).astype(float)
    L = Spotlight(position=pos, direction=[0.3, -1.0, 0.2], outer_angle=35 * DEG,
                  inner_angle=25 * DEG, range=12.0)
    # Origins within 15 m, rounded to float32 as the GPU receives them.
    o = (pos + rng.uniform(-15, 15, size=(120, 3))).astype(np.float32).astype(float)
    target = pos + 8 * L.direction + rng.uniform(-4, 4, size=(120, 3))
    d = target - o
    te, tx, hit = ray_segment(L, o, d, dtype=np.float32)
    assert hit.sum() > 50
    worst = 0.0
    for i in range(len(o)):
        ref = ref_segment(L, o[i], d[i])
        local_scale = max(1.0, L.range, float(np.linalg.norm(o[i] - pos)))
        assert_segment_close((te[i], tx[i], hit[i]), ref, EPS32 * local_scale, str(i))
        if hit[i] and ref.hit:
            worst = max(worst, abs(te[i] - ref.t_enter), abs(tx[i] - ref.t_exit))
    # Without the light-frame transform the error would be ~1e4 * 6e-8 = 6e-4 m.
    assert worst < 1e-4
    print(f"far coordinates float32: worst |dt| = {worst:.3g} m")


def test_vectorised_matches_single():
    L = light(outer=40, rng=8.0, pos=(1, 2, 3), axis=(0, -1, 0.3))
    rng = np.random.default_rng(0)
    o = rng.uniform(-10, 10, size=(64, 3))
    d = rng.normal(size=(64, 3))
    tm = rng.uniform(0, 30, size=64)
    te, tx, hit = ray_segment(L, o, d, tm)
    assert te.shape == tx.shape == hit.shape == (64,)
    for i in range(0, 64, 7):
        s = ray_segment(L, o[i], d[i], tm[i])
        assert (s[0], s[1], s[2]) == (te[i], tx[i], hit[i])
    # Broadcasting one origin over many directions.
    te2, tx2, hit2 = ray_segment(L, o[0], d)
    assert np.array_equal(te2, ray_segment(L, np.repeat(o[:1], 64, 0), d)[0])


def test_direction_length_is_irrelevant():
    L = light()
    a = ray_segment(L, [0.3, 0, -2], [0.1, 0, 1])
    b = ray_segment(L, [0.3, 0, -2], [1e-150, 0, 1e-149])
    assert a[0] == pytest.approx(b[0], rel=1e-15) and a[1] == pytest.approx(b[1], rel=1e-15)


def test_bad_inputs():
    L = light()
    with pytest.raises(ValueError):
        ray_segment(L, [np.nan, 0, 0], [0, 0, 1])
    with pytest.raises(ValueError):
        ray_segment(L, [0, 0, 0], [np.inf, 0, 1])
    with pytest.raises(ValueError):
        ray_segment(L, [0, 0, 0], [0, 0, 0])
    with pytest.raises(ValueError):
        ray_segment(L, [0, 0, 0], [0, 0, 1], t_max=np.nan)
    with pytest.raises(ValueError):
        ray_segment(L, np.zeros((3, 3)), np.ones((4, 3)))
    with pytest.raises(ValueError):
        ray_segment(L, np.zeros((3, 2)), np.ones((3, 2)))
    with pytest.raises(ValueError):
        ray_segment(L, [0, 0, 0], [0, 0, 1], dtype=np.float16)


# --------------------------------------------------------------------------------
# Random rays

coord = st.floats(-30, 30, allow_nan=False)
vec = st.tuples(coord, coord, coord)


@st.composite
def scenes(draw):
    outer = draw(st.floats(0.1, 89.0))
    rng = draw(st.floats(0.5, 40.0))
    axis = draw(vec.filter(lambda v: np.linalg.norm(v) > 1e-3))
    pos = draw(vec)
    o = draw(vec)
    # Aim at a point near the light half of the time so that hits are common.
    if draw(st.booleans()):
        target = np.asarray(pos) + draw(st.floats(0, 1)) * rng * unit(axis) + \
            np.asarray(draw(st.tuples(*[st.floats(-3, 3)] * 3)))
        d = target - np.asarray(o)
    else:
        d = np.asarray(draw(vec))
    assume(np.linalg.norm(d) > 1e-6)
    tmax = draw(st.one_of(st.just(math.inf), st.floats(0, 80)))
    return light(outer=outer, rng=rng, pos=pos, axis=axis), np.asarray(o), d, tmax


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
# Two found by Hypothesis: a t_max that float32 rounds to 0 (the reference used to keep
# it in float64 and report a hit the float32 path cannot see).
@example(scene=(light(outer=1.0, rng=2.0, pos=(0, 0, -1), axis=(0, 0, -1)), np.zeros(3),
                np.array([0.0, 0.0, -1.0]), 3.3e-64))
@example(scene=(light(outer=1.0, rng=2.0, pos=(0, 0, 1), axis=(0, 1, 0)), np.array([0.0, 1.0, 1.0]),
                np.array([0.0, 0.0, 1.0]), 7.107330857598081e-150))
def test_random_rays_against_reference(scene):
    L, o, d, tmax = scene
    ref = ref_segment(L, o, d, tmax)
    assert_segment_close(ray_segment(L, o, d, tmax), ref, EPS64 * ref.scale, "f64")
    o32 = o.astype(np.float32).astype(float)
    L32 = Spotlight(position=L.position.astype(np.float32).astype(float),
                    direction=L.direction, outer_angle=L.outer_angle,
                    inner_angle=L.inner_angle, range=L.range)
    # The float32 path sees t_max rounded to float32, so the reference must too.
    ref32 = ref_segment(L32, o32, d, float(np.float32(tmax)))
    assert_segment_close(ray_segment(L32, o32, d, tmax, dtype=np.float32), ref32,
                         EPS32 * ref32.scale, "f32")


finite = st.floats(allow_nan=False, allow_infinity=False)
LIMIT = {np.float64: MAX_MAGNITUDE_F64, np.float32: MAX_MAGNITUDE_F32}


def log_uniform(lo_exp, hi_exp, signed=True):
    """10**e with e uniform in [lo_exp, hi_exp], random sign, or 0 now and then."""
    signs = st.sampled_from([-1.0, 1.0]) if signed else st.just(1.0)
    mags = st.builds(lambda e, s: s * min(10.0 ** e, 10.0 ** hi_exp),
                     st.floats(lo_exp, hi_exp), signs)
    return st.one_of(st.just(0.0), mags) if signed else mags


@st.composite
def domain_scenes(draw):
    """Light position, range, origin and direction spread log-uniformly over the whole
    accepted domain of the dtype; now and then anything finite (out of the domain)."""
    dt = draw(st.sampled_from([np.float32, np.float64]))
    top = math.log10(LIMIT[dt])
    mag = log_uniform(-6, top)
    pos = np.array(draw(st.tuples(mag, mag, mag)))
    rng = draw(log_uniform(-3, top, signed=False))
    axis = np.array(draw(st.tuples(mag, mag, mag)))
    assume(np.any(axis))
    if draw(st.booleans()):
        o = np.array(draw(st.tuples(mag, mag, mag)))
    else:  # near the light, at a log-uniform distance
        o = np.clip(pos + np.array(draw(st.tuples(mag, mag, mag))), -LIMIT[dt], LIMIT[dt])
    if draw(st.booleans()):  # aim into the lit volume, so that hits are common
        frac = draw(st.floats(0, 1))
        jit = np.array(draw(st.tuples(*[st.floats(-0.3, 0.3)] * 3)))
        d = (pos + frac * rng * unit(axis) + jit * rng) - o
    else:
        d = np.array(draw(st.tuples(mag, mag, mag)))
    assume(np.all(np.isfinite(d)) and np.any(d))
    if draw(st.integers(0, 9)) == 0:  # out of the domain: must raise, never answer
        o = np.array(draw(st.tuples(finite, finite, finite)))
        pos = np.array(draw(st.tuples(finite, finite, finite)))
        rng = draw(st.floats(1e-3, 1.7e308))
    tmax = draw(st.one_of(st.just(math.inf), log_uniform(-3, 300, signed=False)))
    return dt, pos, rng, axis, o, d, tmax


def _ball_bounds(pos, o, d, R, dm):
    """t of the closest approach, its distance h and the half chord of the ball grown
    by the backward error dm, in mpmath (exact for these float64 inputs to ~1e-40 of
    the scale)."""
    with mpmath.workdps(40):
        p = [mpmath.mpf(float(x)) for x in pos]
        oo = [mpmath.mpf(float(x)) for x in o]
        dd = [mpmath.mpf(float(x)) for x in d]
        n = mpmath.sqrt(sum(x * x for x in dd))
        u = [x / n for x in dd]
        rel = [a - b for a, b in zip(oo, p)]
        t0 = -sum(a * b for a, b in zip(rel, u))
        h = mpmath.sqrt(sum((r + t0 * w) ** 2 for r, w in zip(rel, u)))
        Rg = mpmath.mpf(R) + dm
        half = mpmath.sqrt(max(Rg * Rg - h * h, 0))
        return float(t0), float(h), float(half)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                    HealthCheck.filter_too_much])
@given(domain_scenes(), st.floats(0.01, 89.9))
def test_no_nan_or_inf_over_the_accepted_domain(scene, outer):
    dt, pos, rng, axis, o, d, tmax = scene
    L = light(outer=outer, rng=rng, pos=pos, axis=axis)
    lim = LIMIT[dt]
    if max(np.max(np.abs(o)), np.max(np.abs(pos)), rng) > lim:
        with pytest.raises(ValueError, match=np.dtype(dt).name):
            ray_segment(L, o, d, tmax, dtype=dt)
        return
    te, tx, hit = ray_segment(L, o, d, tmax, dtype=dt)
    assert np.isfinite(te) and np.isfinite(tx)
    if not hit:
        assert te == 0 and tx == 0
        return
    with np.errstate(over="ignore"):  # the path clips at t_max rounded to its dtype
        tmax_dt = float(dt(tmax))
    assert 0 <= te < tx and float(tx) <= tmax_dt
    # Within reach of the ball: the segment lies inside |s| <= sqrt(R^2 - h^2) around
    # the closest approach, up to the backward error dm of the path (float32: for the
    # float32-rounded origin and apex it actually receives).
    if dt is np.float32:
        o, pos = o.astype(np.float32).astype(float), pos.astype(np.float32).astype(float)
    eps = EPS32 if dt is np.float32 else EPS64
    dm = eps * max(1.0, rng, float(np.linalg.norm((o - pos) / lim)) * lim)
    t0, h, half = _ball_bounds(pos, o, d, rng, dm)
    assert h <= rng + dm
    assert float(tx) <= t0 + half + dm
    assert float(te) >= t0 - half - dm


@pytest.mark.parametrize("dt, R", [(np.float64, 1e150), (np.float64, 1e100),
                                   (np.float32, 1e18), (np.float32, 1e10)])
def test_huge_range_exits_through_the_ball(dt, R):
    """Regression: R*R overflowed and t_exit came back as the 2R clamp (2e200 for
    R = 1e200, 2e20 in float32 for R = 1e20). Now exact up to the limit."""
    L = light(outer=30, rng=R)
    te, tx, hit = ray_segment(L, [1.0, 0.0, -10.0], [0, 0, 1], dtype=dt)
    assert hit
    assert float(tx) == pytest.approx(10.0 + math.sqrt(R * R - 1.0), rel=1e-6)
    assert float(te) == pytest.approx(10.0 + 1.0 / math.tan(30 * DEG), rel=1e-6)


@pytest.mark.parametrize("dt, R", [(np.float64, 1e200), (np.float32, 1e20)])
def test_range_beyond_the_limit_raises(dt, R):
    with pytest.raises(ValueError, match="range beyond"):
        ray_segment(light(rng=R), [1.0, 0.0, -10.0], [0, 0, 1], dtype=dt)


@pytest.mark.parametrize("dt", [np.float32, np.float64])
def test_coordinates_beyond_the_limit_raise(dt):
    lim = LIMIT[dt]
    with pytest.raises(ValueError, match="coordinates beyond"):
        ray_segment(light(), [2 * lim, 0, 0], [1, 0, 0], dtype=dt)
    with pytest.raises(ValueError, match="light position beyond"):
        ray_segment(light(pos=(0, -2 * lim, 0)), [0, 0, 0], [1, 0, 0], dtype=dt)
    # at the limit: opposite corners, ray from one to the other through the apex
    L = light(outer=45, rng=lim, pos=(-lim, -lim, -lim), axis=(1, 1, 1))
    te, tx, hit = ray_segment(L, [lim, lim, lim], [-1, -1, -1], dtype=dt)
    assert hit and np.isfinite(tx)
    dist = 2 * math.sqrt(3) * lim
    assert float(te) == pytest.approx(dist - lim, rel=1e-5)
    assert float(tx) == pytest.approx(dist, rel=1e-5)


# --------------------------------------------------------------------------------------
# Moved from test_mutants_engine.py: a surviving mutant of engine/cone.py in a mutation run
# showed this case untested.
# --------------------------------------------------------------------------------------

# -- engine/cone.py: a ray exactly parallel to a generator -------------------------------------
# Unit directions 30 deg off the axis of a 30 deg cone for which the quadratic's leading
# coefficient A = sin^2 dz^2 - cos^2 (dx^2 + dy^2) rounds to exactly 0 (found by a search
# over azimuths and ulps of dz): the linear case of engine/cone.py's _segment_local.
_GENERATOR_PARALLEL = np.array([[-0.06200178584788676, 0.4961408857891806, 0.8660254037844387],
                                [-0.3919070015760715, -0.31049782948621885, 0.8660254037844387],
                                [-0.48133407146621154, -0.13534220201311895, 0.8660254037844387]])


@pytest.mark.parametrize("height", [1.0, 3.0])
def test_ray_parallel_to_a_generator_from_the_axis_stays_lit_to_the_range(height):
    import math

    from umbra.engine.cone import Spotlight, ray_segment, _normalise_rows

    light = Spotlight(position=[0.0, 0.0, 0.0], direction=[0.0, 0.0, 1.0],
                      outer_angle=math.radians(30), inner_angle=math.radians(20), range=10.0,
                      intensity=1.0)
    d = _GENERATOR_PARALLEL
    np.testing.assert_array_equal(_normalise_rows(d), d)          # already unit rows
    # From a point on the axis the ray runs parallel to the cone's surface, inside it,
    # until it leaves the range ball: t in [0, t_ball], |o + t d| = 10.
    o = np.array([[0.0, 0.0, height]])
    t_enter, t_exit, hit = ray_segment(light, np.repeat(o, 3, axis=0), d)
    od = height * d[:, 2]
    t_ball = -od + np.sqrt(od * od - height * height + 100.0)
    assert hit.tolist() == [True, True, True]
    np.testing.assert_array_equal(t_enter, 0.0)
    np.testing.assert_allclose(t_exit, t_ball, rtol=1e-12)

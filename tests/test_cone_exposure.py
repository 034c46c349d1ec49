"""Spotlight validation, the light frame, and the exposure falloffs at their edges.

References are the closed forms in engine/cone.py's docstrings, evaluated directly (math module) at the
edges, and mpmath for the frame's orthonormality.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from umbra.engine.cone import (
    MAX_MAGNITUDE_F32,
    MAX_MAGNITUDE_F64,
    Spotlight,
    angular_falloff,
    distance_falloff,
    exposure,
)

DEG = math.pi / 180


def spot(**kw):
    base = dict(position=[1, 2, 3], direction=[0, 0, 2], outer_angle=30 * DEG,
                inner_angle=20 * DEG, range=10.0, intensity=3.0)
    base.update(kw)
    return Spotlight(**base)


# -- validation

@pytest.mark.parametrize("kw, msg", [
    (dict(position=[0, np.nan, 0]), "position"),
    (dict(position=[0, 0]), "position"),
    (dict(direction=[0, 0, 0]), "direction"),
    (dict(direction=[np.inf, 0, 1]), "direction"),
    (dict(outer_angle=0.0, inner_angle=0.0), "outer_angle"),
    (dict(outer_angle=math.pi / 2), "outer_angle"),
    (dict(outer_angle=np.nan), "outer_angle"),
    (dict(inner_angle=40 * DEG), "inner_angle"),
    (dict(inner_angle=0.0), "inner_angle"),
    (dict(inner_angle=-0.1), "inner_angle"),
    (dict(range=0.0), "range"),
    (dict(range=-1.0), "range"),
    (dict(range=np.inf), "range"),
    (dict(intensity=-1e-9), "intensity"),
    (dict(intensity=np.nan), "intensity"),
    (dict(color=[1, -1, 0]), "color"),
    (dict(color="red"), "color"),
])
def test_validation_errors(kw, msg):
    with pytest.raises(ValueError, match=msg):
        spot(**kw)


def test_fields_are_normalised_and_read_only():
    L = spot(direction=[0, 3, 4])
    np.testing.assert_allclose(L.direction, [0, 0.6, 0.8], rtol=0, atol=1e-16)
    assert L.position.dtype == L.direction.dtype == L.color.dtype == np.float64
    for arr in (L.position, L.direction, L.color):
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 5.0
    with pytest.raises(dataclasses.FrozenInstanceError, match="range"):
        L.range = 3.0
    assert L.range == spot().range
    assert L == spot(direction=[0, 3, 4]) and hash(L) == hash(spot(direction=[0, 3, 4]))
    assert spot(inner_angle=30 * DEG).inner_angle == spot().outer_angle  # hard edge ok


@pytest.mark.parametrize("axis", [[0, 0, 1], [0, 0, -1], [1, 0, 0], [0, -1, 0],
                                  [1e-9, 0, -1], [-1e-9, 1e-9, -1], [0.3, -0.4, 0.5],
                                  # z = -0.0 takes the other branch of the sign in
                                  # Duff et al.'s construction.
                                  [1.0, 0.0, -0.0], [0.0, 1.0, -0.0]])
@pytest.mark.parametrize("dtype, tol", [(np.float64, 4e-16), (np.float32, 3e-7)])
def test_basis_is_a_rotation_to_the_light_frame(axis, dtype, tol):
    L = spot(direction=axis)
    B = L.basis(dtype)
    assert B.dtype == dtype
    B = B.astype(float)
    # orthonormal, right-handed, last row the axis: a few ulp of the dtype
    np.testing.assert_allclose(B @ B.T, np.eye(3), atol=tol * 4)
    assert np.linalg.det(B) == pytest.approx(1.0, abs=tol * 4)
    np.testing.assert_allclose(B[2], L.direction, atol=tol)
    np.testing.assert_allclose(B @ L.direction, [0, 0, 1], atol=tol * 4)


# -- falloffs at their edges

def test_angular_falloff_edges():
    co, ci = math.cos(30 * DEG), math.cos(20 * DEG)
    assert angular_falloff(co, co, ci) == 0.0
    assert angular_falloff(ci, co, ci) == 1.0
    assert angular_falloff(np.nextafter(co, 0), co, ci) == 0.0
    assert angular_falloff(1.0, co, ci) == 1.0
    mid = (co + ci) / 2
    assert angular_falloff(mid, co, ci) == pytest.approx(0.5, abs=1e-14)  # mid rounding / (ci - co)
    # smoothstep's slope is 0 at both edges: just inside it grows like 3 t^2
    t = 1e-6
    assert angular_falloff(co + t * (ci - co), co, ci) == pytest.approx(3 * t * t, rel=1e-6)
    # equal angles: a step, 1 from the edge inward
    assert angular_falloff(co, co, co) == 1.0
    assert angular_falloff(np.nextafter(co, 0), co, co) == 0.0
    f32 = angular_falloff(np.float32(co), np.float32(co), np.float32(ci))
    assert f32.dtype == np.float32 and f32 == 0.0


def test_distance_falloff_edges():
    R = 10.0
    assert distance_falloff(0.0, R) == 1.0
    assert distance_falloff(R, R) == 0.0
    assert distance_falloff(2 * R, R) == 0.0
    assert distance_falloff(1e300, R) == 0.0
    d = 5.0
    assert distance_falloff(d, R) == pytest.approx((1 - (d / R) ** 4) ** 2 / (d * d + 1), rel=1e-15)
    # just inside the range it vanishes quadratically: (4 e / R)^2 / (R^2 + 1)
    e = 1e-6
    assert distance_falloff(R - e, R) == pytest.approx((4 * e / R) ** 2 / (R * R + 1), rel=1e-4)


def test_exposure_values():
    L = spot()
    p = L.position
    on_axis = p + [0, 0, 4]
    want = 3.0 * 1.0 * (1 - (4 / 10) ** 4) ** 2 / 17
    assert exposure(L, on_axis) == pytest.approx(want, rel=1e-15)
    assert exposure(L, p) == 3.0          # the apex: cos theta := 1, D(0) = 1
    # exactly on the outer and inner cones
    for ang, a in ((30, 0.0), (20, 1.0)):
        x = p + 5 * np.array([math.sin(ang * DEG), 0, math.cos(ang * DEG)])
        got = exposure(L, x)
        assert got == pytest.approx(3.0 * a * (1 - 0.5 ** 4) ** 2 / 26, abs=1e-12)
    assert exposure(L, p + [0, 0, 10]) == 0.0    # at range
    assert exposure(L, p + [0, 0, -1]) == 0.0    # behind the apex
    pts = p + np.random.default_rng(0).uniform(-12, 12, (500, 3))
    e64 = exposure(L, pts)
    e32 = exposure(L, pts, dtype=np.float32)
    assert e32.dtype == np.float32 and e64.shape == (500,)
    # float32: cos theta to ~1e-7, times the smoothstep slope 1.5/(ci - co) ~ 20: 1e-5 I
    np.testing.assert_allclose(e32, e64, rtol=0, atol=1e-5 * L.intensity)
    assert np.all(e64 >= 0) and np.all(e64 <= L.intensity)


finite = st.floats(allow_nan=False, allow_infinity=False)
LIMIT = {np.float64: MAX_MAGNITUDE_F64, np.float32: MAX_MAGNITUDE_F32}


def log_uniform(lo_exp, hi_exp):
    return st.one_of(st.just(0.0), st.builds(lambda e, s: s * min(10.0 ** e, 10.0 ** hi_exp),
                                             st.floats(lo_exp, hi_exp),
                                             st.sampled_from([-1.0, 1.0])))


@settings(max_examples=400, deadline=None)
@given(st.data(), st.sampled_from([np.float32, np.float64]), st.floats(0.001, 89.99),
       st.floats(0.0, 1.0))
def test_exposure_finite_over_the_accepted_domain(data, dtype, outer, frac):
    """Light position, point, range and intensity log-uniform over the whole accepted
    domain of the dtype; now and then anything finite, which must raise or answer."""
    top = math.log10(LIMIT[dtype])
    mag = log_uniform(-6, top)
    pos = data.draw(st.tuples(mag, mag, mag))
    x = np.array(data.draw(st.tuples(mag, mag, mag)))
    if data.draw(st.booleans()):  # near the light
        x = np.clip(np.asarray(pos) + x / 10 ** data.draw(st.floats(0, top + 6)),
                    -LIMIT[dtype], LIMIT[dtype])
    rng = 10 ** data.draw(st.floats(-6, top))
    inten = 10 ** data.draw(st.floats(-6, 38 if dtype is np.float32 else 308))
    wild = data.draw(st.integers(0, 9)) == 0
    if wild:
        x = np.array(data.draw(st.tuples(finite, finite, finite)))
        pos = data.draw(st.tuples(finite, finite, finite))
        rng = data.draw(st.floats(1e-6, 1.7e308))
    L = spot(position=pos, range=rng, intensity=inten, outer_angle=outer * DEG,
             inner_angle=max(outer * frac, 1e-4) * DEG)
    if max(np.max(np.abs(x)), np.max(np.abs(L.position)), rng) > LIMIT[dtype]:
        with pytest.raises(ValueError, match=np.dtype(dtype).name):
            exposure(L, x, dtype=dtype)
        return
    e = exposure(L, np.array([x, L.position, L.position + 1e-300]), dtype=dtype)
    assert np.all(np.isfinite(e)) and np.all(e >= 0) and np.all(e <= L.intensity)
    assert e[1] == pytest.approx(L.intensity, rel=1e-6)


def test_exposure_reviewer_case_far_apart():
    """Regression: light at (-1e308, 0, 0), point at (1e308, 1e308, -1e308) returned
    NaN in float64 (x - p overflowed). Beyond the limit it now raises; at the limit the
    same geometry is exact."""
    L = spot(position=[-1e308, 0, 0], direction=[1, 0, 0])
    with pytest.raises(ValueError, match="float64"):
        exposure(L, [1e308, 1e308, -1e308], dtype=np.float64)
    lim = MAX_MAGNITUDE_F64
    L = spot(position=[-lim, 0, 0], direction=[2, 1, -1], range=lim, intensity=1e300)
    assert exposure(L, [lim, lim, -lim]) == 0.0          # sqrt(6) lim > range
    d = 0.5 * lim                                         # on the axis, inside the range
    x = L.position + d * L.direction
    want = 1e300 * (1 - 0.5 ** 4) ** 2 / (d * d)
    assert exposure(L, x) == pytest.approx(want, rel=1e-12)
    L32 = spot(position=[-1e18, 0, 0], direction=[1, 0, 0], range=1e18, intensity=1e38)
    x32 = [-1e18 + 5e17, 0, 0]
    assert float(exposure(L32, x32, dtype=np.float32)) == pytest.approx(
        1e38 * (1 - 0.5 ** 4) ** 2 / 25e34, rel=1e-5)
    with pytest.raises(ValueError, match="intensity"):
        exposure(spot(intensity=1e39), [0, 0, 0], dtype=np.float32)


def test_falloffs_reject_non_finite_and_bad_parameters():
    with pytest.raises(ValueError):
        distance_falloff(np.nan, 1.0)
    with pytest.raises(ValueError):
        distance_falloff(1.0, 0.0)
    with pytest.raises(ValueError):
        distance_falloff(1.0, np.inf)
    with pytest.raises(ValueError):
        angular_falloff(np.inf, 0.5, 0.6)
    with pytest.raises(ValueError):
        angular_falloff(np.float32(0.5), -1e300, 1e300)   # was NaN in float32
    with pytest.raises(ValueError):
        angular_falloff(0.5, 0.7, 0.6)


def test_exposure_rejects_non_finite():
    with pytest.raises(ValueError):
        exposure(spot(), [[0, 0, np.nan]])
    with pytest.raises(ValueError):
        exposure(spot(), [[0, 0]])

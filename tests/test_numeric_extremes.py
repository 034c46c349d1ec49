"""Numeric helpers at the extremes their docstrings promise.

A helper's docstring states its range and its edge cases (``wrap_angle`` into
[-pi, pi), a falloff exactly 0 at the range and 1 at the apex, a step where the cone's
edges meet, the input's dtype kept, no NaN where an intermediate overflows); the suite
checked them at ordinary values, where a clamp dropped or a bound made strict changes
nothing (issue 19). Here each promise is checked at its edge. This found a real bug:
``wrap_angle`` of the float just below -pi returned +pi, outside [-pi, pi) (fixed in
both forms of the world step)."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.engine.cone import angular_falloff, distance_falloff
from umbra.game.world.guards import turn_towards, wrap_angle

PI = np.pi
EDGES = np.array([PI, -PI, np.nextafter(-PI, -np.inf), np.nextafter(PI, np.inf),
                  np.nextafter(PI, 0.0), 3 * PI, -3 * PI, 2 * PI, -2 * PI, 0.0, -0.0, 1e6, -1e6,
                  np.nextafter(-3 * PI, -np.inf)])


def test_wrap_angle_stays_in_its_half_open_range_at_the_edges():
    w = wrap_angle(EDGES)
    assert (w >= -PI).all() and (w < PI).all(), w
    assert wrap_angle(PI) == -PI and wrap_angle(-PI) == -PI
    assert wrap_angle(np.nextafter(-PI, -np.inf)) == -PI
    # a plus a multiple of 2 pi: the same direction.
    np.testing.assert_allclose(np.cos(w), np.cos(EDGES), atol=1e-9)
    np.testing.assert_allclose(np.sin(w), np.sin(EDGES), atol=1e-9)
    x = np.random.default_rng(0).uniform(-50.0, 50.0, 200_000)
    wx = wrap_angle(x)
    assert wx.min() >= -PI and wx.max() < PI
    assert np.signbit(wrap_angle(-0.0)) == np.signbit((-0.0 + PI) % (2 * PI) - PI)


def test_the_compiled_wrap_gives_the_same_bits():
    from umbra.game.world.compiled.common import wrap_

    x = np.concatenate([EDGES, np.random.default_rng(1).uniform(-20.0, 20.0, 64)])
    got = np.array([wrap_(float(v)) for v in x])
    np.testing.assert_array_equal(got.view(np.int64), wrap_angle(x).view(np.int64))


def test_turn_towards_at_no_step_a_full_step_and_across_pi():
    h, e = turn_towards(1.0, 2.5, 0.0)
    assert h == 1.0 and e == pytest.approx(1.5, abs=1e-15)
    h, e = turn_towards(1.0, 2.5, PI)
    assert h == 2.5 and e == 0.0
    h, e = turn_towards(1.0, 0.5, 0.125)           # a turn to the negative side
    assert h == 0.875 and e == pytest.approx(0.375, abs=1e-15)
    # Short way round: from 3 to -3 is +0.283 through pi, not -6 the long way.
    h, e = turn_towards(3.0, -3.0, 0.1)
    assert h == pytest.approx(3.1, abs=1e-12) and e == pytest.approx(2 * PI - 6.0 - 0.1, abs=1e-12)
    h, e = turn_towards(3.0, -3.0, 1.0)
    assert h == pytest.approx(-3.0, abs=1e-12) and e == 0.0
    # Exactly opposite: the error is pi, at the top of its [0, pi] range.
    _, e = turn_towards(0.0, PI, 0.0)
    assert e == PI
    hs, es = turn_towards(EDGES, -EDGES, 0.5)
    assert (hs >= -PI).all() and (hs < PI).all() and (es >= 0).all() and (es <= PI).all()


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_angular_falloff_at_its_edges_and_as_a_step(dtype):
    co, ci = np.cos(np.radians(30.0)), np.cos(np.radians(20.0))
    ct = np.array([co, ci, 1.0, -1.0, 2.0, -2.0], dtype)
    a = angular_falloff(ct, float(dtype(co)), float(dtype(ci)))
    assert a.dtype == dtype
    np.testing.assert_array_equal(a, np.array([0, 1, 1, 0, 1, 0], dtype))
    mid = angular_falloff(np.array([(co + ci) / 2], dtype), co, ci)
    assert mid[0] == pytest.approx(0.5, abs=1e-6)
    # Equal edges: a step, 1 at the edge itself; at the ends of [-1, 1] too.
    step = angular_falloff(np.array([0.5, np.nextafter(dtype(0.5), dtype(0.0)), 1.0], dtype), 0.5, 0.5)
    np.testing.assert_array_equal(step, np.array([1, 0, 1], dtype))
    np.testing.assert_array_equal(angular_falloff(np.array([1.0, 0.99], dtype), 1.0, 1.0), [1, 0])
    np.testing.assert_array_equal(angular_falloff(np.array([-1.0, 0.0], dtype), -1.0, -1.0), [1, 1])
    np.testing.assert_array_equal(angular_falloff(np.array([-1.0, 1.0], dtype), -1.0, 1.0), [0, 1])


def test_angular_falloff_of_python_scalars_is_float64_and_bad_edges_raise():
    assert angular_falloff(0.5, 0.0, 1.0).dtype == np.float64
    for co, ci in [(0.6, 0.5), (-1.5, 0.5), (0.5, 1.5)]:
        with pytest.raises(ValueError, match="need -1 <= cos_outer <= cos_inner <= 1"):
            angular_falloff(0.5, co, ci)
    with pytest.raises(ValueError):
        angular_falloff(np.nan, 0.0, 1.0)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_distance_falloff_is_one_at_the_apex_and_exactly_zero_from_the_range_on(dtype):
    R = 6.0
    d = np.array([0.0, R, np.nextafter(dtype(R), dtype(np.inf)), 2 * R, 1e30,
                  np.finfo(dtype).max, np.nextafter(dtype(R), dtype(0.0))], dtype)
    with np.errstate(all="raise"):
        f = distance_falloff(d, R)
    assert f.dtype == dtype
    assert f[0] == 1.0 and (f[1:6] == 0.0).all() and f[6] > 0.0
    assert not np.isnan(f).any()
    # The window at half the range: (1 - 1/16)^2 / (9 + 1).
    assert distance_falloff(3.0, R) == pytest.approx((15 / 16) ** 2 / 10, rel=1e-15)
    # A tiny range: every positive distance is past it, none gives NaN (float64 only: a
    # range below float32's smallest number rounds to 0 there, and 0/0 is NaN at d = 0).
    g = distance_falloff(np.array([0.0, 1e-300, 1.0]), 1e-300)
    assert g[0] == 1.0 and (g[1:] == 0.0).all()


def test_distance_falloff_rejects_a_range_that_is_not_positive_and_finite():
    for r in (0.0, -1.0, np.inf, np.nan):
        with pytest.raises(ValueError):
            distance_falloff(1.0, r)
    with pytest.raises(ValueError):
        distance_falloff(np.inf, 5.0)

"""An independent high-precision reference for ``umbra.engine.cone.ray_segment``.

The implementation solves the cone quadratic. The reference never forms it: it works
on the membership margin along the ray, in world coordinates and in mpmath (40
digits),

    m(t) = min((x - p).a - |x - p| cos(alpha), R - |x - p|),   x = o + t d,

which is >= 0 exactly on the lit volume V. m is concave in t (a linear function minus
a norm, and a constant minus a norm), so its superlevel set {m >= 0} is one interval:
golden-section search finds a maximiser, bisection on either side finds the two
crossings. The tests in this module check the reference itself on configurations with
closed-form answers, so the hard-case suite does not trust an untested oracle.
"""

from __future__ import annotations

import math

import mpmath
import pytest

from umbra.engine.cone import Spotlight

DPS = 40
_GOLD = (math.sqrt(5) - 1) / 2


class RefSegment:
    """Reference interval of one ray; ``hit`` False when m never gets above 0."""

    def __init__(self, hit, t_enter, t_exit, m_max, slope_enter, slope_exit, scale):
        self.hit = hit
        self.t_enter = t_enter
        self.t_exit = t_exit
        self.m_max = m_max
        self.slope_enter = slope_enter
        self.slope_exit = slope_exit
        self.scale = scale

    def tolerance(self, dm: float, end: str) -> float:
        """Forward-error bound of a t endpoint from a backward error ``dm`` on m.

        An implementation that rounds positions by |dx| <= dm/2 moves m by at most dm
        (m is 2-Lipschitz in x since cos(alpha) <= 1), hence the crossing by about
        dm / |m'(t)|. Ends fixed by 0 or t_max (slope None) are exact.
        """
        slope = self.slope_enter if end == "enter" else self.slope_exit
        if slope is None:
            return dm
        return dm / max(abs(slope), 1e-300) + dm


def _mp_vec(v):
    return [mpmath.mpf(float(x)) for x in v]


def ref_segment(light: Spotlight, origin, direction, t_max=math.inf) -> RefSegment:
    with mpmath.workdps(DPS):
        p = _mp_vec(light.position)
        a = _mp_vec(light.direction)
        na = mpmath.sqrt(sum(x * x for x in a))
        a = [x / na for x in a]
        c = mpmath.mpf(light.cos_outer)
        R = mpmath.mpf(light.range)
        o = _mp_vec(origin)
        d = _mp_vec(direction)
        nd = mpmath.sqrt(sum(x * x for x in d))
        d = [x / nd for x in d]
        rel = [o[i] - p[i] for i in range(3)]

        def m(t):
            x = [rel[i] + t * d[i] for i in range(3)]
            r = mpmath.sqrt(sum(xi * xi for xi in x))
            return min(sum(x[i] * a[i] for i in range(3)) - c * r, R - r)

        dist = mpmath.sqrt(sum(x * x for x in rel))
        scale = float(max(1, R, dist))
        T = dist + R
        if t_max < T:
            T = mpmath.mpf(float(t_max))
        if T <= 0:  # nothing of positive length can lie in [0, t_max]
            return RefSegment(False, 0.0, 0.0, -1.0, None, None, scale)

        # golden section for the max of the concave m on [0, T]
        lo, hi = mpmath.mpf(0), T
        g = mpmath.mpf(_GOLD)
        x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
        f1, f2 = m(x1), m(x2)
        for _ in range(160):
            if f1 < f2:
                lo, x1, f1 = x1, x2, f2
                x2 = lo + g * (hi - lo)
                f2 = m(x2)
            else:
                hi, x2, f2 = x2, x1, f1
                x1 = hi - g * (hi - lo)
                f1 = m(x1)
        cands = [(m(mpmath.mpf(0)), mpmath.mpf(0)), (m(T), T), (f1, x1), (f2, x2)]
        m_max, t_star = max(cands, key=lambda v: v[0])
        if m_max <= 0:
            return RefSegment(False, 0.0, 0.0, float(m_max), None, None, scale)

        def crossing(inside, outside):
            for _ in range(150):
                mid = (inside + outside) / 2
                if m(mid) >= 0:
                    inside = mid
                else:
                    outside = mid
            return inside

        h = mpmath.mpf(10) ** (-DPS // 2) * scale
        if m(mpmath.mpf(0)) >= 0:
            te, se = mpmath.mpf(0), None
        else:
            te = crossing(t_star, mpmath.mpf(0))
            se = float((m(te + h) - m(te)) / h)
        if m(T) >= 0:
            tx, sx = T, None
        else:
            tx = crossing(t_star, T)
            sx = float((m(tx) - m(tx - h)) / h)
        return RefSegment(True, float(te), float(tx), float(m_max), se, sx, scale)


def assert_segment_close(got, ref: RefSegment, dm: float, label=""):
    """Compare one (t_enter, t_exit, hit) with the reference.

    Where both hit, each end must be within ``ref.tolerance(dm)``. Where only one
    side reports a hit, the reference's peak margin must be within ``dm`` of 0: the
    whole ray is then within the backward error of the boundary (tangent rays, rays
    grazing the apex, a ray lying along a generator), so either answer is correct
    for an input perturbed by ``dm``.
    """
    te, tx, hit = (float(got[0]), float(got[1]), bool(got[2]))
    assert math.isfinite(te) and math.isfinite(tx), label
    if hit:
        assert 0.0 <= te < tx, (label, te, tx)
    if hit and ref.hit:
        assert abs(te - ref.t_enter) <= ref.tolerance(dm, "enter"), (
            label, "enter", te, ref.t_enter, ref.tolerance(dm, "enter"))
        assert abs(tx - ref.t_exit) <= ref.tolerance(dm, "exit"), (
            label, "exit", tx, ref.t_exit, ref.tolerance(dm, "exit"))
    elif hit != ref.hit:
        assert abs(ref.m_max) <= dm, (label, "hit mismatch", hit, ref.hit, ref.m_max, dm)


# --------------------------------------------------------------------------------
# The reference checked on closed forms.

def _light(**kw):
    base = dict(position=[0, 0, 0], direction=[0, 0, 1], outer_angle=math.radians(30),
                inner_angle=math.radians(20), range=10.0, intensity=1.0)
    base.update(kw)
    return Spotlight(**base)


def test_reference_axis_ray():
    # From behind the apex along the axis: enters at the apex (t=5), leaves at R.
    r = ref_segment(_light(), [0, 0, -5], [0, 0, 1])
    assert r.hit
    assert r.t_enter == pytest.approx(5.0, abs=1e-30)
    assert r.t_exit == pytest.approx(15.0, abs=1e-30)


def test_reference_horizontal_chord():
    # Horizontal ray at height z, offset h from the axis: the circle chord of radius
    # z tan(alpha), centred where the ray passes the axis.
    L = _light()
    z, h = 4.0, 1.0
    r = ref_segment(L, [-20, h, z], [1, 0, 0])
    half = math.sqrt((z * math.tan(L.outer_angle)) ** 2 - h * h)
    assert r.t_enter == pytest.approx(20 - half, abs=1e-13)
    assert r.t_exit == pytest.approx(20 + half, abs=1e-13)


def test_reference_miss_and_mirror():
    L = _light()
    assert not ref_segment(L, [0, 0, -1], [0, 0, -1]).hit      # only the mirrored nappe
    assert not ref_segment(L, [-20, 0, -4], [1, 0, 0]).hit     # crosses the mirror only
    assert not ref_segment(L, [0, 0, 20], [0, 0, 1]).hit       # beyond the range ball


def test_reference_origin_inside_and_tmax():
    L = _light()
    r = ref_segment(L, [0, 0, 2], [0, 0, 1], t_max=3.0)
    assert r.hit and r.t_enter == 0.0 and r.t_exit == 3.0
    assert r.slope_enter is None and r.slope_exit is None

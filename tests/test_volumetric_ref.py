"""The numpy references of the volumetric integral agree with each other (no GL)."""

import numpy as np
import pytest
from scipy import integrate

from umbra.engine.cone import Spotlight
from umbra.engine import volumetric_ref as ref


def _light(outer_deg=30.0, inner_deg=None, rng=8.0, intensity=10.0):
    inner = outer_deg if inner_deg is None else inner_deg
    return Spotlight(position=(1.0, 3.0, -2.0), direction=(0.2, -1.0, 0.3),
                     outer_angle=np.radians(outer_deg), inner_angle=np.radians(inner),
                     range=rng, intensity=intensity)


def _rays_into(light, n, seed, spread=0.6):
    """Rays from random origins aimed at random points of the lit volume."""
    rng = np.random.default_rng(seed)
    basis = light.basis()
    # targets inside the cone: random angle within outer, random distance < range
    th = light.outer_angle * np.sqrt(rng.random(n)) * 0.95
    ph = 2 * np.pi * rng.random(n)
    r = light.range * (0.05 + 0.9 * rng.random(n))
    local = np.column_stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)]) * r[:, None]
    targets = light.position + local @ basis
    origins = targets + rng.normal(size=(n, 3)) * light.range * spread * 2
    dirs = targets - origins
    return origins, dirs / np.linalg.norm(dirs, axis=1, keepdims=True)


def test_phase_hg_normalised():
    for g in (0.0, 0.3, -0.5, 0.8):
        val, _ = integrate.quad(lambda c: 2 * np.pi * ref.phase_hg(c, g), -1, 1, epsabs=0, epsrel=1e-12)
        assert val == pytest.approx(1.0, rel=1e-9)


@pytest.mark.parametrize("falloff", ["soft", "inverse_square"])
@pytest.mark.parametrize("outer", [3.0, 30.0, 80.0])
def test_closed_form_matches_quadrature(falloff, outer):
    light = _light(outer)
    o, w = _rays_into(light, 12, seed=int(outer) + len(falloff))
    t_max = np.full(len(o), np.inf)
    t_max[::3] = np.linalg.norm(o[::3] - light.position, axis=1)  # some rays stop early
    cf = ref.closed_form(light, o, w, t_max, density=0.05, falloff=falloff)
    q = np.array([ref.quadrature(light, o[i], w[i], t_max[i], density=0.05, falloff=falloff,
                                 hard_edge=True) for i in range(len(o))])
    assert np.all(np.isfinite(cf)) and np.any(cf > 0)
    np.testing.assert_allclose(cf, q, rtol=1e-7, atol=1e-14)


def test_closed_form_far_and_miss():
    light = _light(25.0)
    # a ray from 10 km away through the apex region stays accurate (atan2 difference form)
    o = light.position + np.array([1e4, 0.5, 0.0])
    w = (light.position + light.direction * 4.0) - o
    w /= np.linalg.norm(w)
    cf = ref.closed_form(light, o[None], w[None], density=1.0, falloff="soft")[0]
    q = ref.quadrature(light, o, w, density=1.0, falloff="soft", hard_edge=True, epsrel=1e-11)
    assert cf == pytest.approx(q, rel=1e-7)
    # a ray pointing away from the cone: exactly 0
    miss = ref.closed_form(light, o[None], -w[None], density=1.0)[0]
    assert miss == 0.0


def test_camera_at_apex_soft_is_finite():
    light = _light(40.0)
    o = np.array(light.position)[None]
    w = np.array(light.direction)[None]
    cf = ref.closed_form(light, o, w, density=1.0, falloff="soft")[0]
    # straight down the axis from the apex: int_0^R dt/(t^2+1) = atan(R)
    assert cf == pytest.approx(light.intensity / (4 * np.pi) * np.arctan(light.range), rel=1e-12)


def test_quadrature_design_falloff_smaller_than_soft():
    # the range window only removes light: design <= soft, and both positive
    light = _light(30.0, 20.0)
    o, w = _rays_into(light, 6, seed=3)
    for i in range(len(o)):
        d = ref.quadrature(light, o[i], w[i], density=0.1, falloff="design")
        s = ref.quadrature(light, o[i], w[i], density=0.1, falloff="soft")
        assert 0 <= d <= s


def test_phase_and_extinction_in_integrand():
    light = _light(30.0, 20.0)
    o, w = _rays_into(light, 1, seed=5)
    base = ref.quadrature(light, o[0], w[0], density=0.1)
    ext = ref.quadrature(light, o[0], w[0], density=0.1, extinction=0.2)
    fwd = ref.quadrature(light, o[0], w[0], density=0.1, phase_g=0.6)
    assert 0 < ext < base
    assert fwd != pytest.approx(base)


def test_shadow_breakpoints_and_quadrature():
    from umbra.engine import occlusion
    light = Spotlight(position=(0.0, 4.0, 0.0), direction=(0.0, -1.0, 0.0),
                      outer_angle=np.radians(40), inner_angle=np.radians(30), range=6.0,
                      intensity=10.0)
    occ = occlusion.Occluders(np.array([[-0.5, 2.0, -0.5]]), np.array([[0.5, 2.5, 0.5]]))
    # horizontal ray at y = 1, under the box: crosses its shadow (top face: |x| < 0.5 * 3 / 1.5 = 1.0)
    o, w = np.array([-5.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])
    val, breaks = ref.quadrature(light, o, w, density=0.1, occluders=occ, return_breaks=True)
    shadow = [b for b in breaks if abs(abs(b - 5.0) - 1.0) < 1e-6]
    assert len(shadow) == 2
    lit = ref.quadrature(light, o, w, density=0.1)
    # the removed part equals the integral over the shadow interval
    removed = integrate.quad(lambda t: ref.integrand(light, o, w, [t], density=0.1)[0],
                             4.0, 6.0, epsrel=1e-11)[0]
    assert val == pytest.approx(lit - removed, rel=1e-7)

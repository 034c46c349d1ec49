"""Reference values of the volumetric in-scattering integral (pure numpy/scipy, no GL).

The volumetric pass estimates, per pixel and per visible spotlight, the single
scattering integral along the view ray o + t w (w unit, t in [0, t_max])

    L = int_{t0}^{t1}  sigma_s * p(cos_s) * I * A(cos_theta(t)) * D(d(t)) * V(t)
                       * exp(-sigma_t * (t + d(t)))  dt

where [t0, t1] is the ray's segment inside the lit volume (``umbra.engine.cone.ray_segment``,
clipped to ``t_max``), d(t) the distance to the apex, A and D the angular and distance
falloff of ``umbra.engine.cone``, V the visibility of the point from the apex
(``umbra.engine.occlusion`` on the CPU, the shadow map on the GPU), p the phase function at the
scattering angle s between the light's travel direction and the direction back to the
camera (``cos_s = -w . (x - apex)/d``), sigma_s the scattering density and sigma_t the
extinction coefficient. The result is radiance per unit light colour.

Two references live here:

- :func:`closed_form` for a hard-edged cone (inner = outer angle, A a step), no shadows,
  no extinction, isotropic phase and an unwindowed inverse-square falloff. With
  d(t)^2 = h^2 + (t - tc)^2 (h the ray's distance to the apex, tc its closest-approach
  parameter) the integral is elementary::

      int dt / (h^2 + (t - tc)^2 + e) = [atan((t - tc)/h') ] / h',   h' = sqrt(h^2 + e)

  with e = 1 for the game's 1/(d^2 + 1) form and e = 0 for the pure 1/d^2.
- :func:`quadrature` for the full integrand (real falloffs, shadows, phase, extinction):
  adaptive Gauss-Kronrod (``scipy.integrate.quad``) with breakpoints where the integrand
  is not smooth: the shadow boundaries (found by bisection on the visibility), the
  inner-cone crossings (smoothstep has a jump in its second derivative there) and the
  falloff peak at tc.

Falloff modes (``falloff`` argument; the GPU pass has the same switch,
``RenderSettings.vl_falloff``):

``"design"``
    The game's windowed inverse square ``clamp(1 - (d/R)^4, 0, 1)^2 / (d^2 + 1)``.
``"soft"``
    ``1 / (d^2 + 1)``: the closed form's test case.
``"inverse_square"``
    ``1 / d^2`` (infinite at the apex; only for rays that keep away from it).
"""

from __future__ import annotations

import numpy as np
from scipy import integrate

from umbra.engine import cone
from umbra.engine.cone import Spotlight

__all__ = [
    "FALLOFFS",
    "phase_hg",
    "closest_approach",
    "closed_form",
    "integrand",
    "shadow_breakpoints",
    "quadrature",
]

FALLOFFS = ("design", "soft", "inverse_square")
"""Names of the distance falloff modes, in the order of the shader's VL_FALLOFF codes."""

_INV_4PI = 1.0 / (4.0 * np.pi)


def phase_hg(cos_s, g: float = 0.0):
    """Henyey-Greenstein phase function (per steradian; integrates to 1 over the sphere).

    Parameters
    ----------
    cos_s : array_like
        Cosine of the scattering angle (1 = forward scattering: looking into the light).
    g : float
        Asymmetry in (-1, 1); 0 gives the isotropic 1/(4 pi).

    Returns
    -------
    ndarray
        ``(1 - g^2) / (4 pi (1 + g^2 - 2 g cos_s)^{3/2})``.
    """
    cos_s = np.asarray(cos_s, dtype=np.float64)
    if g == 0.0:
        return np.full_like(cos_s, _INV_4PI)
    denom = 1.0 + g * g - 2.0 * g * cos_s
    return (1.0 - g * g) * _INV_4PI / (denom * np.sqrt(denom))


def closest_approach(light: Spotlight, origins, dirs):
    """Closest-approach parameter tc and distance h of each ray to the light's apex.

    Parameters
    ----------
    light : Spotlight
    origins, dirs : array_like, shape (N, 3)
        Ray origins and directions (normalised here).

    Returns
    -------
    tc, h : ndarray, shape (N,)
        ``d(t)^2 = h^2 + (t - tc)^2``. h is measured as the length of the perpendicular
        (not sqrt(|o - p|^2 - tc^2)), which cancels for far origins.
    """
    o = np.atleast_2d(np.asarray(origins, np.float64))
    w = np.atleast_2d(np.asarray(dirs, np.float64))
    w = w / np.linalg.norm(w, axis=1, keepdims=True)
    rel = light.position - o
    tc = np.einsum("ij,ij->i", rel, w)
    perp = o + tc[:, None] * w - light.position
    return tc, np.linalg.norm(perp, axis=1)


def _soft_term(falloff: str) -> float:
    if falloff == "soft":
        return 1.0
    if falloff == "inverse_square":
        return 0.0
    raise ValueError(f"the closed form needs falloff 'soft' or 'inverse_square', got {falloff!r}")


def closed_form(light: Spotlight, origins, dirs, t_max=np.inf, *, density: float = 1.0,
                falloff: str = "soft"):
    """In-scattered radiance of a hard-edged, unshadowed cone, in closed form.

    Parameters
    ----------
    light : Spotlight
        Its ``outer_angle`` bounds the lit volume; A is taken as 1 inside it (the
        hard-edged case inner = outer; ``inner_angle`` is ignored).
    origins, dirs : array_like, shape (N, 3)
        View rays (directions normalised here).
    t_max : float or (N,) array
        Where each ray stops (the depth buffer).
    density : float
        Scattering density sigma_s (per metre); isotropic phase 1/(4 pi), no extinction.
    falloff : {"soft", "inverse_square"}
        1/(d^2 + 1) or 1/d^2 (no range window: the range only cuts the segment).

    Returns
    -------
    ndarray, shape (N,)
        ``k I / h' * [atan((t1 - tc)/h') - atan((t0 - tc)/h')]`` with k = sigma_s/(4 pi),
        evaluated as one ``atan2`` of the difference, which neither cancels when both
        angles approach +-pi/2 (a far segment) nor breaks for wide cones (the angle
        difference is in [0, pi), where atan2 with a positive first argument is exact).
        0 where the ray misses the lit volume.
    """
    e = _soft_term(falloff)
    o = np.atleast_2d(np.asarray(origins, np.float64))
    w = np.atleast_2d(np.asarray(dirs, np.float64))
    w = w / np.linalg.norm(w, axis=1, keepdims=True)
    t0, t1, hit = cone.ray_segment(light, o, w, t_max)
    tc, h = closest_approach(light, o, w)
    hp = np.sqrt(h * h + e)
    a, b = t0 - tc, t1 - tc
    with np.errstate(divide="ignore", invalid="ignore"):
        # atan(b/h') - atan(a/h') = atan2((b - a) h', h'^2 + a b) for b >= a.
        dtheta = np.arctan2((b - a) * hp, hp * hp + a * b)
        val = density * _INV_4PI * light.intensity * dtheta / hp
    return np.where(hit & (hp > 0), val, 0.0)


def _distance_term(d, light: Spotlight, falloff: str):
    if falloff == "design":
        return cone.distance_falloff(d, light.range)
    if falloff == "soft":
        return 1.0 / (d * d + 1.0)
    if falloff == "inverse_square":
        with np.errstate(divide="ignore"):
            return 1.0 / (d * d)
    raise ValueError(f"falloff must be one of {FALLOFFS}, got {falloff!r}")


def integrand(light: Spotlight, origin, direction, t, *, density: float = 1.0,
              extinction: float = 0.0, phase_g: float = 0.0, falloff: str = "design",
              occluders=None, hard_edge: bool = False):
    """The in-scattering integrand at parameters ``t`` of one ray.

    Parameters
    ----------
    light : Spotlight
    origin, direction : array_like, shape (3,)
        The view ray (direction normalised here).
    t : array_like, shape (M,)
        Ray parameters (metres).
    density, extinction, phase_g : float
        sigma_s, sigma_t and Henyey-Greenstein g.
    falloff : str
        One of :data:`FALLOFFS`.
    occluders : umbra.engine.occlusion.Occluders, optional
        Boxes that shadow the light (visibility from ``umbra.engine.occlusion.visibility``).
    hard_edge : bool
        Take A as the step at the outer angle (the closed form's case).

    Returns
    -------
    ndarray, shape (M,)
        Radiance per metre per unit colour; exactly 0 outside the lit volume.
    """
    o = np.asarray(origin, np.float64)
    w = np.asarray(direction, np.float64)
    w = w / np.linalg.norm(w)
    t = np.atleast_1d(np.asarray(t, np.float64))
    x = o[None, :] + t[:, None] * w[None, :]
    rel = x - light.position
    d = np.linalg.norm(rel, axis=1)
    safe = np.where(d > 0, d, 1.0)
    cos_t = np.where(d > 0, rel @ light.direction / safe, 1.0)
    if hard_edge:
        a = (cos_t >= light.cos_outer).astype(np.float64)
    else:
        a = cone.angular_falloff(cos_t, light.cos_outer, light.cos_inner)
    inside = (cos_t >= light.cos_outer) & (d <= light.range)
    f = density * light.intensity * a * _distance_term(d, light, falloff)
    cos_s = np.where(d > 0, -(rel @ w) / safe, 1.0)
    f = f * phase_hg(cos_s, phase_g)
    if extinction > 0.0:
        f = f * np.exp(-extinction * (t + d))
    if occluders is not None:
        from umbra.engine.occlusion import visibility  # only the shadowed case needs it
        f = f * np.asarray(visibility(occluders, light, x), np.float64)
    return np.where(inside, f, 0.0)


def shadow_breakpoints(light: Spotlight, origin, direction, t0: float, t1: float,
                       occluders, *, samples: int = 2048, iterations: int = 48):
    """Ray parameters in (t0, t1) where the visibility from the apex changes.

    The visibility along the ray is sampled at ``samples`` points; every change between
    neighbours is refined by ``iterations`` bisection steps (all changes at once). A
    shadow thinner than (t1 - t0)/samples can be missed; the occluders of a level are
    boxes of decimetres or more seen along metres of ray, so 2048 samples leave a wide
    margin.

    Returns
    -------
    ndarray
        Sorted breakpoints (possibly empty).
    """
    from umbra.engine.occlusion import visibility

    o = np.asarray(origin, np.float64)
    w = np.asarray(direction, np.float64)
    w = w / np.linalg.norm(w)
    ts = np.linspace(t0, t1, samples)

    def vis(tt):
        return np.asarray(visibility(occluders, light, o + tt[:, None] * w), np.float64) > 0.5

    v = vis(ts)
    idx = np.nonzero(v[1:] != v[:-1])[0]
    if idx.size == 0:
        return np.empty(0)
    lo, hi = ts[idx].copy(), ts[idx + 1].copy()
    vlo = v[idx]
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        same = vis(mid) == vlo
        lo = np.where(same, mid, lo)
        hi = np.where(same, hi, mid)
    return np.sort(0.5 * (lo + hi))


def quadrature(light: Spotlight, origin, direction, t_max: float = np.inf, *,
               density: float = 1.0, extinction: float = 0.0, phase_g: float = 0.0,
               falloff: str = "design", occluders=None, hard_edge: bool = False,
               epsrel: float = 1e-9, return_breaks: bool = False):
    """The in-scattering integral of one ray by adaptive quadrature.

    Parameters are those of :func:`integrand`, plus ``t_max`` (where the ray stops) and
    the relative tolerance ``epsrel`` of ``scipy.integrate.quad``.

    Returns
    -------
    float
        The integral over the ray's segment inside the lit volume (0 if it misses).
    breaks : ndarray
        Only with ``return_breaks``: the breakpoints given to ``quad``.

    Notes
    -----
    ``quad`` converges to machine precision only on smooth pieces; the breakpoints
    split the segment where the integrand jumps (shadow boundaries) or has a kink in a
    low derivative (the inner-cone crossings of the smoothstep, the closest approach
    of the 1/d^2 form).
    """
    o = np.asarray(origin, np.float64)
    w = np.asarray(direction, np.float64)
    w = w / np.linalg.norm(w)
    t0, t1, hit = cone.ray_segment(light, o, w, t_max)
    if not hit:
        return (0.0, np.empty(0)) if return_breaks else 0.0
    t0, t1 = float(t0), float(t1)
    breaks = []
    tc, _ = closest_approach(light, o[None], w[None])
    breaks.append(float(tc[0]))
    if not hard_edge and light.inner_angle < light.outer_angle:
        core = Spotlight(light.position, light.direction, light.inner_angle,
                         light.inner_angle, light.range)
        c0, c1, chit = cone.ray_segment(core, o, w, t_max)
        if chit:
            breaks += [float(c0), float(c1)]
    if occluders is not None:
        breaks += list(shadow_breakpoints(light, o, w, t0, t1, occluders))
    breaks = np.array(sorted(b for b in breaks if t0 < b < t1))

    def f(t):
        return float(integrand(light, o, w, np.array([t]), density=density,
                               extinction=extinction, phase_g=phase_g, falloff=falloff,
                               occluders=occluders, hard_edge=hard_edge)[0])

    val, _err = integrate.quad(f, t0, t1, points=breaks if breaks.size else None,
                               limit=400, epsabs=0.0, epsrel=epsrel)
    return (val, breaks) if return_breaks else val

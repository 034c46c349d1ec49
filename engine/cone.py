"""The spotlight model shared by the renderer and the gameplay code.

A spotlight is the front nappe of a circular cone (apex ``position``, unit axis
``direction``, half-angle ``outer_angle``) cut by the ball of radius ``range`` around
the apex. This module is the single source of truth for that lit volume, its angular
and distance falloff and the segment a ray spends inside it;
``shaders/common/cone.glsl`` mirrors it line for line and ``tests/test_cone_glsl.py``
runs both on the same inputs.

Every function works in the light's own frame (apex at the origin, axis along +z):
world coordinates are translated and rotated first, so a level laid out 10 km from the
world origin loses nothing to cancellation, even in float32.

Float32 path
------------
``dtype=np.float32`` reproduces the GPU operation for operation: the apex, axis and
cosines are rounded to float32 exactly as the renderer uploads them as uniforms, the
light frame is built in float32 by the same formula as ``cone_basis`` and every later
operation is rounded to float32 in the same order as the GLSL (which marks its
variables ``precise`` so that the compiler may not fuse multiply-adds). Ray directions
are normalised in float64 before rounding in both paths; the GLSL functions take
already normalised directions.

Accepted domain
---------------
Every coordinate (points, ray origins, the light's position) and the range must be at
most :data:`MAX_MAGNITUDE_F64` = 1e150 m in absolute value in the float64 path and
:data:`MAX_MAGNITUDE_F32` = 1e18 m in the float32 path; float32 exposure also needs
``intensity <= MAX_INTENSITY_F32`` (1e38). Within these limits no difference, square
or product formed here (or in cone.glsl) can overflow, and every function returns
finite values for finite input. Beyond them ``ray_segment`` and ``exposure`` raise
``ValueError`` naming the dtype instead of returning NaN or a clamped, wrong finite
answer (x - p overflowed at 1e308; R*R at 1e154, or 1.8e19 in float32). Squares of
magnitudes below ~1e-154 (float32: 1e-19) underflow; the errors that causes are far
below the absolute floor of the tolerances (``scale >= 1 m``, docs/accuracy.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "MAX_INTENSITY_F32",
    "MAX_MAGNITUDE_F32",
    "MAX_MAGNITUDE_F64",
    "Spotlight",
    "angular_falloff",
    "check_magnitudes",
    "distance_falloff",
    "exposure",
    "ray_segment",
]

_DTYPES = (np.float32, np.float64)

#: Largest accepted |coordinate| (any component of a point, ray origin or light
#: position) and range in the float64 path. The algorithms square and multiply
#: differences of these: |x - p| <= 2 sqrt(3) L, so every square, discriminant and
#: product stays below ~24 L^2 = 2.4e301, well inside float64 (1.8e308).
MAX_MAGNITUDE_F64 = 1e150
#: The same limit for the float32 path (the GPU's arithmetic): 24 L^2 = 2.4e37 stays
#: below the float32 maximum 3.4e38. cone.glsl squares the same quantities, so this
#: is also the domain in which the shaders are exact to their tolerances.
MAX_MAGNITUDE_F32 = 1e18
#: Largest intensity for float32 exposure (float32 overflows at 3.4e38).
MAX_INTENSITY_F32 = 1e38


def _check_dtype(dtype) -> type:
    dt = np.dtype(dtype).type
    if dt not in _DTYPES:
        raise ValueError(f"dtype must be float32 or float64, got {np.dtype(dtype)}")
    return dt


def _finite_vector(name: str, value, shape=(3,)) -> np.ndarray:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a 3-vector of numbers, got {value!r}") from exc
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr}")
    return arr


def _finite_scalar(name: str, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number, got {value!r}") from exc
    if not np.isfinite(x):
        raise ValueError(f"{name} must be finite, got {x}")
    return x


def _magnitude_limit(dt) -> float:
    return MAX_MAGNITUDE_F32 if dt is np.float32 else MAX_MAGNITUDE_F64


def check_magnitudes(light: Spotlight, *points, dtype=np.float64) -> None:
    """Raise unless ``light`` and ``points`` lie in the accepted domain of ``dtype``.

    Parameters
    ----------
    light : Spotlight
        Its position components and its range must be <= the limit.
    *points : ndarray, shape (N, 3)
        Already finite float64 coordinates (points, ray origins).
    dtype : {np.float64, np.float32}
        Selects the limit: :data:`MAX_MAGNITUDE_F64` (1e150) or
        :data:`MAX_MAGNITUDE_F32` (1e18).

    Raises
    ------
    ValueError
        If a coordinate or the range exceeds the limit; the message names the dtype.
    """
    dt = _check_dtype(dtype)
    lim = _magnitude_limit(dt)
    name = np.dtype(dt).name
    if np.any(np.abs(light.position) > lim):
        raise ValueError(f"light position beyond {lim:g} m is outside the {name} path's "
                         f"accepted domain, got {light.position}")
    if light.range > lim:
        raise ValueError(f"range beyond {lim:g} m is outside the {name} path's accepted "
                         f"domain, got {light.range}")
    for pts in points:
        if pts.size and np.max(np.abs(pts)) > lim:
            raise ValueError(f"coordinates beyond {lim:g} m are outside the {name} path's "
                             f"accepted domain")


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, dtype=np.float64)
    arr.setflags(write=False)
    return arr


def _normalise_rows(v: np.ndarray) -> np.ndarray:
    """Unit rows; scaled by the largest component first so that 1e-200 or 1e200 long
    vectors neither underflow nor overflow when squared."""
    m = np.max(np.abs(v), axis=-1, keepdims=True)
    if np.any(m == 0):
        raise ValueError("direction vectors must be non-zero")
    w = v / m
    return w / np.sqrt(np.sum(w * w, axis=-1, keepdims=True))


def _onb(n: np.ndarray, dt) -> np.ndarray:
    """Rows (u, v, n) of a right-handed orthonormal frame around unit ``n``.

    Duff et al. 2017, "Building an orthonormal basis, revisited" (JCGT 6(1)): no
    branch on a "least aligned axis" and no precision loss near n = -z, unlike
    Frisvad's original. ``sign`` is taken with ``>= 0`` (not copysign) because GLSL's
    ``sign()`` returns 0 at 0; cone.glsl uses the same comparison.
    """
    n = n.astype(dt)
    one = dt(1.0)
    x, y, z = n[0], n[1], n[2]
    s = one if z >= 0 else -one
    a = -one / (s + z)
    b = x * y * a
    u = np.array([one + s * x * x * a, s * b, -s * x], dtype=dt)
    v = np.array([b, s + y * y * a, -y], dtype=dt)
    return np.stack([u, v, n]).astype(dt)


@dataclass(frozen=True)
class Spotlight:
    """A spotlight: apex, axis, cone half-angles, range, intensity and colour.

    Parameters
    ----------
    position : array_like, shape (3,)
        Apex of the cone, metres, world frame.
    direction : array_like, shape (3,)
        Axis of the cone; any non-zero length, stored normalised.
    outer_angle : float
        Half-angle of the lit cone in radians, ``0 < outer_angle < pi/2``.
    inner_angle : float
        Half-angle of the fully lit core in radians, ``0 < inner_angle <= outer_angle``.
        Equal angles give a hard-edged cone.
    range : float
        Radius of the ball around the apex that bounds the lit volume, metres, > 0.
    intensity : float
        Scale of the irradiance, >= 0.
    color : array_like, shape (3,)
        Linear RGB colour, finite and >= 0. Default white.

    Raises
    ------
    ValueError
        If any field is non-finite, has the wrong shape, the direction is zero, the
        angles are out of order or range, ``range <= 0`` or ``intensity < 0``.

    Notes
    -----
    ``position``, ``direction`` and ``color`` are stored as read-only float64 arrays.
    """

    position: np.ndarray
    direction: np.ndarray
    outer_angle: float
    inner_angle: float
    range: float
    intensity: float = 1.0
    color: np.ndarray = field(default_factory=lambda: np.ones(3))

    def __post_init__(self):
        pos = _finite_vector("position", self.position)
        d = _finite_vector("direction", self.direction)
        if not np.any(d):
            raise ValueError("direction must be non-zero")
        d = _normalise_rows(d)
        outer = _finite_scalar("outer_angle", self.outer_angle)
        inner = _finite_scalar("inner_angle", self.inner_angle)
        if not 0.0 < outer < np.pi / 2:
            raise ValueError(f"outer_angle must be in (0, pi/2) radians, got {outer}")
        if not 0.0 < inner <= outer:
            raise ValueError(
                f"inner_angle must be in (0, outer_angle={outer}] radians, got {inner}")
        rng = _finite_scalar("range", self.range)
        if rng <= 0.0:
            raise ValueError(f"range must be > 0, got {rng}")
        inten = _finite_scalar("intensity", self.intensity)
        if inten < 0.0:
            raise ValueError(f"intensity must be >= 0, got {inten}")
        col = _finite_vector("color", self.color)
        if np.any(col < 0):
            raise ValueError(f"color must be >= 0, got {col}")
        for name, value in (("position", _readonly(pos)), ("direction", _readonly(d)),
                            ("color", _readonly(col)), ("outer_angle", outer),
                            ("inner_angle", inner), ("range", rng), ("intensity", inten)):
            object.__setattr__(self, name, value)

    # Arrays make the generated __eq__/__hash__ useless; compare by value instead.
    def __eq__(self, other):
        if not isinstance(other, Spotlight):
            return NotImplemented
        return (np.array_equal(self.position, other.position)
                and np.array_equal(self.direction, other.direction)
                and np.array_equal(self.color, other.color)
                and (self.outer_angle, self.inner_angle, self.range, self.intensity)
                == (other.outer_angle, other.inner_angle, other.range, other.intensity))

    def __hash__(self):
        return hash((self.position.tobytes(), self.direction.tobytes(), self.color.tobytes(),
                     self.outer_angle, self.inner_angle, self.range, self.intensity))

    @property
    def cos_outer(self) -> float:
        """cos(outer_angle), the value the shaders receive."""
        return float(np.cos(self.outer_angle))

    @property
    def cos_inner(self) -> float:
        """cos(inner_angle), the value the shaders receive."""
        return float(np.cos(self.inner_angle))

    def basis(self, dtype=np.float64) -> np.ndarray:
        """Rows (u, v, axis) of the light frame.

        ``basis() @ (x - position)`` puts the apex at the origin and the axis on +z;
        ``cone_basis`` in cone.glsl builds the same matrix.

        Parameters
        ----------
        dtype : {np.float64, np.float32}
            float32 computes the frame from the float32-rounded axis in float32, as
            the GPU does.

        Returns
        -------
        ndarray, shape (3, 3)
            Orthonormal, right-handed (det = +1).
        """
        return _onb(self.direction, _check_dtype(dtype))


# ----------------------------------------------------------------------------------
# Falloffs


def _float_array(name: str, x) -> np.ndarray:
    try:
        arr = np.asarray(x)
        if arr.dtype not in (np.float32, np.float64):
            arr = arr.astype(np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numbers, got {x!r}") from exc
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def angular_falloff(cos_theta, cos_outer, cos_inner):
    """Smooth angular falloff ``smoothstep(cos_outer, cos_inner, cos_theta)``.

    Parameters
    ----------
    cos_theta : array_like
        Cosine of the angle between the axis and the direction to the point.
    cos_outer, cos_inner : float
        Cosines of the outer and inner half-angles, ``cos_outer <= cos_inner``.

    Returns
    -------
    ndarray
        In [0, 1], same dtype as ``cos_theta`` (float64 for Python scalars). When
        ``cos_outer == cos_inner`` it is a step: 1 where ``cos_theta >= cos_outer``.

    Raises
    ------
    ValueError
        If ``cos_theta`` is not finite, or unless ``-1 <= cos_outer <= cos_inner <= 1``.
    """
    ct = _float_array("cos_theta", cos_theta)
    co_, ci_ = _finite_scalar("cos_outer", cos_outer), _finite_scalar("cos_inner", cos_inner)
    if not -1.0 <= co_ <= ci_ <= 1.0:
        raise ValueError(f"need -1 <= cos_outer <= cos_inner <= 1, got {co_}, {ci_}")
    return _angular(ct, cos_outer, cos_inner)


def _angular(ct, cos_outer, cos_inner):
    dt = ct.dtype.type
    co, ci = dt(cos_outer), dt(cos_inner)
    zero, one = dt(0.0), dt(1.0)
    if ci == co:
        # GLSL smoothstep is undefined for equal edges; an explicit step is not.
        return np.where(ct >= co, one, zero).astype(dt)
    t = np.clip((ct - co) / (ci - co), zero, one)
    return t * t * (dt(3.0) - dt(2.0) * t)


def distance_falloff(d, range):
    """Windowed inverse-square falloff ``clamp(1 - (d/R)^4, 0, 1)^2 / (d^2 + 1)``.

    Parameters
    ----------
    d : array_like
        Distance to the apex, metres, >= 0.
    range : float
        The light's range R; the falloff is exactly 0 for ``d >= R``.

    Returns
    -------
    ndarray
        In [0, 1], 1 at d = 0, same dtype as ``d`` (float64 for Python scalars).

    Raises
    ------
    ValueError
        If ``d`` is not finite or ``range`` is not finite and > 0.
    """
    d = _float_array("d", d)
    r = _finite_scalar("range", range)
    if r <= 0.0:
        raise ValueError(f"range must be > 0, got {r}")
    return _distance(d, range)


def _distance(d, range):
    dt = d.dtype.type
    zero, one = dt(0.0), dt(1.0)
    with np.errstate(over="ignore", invalid="ignore"):
        r = d / dt(range)
        r2 = r * r
        w = np.clip(one - r2 * r2, zero, one)
        # d*d overflows to inf only where w is already 0: 0/inf = 0, no NaN.
        return w * w / (d * d + one)


# ----------------------------------------------------------------------------------
# Frame transform


def _as_points(name: str, x) -> tuple[np.ndarray, bool]:
    arr = np.asarray(x, dtype=np.float64)
    single = arr.ndim == 1
    if single:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3) or (3,), got {np.shape(x)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr, single


def _to_local(light: Spotlight, pts: np.ndarray, dt) -> np.ndarray:
    """(x - p) rotated into the light frame, in dtype ``dt``, as the GPU does it."""
    # Callers have run check_magnitudes: |pts|, |p| <= L, so the difference cannot
    # overflow and its squares stay finite.
    basis = light.basis(dt)
    with np.errstate(over="ignore", invalid="ignore"):
        rel = pts.astype(dt) - light.position.astype(dt)
        return _rotate(basis, rel)


def _rotate(basis: np.ndarray, v: np.ndarray) -> np.ndarray:
    # Explicit (x + y) + z order per row: the order GLSL's mat3 * vec3 evaluates in.
    out = np.empty_like(v)
    for i in range(3):
        out[:, i] = (basis[i, 0] * v[:, 0] + basis[i, 1] * v[:, 1]) + basis[i, 2] * v[:, 2]
    return out


# ----------------------------------------------------------------------------------
# Ray / lit volume


def _segment_local(o, d, cos_outer, rng, t_max, dt):
    """Vectorised twin of ``cone_ray_segment_local``; every line has a GLSL partner.

    Works on a parameter s shifted to the point of the ray closest to the apex
    (t = t0 + s): the quadratic coefficients then stay of the size of the lit volume
    however far the origin is, the ball is simply |s| <= sqrt(R^2 - h^2), and every
    "unbounded" end can be clamped to +-2R, which keeps divisions finite.
    """
    zero, one, two = dt(0.0), dt(1.0), dt(2.0)
    c = dt(cos_outer)
    R = dt(rng)
    ox, oy, oz = o[:, 0], o[:, 1], o[:, 2]
    dx, dy, dz = d[:, 0], d[:, 1], d[:, 2]

    t0 = -((ox * dx + oy * dy) + oz * dz)
    px = ox + t0 * dx
    py = oy + t0 * dy
    pz = oz + t0 * dz
    big = two * R

    # Ball |x| <= R: s in [-sb, sb].
    h2 = (px * px + py * py) + pz * pz
    disc_b = R * R - h2
    ball_ok = disc_b >= zero
    sb = np.sqrt(np.maximum(disc_b, zero))

    # Double cone g(s) = sin^2 z^2 - cos^2 (x^2 + y^2) >= 0, g = A s^2 + 2 B s + C.
    # sin^2 as (1-c)(1+c): 1-c is exact for c in [0.5, 1] (Sterbenz), 1-c*c is not,
    # which matters for narrow cones (0.1 deg: 1-c = 1.5e-6).
    s2 = (one - c) * (one + c)
    c2 = c * c
    A = s2 * (dz * dz) - c2 * (dx * dx + dy * dy)
    B = s2 * (pz * dz) - c2 * (px * dx + py * dy)
    C = s2 * (pz * pz) - c2 * (px * px + py * py)
    disc = B * B - A * C
    sq = np.sqrt(np.maximum(disc, zero))
    q = -(B + np.where(B >= zero, sq, -sq))
    q_ok = q != zero
    near = np.where(q_ok, C / np.where(q_ok, q, one), zero)
    # q/A is only formed where it lands inside +-2R; beyond that its exact value cannot
    # matter (the ball cuts it) and A may be 0 (ray parallel to a generator).
    far_ok = np.abs(q) < big * np.abs(A)
    far_clamped = np.where((A > zero) == (q >= zero), big, -big)
    far = np.where(far_ok, q / np.where(far_ok, A, one), far_clamped)
    lo_r = np.minimum(near, far)
    hi_r = np.maximum(near, far)

    # A > 0: the direction is inside the double cone, the line crosses both nappes and
    #   {g >= 0} is two half-lines; the front one is where z grows.
    #   disc < 0 is then only rounding (the line passes through the apex): take all
    #   and let the half-space z >= 0 decide.
    # A == 0 and B == 0: g is the constant C.
    # otherwise {g >= 0} is [lo_r, hi_r] (for A == 0, B != 0 the clamped far root
    #   turns it into the half-line of the linear equation).
    pos_a = A > zero
    const = (A == zero) & (B == zero)
    cl = np.where(pos_a, np.where(disc < zero, -big, np.where(dz > zero, hi_r, -big)),
                  np.where(const, np.where(C >= zero, -big, big),
                           np.where(disc < zero, big, lo_r)))
    ch = np.where(pos_a, np.where(disc < zero, big, np.where(dz > zero, big, lo_r)),
                  np.where(const, np.where(C >= zero, big, -big),
                           np.where(disc < zero, -big, hi_r)))

    # Front nappe only: half-space z = pz + s dz >= 0.
    zr_ok = np.abs(pz) < big * np.abs(dz)
    zr_clamped = np.where((pz > zero) == (dz > zero), -big, big)
    zr = np.where(zr_ok, -pz / np.where(zr_ok, dz, one), zr_clamped)
    z_in = pz >= zero
    hl = np.where(dz > zero, zr, np.where(dz < zero, -big, np.where(z_in, -big, big)))
    hh = np.where(dz > zero, big, np.where(dz < zero, zr, np.where(z_in, big, -big)))

    lo = np.maximum(np.maximum(-sb, cl), hl)
    hi = np.minimum(np.minimum(sb, ch), hh)
    t_enter = np.maximum(t0 + lo, zero)
    t_exit = np.minimum(t0 + hi, t_max)
    hit = ball_ok & (t_exit > t_enter)
    return np.where(hit, t_enter, zero), np.where(hit, t_exit, zero), hit


def ray_segment(light: Spotlight, origins, directions, t_max=np.inf, *, dtype=np.float64):
    """Interval of each ray inside the light's lit volume.

    The lit volume is ``V = {x : (x-p).a >= |x-p| cos(outer_angle), |x-p| <= range}``:
    the front nappe of the cone cut by the ball of radius ``range`` around the apex.
    V is closed and convex, so each ray meets it in one interval.

    Parameters
    ----------
    light : Spotlight
    origins : array_like, shape (N, 3) or (3,)
        Ray origins, world frame.
    directions : array_like, shape (N, 3) or (3,)
        Ray directions, any non-zero length (normalised here, in float64).
    t_max : float or array_like, shape (N,)
        The ray stops there (e.g. at the depth buffer); ``inf`` by default.
    dtype : {np.float64, np.float32}
        float32 reproduces ``cone_ray_segment_local`` in cone.glsl operation for
        operation.

    Returns
    -------
    t_enter, t_exit : ndarray, shape (N,)
        Distances along the normalised direction with ``0 <= t_enter < t_exit <=
        t_max`` where ``hit``; 0 where not hit. Always finite.
    hit : ndarray of bool, shape (N,)
        True where the ray spends a positive length inside V within [0, t_max].
        Rays that only touch V (tangent, or grazing the apex) report False.

    Raises
    ------
    ValueError
        On non-finite origins or directions, zero directions, NaN ``t_max``,
        mismatched shapes, or origins, light position or range beyond the dtype's
        limit (:data:`MAX_MAGNITUDE_F64` = 1e150, :data:`MAX_MAGNITUDE_F32` = 1e18).

    Notes
    -----
    Computed in the light frame with the stable quadratic roots
    ``q = -(b + sign(b) sqrt(disc))``, ``t = q/a, c/q``, intersecting three convex
    sets: {cone quadratic >= 0} (both nappes), the half-space in front of the apex and
    the ball. The sum of the three is V exactly, so the mirrored nappe, the apex,
    origins inside V and rays parallel to a generator need no case of their own.
    """
    dt = _check_dtype(dtype)
    o, single = _as_points("origins", origins)
    d, single_d = _as_points("directions", directions)
    if o.shape[0] != d.shape[0]:
        if o.shape[0] == 1:
            o = np.broadcast_to(o, d.shape)
        elif d.shape[0] == 1:
            d = np.broadcast_to(d, o.shape)
        else:
            raise ValueError(f"origins {o.shape} and directions {d.shape} differ in length")
    n = o.shape[0]
    tm = np.asarray(t_max, dtype=np.float64)
    if np.any(np.isnan(tm)):
        raise ValueError("t_max must not be NaN")
    if tm.ndim > 1 or (tm.ndim == 1 and tm.shape[0] != n):
        raise ValueError(f"t_max must be a scalar or shape ({n},), got {tm.shape}")
    with np.errstate(over="ignore"):  # t_max beyond float32 is +inf: no limit
        tm = np.broadcast_to(tm, (n,)).astype(dt)
    check_magnitudes(light, o, dtype=dt)
    d = _normalise_rows(d)
    with np.errstate(all="ignore"):
        ol = _to_local(light, o, dt)
        dl = _rotate(light.basis(dt), d.astype(dt))
        t_enter, t_exit, hit = _segment_local(ol, dl, light.cos_outer, light.range, tm, dt)
    if single and single_d:
        return t_enter[0], t_exit[0], hit[0]
    return t_enter, t_exit, hit


def _exposure_local(x, cos_outer, cos_inner, rng, intensity, dt):
    """Vectorised twin of ``cone_exposure_local``."""
    zero, one = dt(0.0), dt(1.0)
    d2 = (x[:, 0] * x[:, 0] + x[:, 1] * x[:, 1]) + x[:, 2] * x[:, 2]
    d = np.sqrt(d2)
    pos = d > zero
    # The apex itself counts as on the axis (cos theta = 1), so A = 1 there.
    cos_t = np.where(pos, x[:, 2] / np.where(pos, d, one), one)
    a = _angular(cos_t, dt(cos_outer), dt(cos_inner))
    return (dt(intensity) * a) * _distance(d, dt(rng))


def exposure(light: Spotlight, points, *, dtype=np.float64):
    """Unoccluded irradiance ``E = I * A * D`` of the light at each point.

    Parameters
    ----------
    light : Spotlight
    points : array_like, shape (N, 3) or (3,)
        World positions.
    dtype : {np.float64, np.float32}
        float32 reproduces ``cone_exposure_local`` in cone.glsl.

    Returns
    -------
    ndarray, shape (N,) (or a scalar for a single point)
        ``I * angular_falloff(cos theta) * distance_falloff(d)`` with theta the angle
        between the axis and the point seen from the apex and d its distance; the
        apex itself has cos theta = 1. Scalar intensity, not colour. Exactly 0
        outside the lit volume.

    Raises
    ------
    ValueError
        On non-finite points, a wrong shape, points, light position or range beyond
        the dtype's limit (:data:`MAX_MAGNITUDE_F64` = 1e150, :data:`MAX_MAGNITUDE_F32`
        = 1e18), or in float32 an intensity above :data:`MAX_INTENSITY_F32` (1e38).
    """
    dt = _check_dtype(dtype)
    pts, single = _as_points("points", points)
    check_magnitudes(light, pts, dtype=dt)
    if dt is np.float32 and light.intensity > MAX_INTENSITY_F32:
        raise ValueError(f"intensity beyond {MAX_INTENSITY_F32:g} overflows the float32 "
                         f"path, got {light.intensity}")
    with np.errstate(all="ignore"):
        x = _to_local(light, pts, dt)
        e = _exposure_local(x, light.cos_outer, light.cos_inner, light.range,
                            light.intensity, dt)
    return e[0] if single else e

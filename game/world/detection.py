"""Detection: how lit the player is, which guards perceive it, how fast their meters fill.

Everything here is the renderer's own light model: a sample point's exposure is

    E(x) = ambient + sum over spotlights l of  exposure_l(x) * visibility_l(x)

with :func:`umbra.engine.cone.exposure` (``I * A * D``) and the ray-cast visibility of
:mod:`umbra.engine.occlusion` (what the shadow maps approximate on the GPU), through
:func:`umbra.engine.occlusion.lit_exposure`. The player's light meter is the largest E over its
sample points, the very number the guards test against ``see_threshold``.

A guard g perceives the player when, for some sample point x,

* x is in g's view cone: the cone of g's own spotlight (apex at the lamp, its axis,
  sweep included) with the half-angle widened by ``peripheral_margin``, and
  ``|x - eye| <= view_distance``;
* x is in line of sight from g's eye (``guard_eye_height`` above its feet), tested
  against the level's static occluders and the other guards' bodies;
* E(x) > ``see_threshold``;

or when the player's centre is within ``close_radius`` on the floor and in line of
sight (a guard notices someone brushing past in the dark). The meter rate of a
perceiving guard is

    rate = fill_rate * stance_visibility * min(E_seen - see_threshold, 1)
           / (1 + (d / falloff_distance)^2)

(``E_seen`` the brightest perceived point, ``d`` the eye-to-player-centre distance; the
close-range term uses 1 for the exposure factor), and ``-decay_rate`` while unperceived.
A suspicious guard fills ``suspicious_gain`` times faster and does not drain
(:func:`update_meters`).
"""

from __future__ import annotations

import numpy as np

from umbra.engine.cone import exposure as cone_exposure  # noqa: F401  (re-exported for tests)
from umbra.engine.occlusion import lit_exposure


def _owners(n_lights: int, n_bodies: int) -> list[int]:
    """Per light, the body it ignores: lamps none (-1), the trailing lights their guard's."""
    lamps = n_lights - n_bodies
    if lamps < 0:
        raise ValueError(f"{n_bodies} bodies but only {n_lights} lights")
    return [-1] * lamps + list(range(n_bodies))


def point_exposure(occluders, lights, points, ambient: float, bodies=None) -> np.ndarray:
    """Exposure E (P,) of points (P, 3): ambient plus every spotlight, occlusion applied.

    Bodies occlude exactly as the renderer shadows with them: every light is blocked by
    the guards' body boxes except the lamp a guard carries, which ignores its own body
    (it is held in front of it). The player's body is never passed here, so it does not
    shadow its own sample points.

    Parameters
    ----------
    occluders : umbra.engine.occlusion.Occluders or None
        None: nothing casts shadows.
    lights : sequence of Spotlight
    points : array_like, shape (P, 3)
        World positions, metres (reshaped to (-1, 3)).
    ambient : float
        Added to every point.
    bodies : (box_min, box_max), each (G, 3), optional
        The guards' body boxes (:func:`umbra.game.world.bodies.guard_bodies`). The lights
        must then be in :func:`umbra.game.world.lights.level_lights` order: the level's lamps,
        then guard g's lamp as light ``len(lights) - G + g``.

    Returns
    -------
    ndarray of float64, shape (P,)
        ``ambient + lit_exposure(occluders, lights, points, bodies)``: scalar intensity,
        colour ignored.
    """
    pts = np.asarray(points, float).reshape(-1, 3)
    if len(lights) == 0:
        return np.full(len(pts), float(ambient))
    if bodies is None or len(bodies[0]) == 0:
        lit = lit_exposure(occluders, tuple(lights), pts)
    else:
        lit = lit_exposure(occluders, tuple(lights), pts, bodies[0], bodies[1],
                           _owners(len(lights), len(bodies[0])))
    return float(ambient) + np.asarray(lit, float).reshape(-1)


def _light_arrays(lights):
    pos = np.array([l.position for l in lights], float).reshape(-1, 3)
    axis = np.array([l.direction for l in lights], float).reshape(-1, 3)
    axis /= np.maximum(np.linalg.norm(axis, axis=1, keepdims=True), 1e-300)
    outer = np.array([l.outer_angle for l in lights], float)
    return pos, axis, outer


def in_view_cone(guard_lights, eyes, points, tuning) -> np.ndarray:
    """(G, P) whether points are inside each guard's view cone and view distance.

    ``guard_lights`` are the G guards' spotlights (as built by
    :func:`umbra.game.world.lights.guard_spotlight`), ``eyes`` (G, 3) their eye positions.

    Parameters
    ----------
    guard_lights : sequence of Spotlight, length G
        The view cone has the light's apex and axis and half-angle ``outer_angle +
        tuning.peripheral_margin`` (degrees, converted; capped at pi).
    eyes : array_like, shape (G, 3)
        Used only for the view distance.
    points : array_like, shape (P, 3)
    tuning : Tuning
        Supplies ``peripheral_margin`` (degrees) and ``view_distance`` (metres).

    Returns
    -------
    ndarray of bool, shape (G, P)
        True where the point is inside guard g's view cone and within
        ``view_distance`` of its eye. No occlusion and no light level are considered.
    """
    pts = np.asarray(points, float).reshape(-1, 3)
    apex, axis, outer = _light_arrays(guard_lights)
    v = pts[None, :, :] - apex[:, None, :]                       # (G, P, 3)
    dist = np.linalg.norm(v, axis=-1)
    cos_view = np.cos(np.minimum(outer + np.radians(tuning.peripheral_margin), np.pi))
    inside = np.einsum("gpk,gk->gp", v, axis) >= dist * cos_view[:, None]
    near = np.linalg.norm(pts[None] - np.asarray(eyes, float)[:, None], axis=-1) <= tuning.view_distance
    return inside & near


def line_of_sight(occluders, eyes, points, bodies=None) -> np.ndarray:
    """(G, P) whether each eye (G, 3) sees each point (P, 3) past the occluders.

    Parameters
    ----------
    occluders : umbra.engine.occlusion.Occluders
        Not None: its :meth:`segment_visible` is called.
    eyes : array_like, shape (G, 3)
    points : array_like, shape (P, 3)
    bodies : (box_min, box_max), each (G, 3), optional
        The guards' body boxes, in the same order as ``eyes``: eye g looks past every
        body but its own.

    Returns
    -------
    ndarray of bool, shape (G, P)
        True where the segment eye -> point meets no occluder (exact at both ends
        for boxes). All False, shape (G, 0) or (0, P), when either is empty.
    """
    eyes = np.asarray(eyes, float).reshape(-1, 3)
    pts = np.asarray(points, float).reshape(-1, 3)
    a = np.repeat(eyes, len(pts), axis=0)
    b = np.tile(pts, (len(eyes), 1))
    if len(a) == 0:
        return np.zeros((len(eyes), len(pts)), bool)
    if bodies is None or len(bodies[0]) == 0:
        vis = occluders.segment_visible(a, b)
    else:
        own = np.repeat(np.arange(len(eyes)), len(pts))
        vis = occluders.segment_visible(a, b, bodies[0], bodies[1], own)
    return np.asarray(vis, bool).reshape(len(eyes), len(pts))


def perceive(occluders, guard_lights, eyes, guard_xz, player_xz, points, exposure_pts, tuning,
             stance_visibility: float = 1.0, bodies=None):
    """Which guards perceive the player this step, and their meter fill rates.

    Parameters
    ----------
    occluders : umbra.engine.occlusion.Occluders
    guard_lights : sequence of Spotlight
        The G guards' carried lights, in guard order.
    eyes : (G, 3) array
    guard_xz : (G, 2) array
    player_xz : (2,) array
    points : (P, 3) array
        The player's sample points; ``points[1]`` is the body centre.
    exposure_pts : (P,) array
        Their exposures (:func:`point_exposure`).
    tuning : Tuning
    stance_visibility : float
        The stance's fill-rate multiplier.
    bodies : (box_min, box_max), each (G, 3), optional
        The guards' body boxes in guard order; they block the other guards' sight.

    Returns
    -------
    seen : (G, P) bool
        Point-wise sight (cone, distance, line of sight, light).
    perceived : (G,) bool
        Sight of any point, or the close-range rule.
    rate : (G,) float
        Meter fill rate per second (0 where not perceived).
    """
    G = len(guard_lights)
    pts = np.asarray(points, float).reshape(-1, 3)
    if G == 0:
        return np.zeros((0, len(pts)), bool), np.zeros(0, bool), np.zeros(0)
    e = np.asarray(exposure_pts, float).reshape(-1)
    eyes = np.asarray(eyes, float).reshape(G, 3)
    los = line_of_sight(occluders, eyes, pts, bodies)              # (G, P)
    lit = e > tuning.see_threshold                                 # (P,)
    seen = in_view_cone(guard_lights, eyes, pts, tuning) & los & lit[None, :]
    centre = pts[min(1, len(pts) - 1)]
    floor_d = np.linalg.norm(np.asarray(guard_xz, float).reshape(G, 2) - np.asarray(player_xz, float), axis=1)
    close = (floor_d <= tuning.close_radius) & los[:, min(1, len(pts) - 1)]
    d = np.linalg.norm(eyes - centre, axis=1)
    falloff = 1.0 / (1.0 + (d / tuning.falloff_distance) ** 2)
    e_seen = np.where(seen, e[None, :], -np.inf).max(axis=1)
    light_term = np.where(seen.any(axis=1), np.clip(e_seen - tuning.see_threshold, 0.0, 1.0), 0.0)
    light_term = np.where(close, 1.0, light_term)
    perceived = seen.any(axis=1) | close
    rate = np.where(perceived, tuning.fill_rate * stance_visibility * light_term * falloff, 0.0)
    return seen, perceived, rate


def update_meters(meter, perceived, rate, dt: float, tuning, suspicious=None) -> np.ndarray:
    """Fill perceiving guards' meters, drain the calm ones; clip to [0, alert_at].

    Staged alert (as in The Dark Mod): a guard that is already suspicious looks harder
    (its fill rate is multiplied by ``tuning.suspicious_gain``) and does not forget
    (its meter holds while it searches; it drains again once the guard gives up and
    returns to its route). So a player who keeps getting glimpsed, e.g. rushing
    through one beam after another, is caught even though each glimpse is short.

    Parameters
    ----------
    meter : ndarray, shape (G,)
        Current meters.
    perceived : ndarray of bool, shape (G,)
    rate : ndarray, shape (G,)
        Fill rates per second (:func:`perceive`).
    dt : float
        Seconds.
    tuning : Tuning
        Supplies ``decay_rate`` (per second), ``suspicious_gain`` and ``alert_at``
        (the upper clip).
    suspicious : ndarray of bool, shape (G,), optional
        Guards that are suspicious (searching) at the start of the step; None: none.

    Returns
    -------
    ndarray of float64, shape (G,)
        A new array: ``meter + rate * gain * dt`` where perceived (gain
        ``suspicious_gain`` for suspicious guards, else 1), ``meter`` for unperceiving
        suspicious guards, ``meter - decay_rate * dt`` elsewhere, clipped to
        [0, alert_at].
    """
    meter = np.asarray(meter, float)
    if suspicious is None:
        suspicious = np.zeros(meter.shape, bool)
    gain = np.where(suspicious, tuning.suspicious_gain, 1.0)
    drain = np.where(suspicious, 0.0, tuning.decay_rate)
    m = np.where(perceived, meter + rate * gain * dt, meter - drain * dt)
    return np.clip(m, 0.0, tuning.alert_at)

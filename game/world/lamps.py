"""The lamp rules: the player working switches, guards noticing dark lamps and relighting.

The readable form, which the reference step (:mod:`umbra.game.world.reference`) calls on
one world. The compiled step calls the twins of these functions of the same names in
:mod:`umbra.game.world.compiled.lamps` (numba kernels over B worlds, the same bits:
``tests/test_lamp_kernels.py`` compares each pair from random states); it calls
:func:`relight_path_end` (rare, it searches a path) and :class:`LampTables` itself.

* **Use.** The use input (the fifth input column, held when > 0.5) works the switch in
  reach (:func:`umbra.game.world.switches.switch_in_reach`) once per press: holding it
  does nothing more until it is released. Working a switch toggles its lamp at once,
  makes a noise guards within ``tuning.switch_noise`` hear, and holds the player still
  for ``tuning.use_seconds``. A press with no switch in reach does nothing.
* **Noticing.** A calm guard (patrolling or returning) that sees a lamp which should be
  lit (it is lit when the level starts) dark, that no guard has claimed and no guard gave
  up on, claims it: one of the lamp's witness points (its switch and its lit floor spot,
  :func:`umbra.game.world.switches.witness_points`) inside its view cone, within its view
  distance and in its line of sight (the same cone and occlusion code as for the player;
  bodies block it). The first guard in level order claims the first such lamp; the guard
  becomes suspicious of the switch (``World.guard_lamp`` names the lamp).
* **Relighting.** A guard with a lamp walks to the switch like any suspicious guard; at
  the end of its path within ``use_radius`` of the switch it stands ``relight_seconds``,
  then the lamp is lit and the guard returns to its patrol. A guard that sees or hears
  the player on the way drops the lamp and reacts as today; a lamp the player lights
  first sends its guard back; a guard that finds no way to the switch gives up after
  ``search_time`` (the search clock) and nobody comes for that lamp until the player
  works its switch again.
"""

from __future__ import annotations

import numpy as np

from umbra.game.level.model import Level
from umbra.game.world.arena import per_arena
from umbra.game.world.switches import switch_in_reach

NO_LAMP = -1
"""``World.guard_lamp`` of a guard that is not on its way to relight a lamp."""

BUSY_EPS = 1e-9
"""Seconds of work left below which a switch is done (so that ``use_seconds / dt`` whole
steps, not one more for a rounding crumb, hold the player still)."""

USE_COLUMN = 4
"""Index of the use column in an input row ``[move_x, move_z, sprint, sneak, use]``."""


def use_switches(level: Level, lamps_on, abandoned, ppos, use, held, busy, dt: float,
                 playing):
    """The use input of B worlds: which worlds work a switch this step.

    Parameters
    ----------
    level : Level
    lamps_on, abandoned : ndarray, shape (B, L), bool
        Lamp states and which lamps guards gave up on; not modified.
    ppos : ndarray, shape (B, 2)
        The players' positions at the start of the step.
    use, held, playing : ndarray, shape (B,), bool
        The use input this step, whether it was held the step before, and which worlds
        step.
    busy : ndarray, shape (B,)
        Seconds each player still stands working a switch after this step's.
    dt : float

    Returns
    -------
    lamps_on, abandoned : ndarray, shape (B, L), bool
        New arrays (the worked lamp toggled; a worked lamp is no longer given up on).
    busy : ndarray, shape (B,)
    switched : ndarray, shape (B,), bool
        The player worked a switch this step (the noise, and the freeze of this step).
    frozen : ndarray, shape (B,), bool
        The player stands still this step.
    """
    lamps_on = np.array(lamps_on, bool)
    abandoned = np.array(abandoned, bool)
    busy = np.asarray(busy, float)
    frozen = busy > BUSY_EPS
    new_busy = np.where(frozen, np.maximum(busy - dt, 0.0), 0.0)
    switched = np.zeros(len(busy), bool)
    press = np.asarray(use, bool) & ~np.asarray(held, bool) & ~frozen & np.asarray(playing, bool)
    if len(level.switch_lamps) and press.any():
        for b in np.flatnonzero(press):
            k = switch_in_reach(level, ppos[b])
            if k >= 0:
                lamps_on[b, k] = not lamps_on[b, k]
                abandoned[b, k] = False
                switched[b] = True
                new_busy[b] = max(level.tuning.use_seconds - dt, 0.0)   # this step counts
    return lamps_on, abandoned, new_busy, switched, frozen | switched


def heard_switch(gpos, ppos, switched, radius: float) -> np.ndarray:
    """(..., G) guards within ``radius`` (m, on the floor) of a player who worked a switch.

    ``gpos`` (..., G, 2), ``ppos`` (..., 2), ``switched`` (...,) bool."""
    d = gpos - np.asarray(ppos, float)[..., None, :]
    return np.asarray(switched, bool)[..., None] & (np.hypot(d[..., 0], d[..., 1]) <= radius)


def in_view(apex, axis, cos_view, eyes, points, view_distance: float) -> np.ndarray:
    """(G, P) points inside each guard's view cone and within its view distance.

    The view-cone test of the player's sample points (``detection.in_view_cone``), written
    out element by element so that it gives the same bits for one world or many.

    Parameters
    ----------
    apex, axis : ndarray, shape (G, 3)
        The guards' carried lights: apex and direction (re-normalised here).
    cos_view : ndarray, shape (G,)
        Cosine of each view cone's half-angle.
    eyes : ndarray, shape (G, 3)
    points : ndarray, shape (P, 3)
    view_distance : float
    """
    a = np.asarray(axis, float)
    n = np.maximum(np.sqrt((a[:, 0] ** 2 + a[:, 1] ** 2) + a[:, 2] ** 2), 1e-300)
    a0, a1, a2 = (a[:, k, None] / n[:, None] for k in range(3))
    v = np.asarray(points, float)[None] - np.asarray(apex, float)[:, None]      # (G, P, 3)
    dist = np.sqrt((v[..., 0] ** 2 + v[..., 1] ** 2) + v[..., 2] ** 2)
    dot = (v[..., 0] * a0 + v[..., 2] * a2) + v[..., 1] * a1
    w = np.asarray(points, float)[None] - np.asarray(eyes, float)[:, None]
    near = np.sqrt((w[..., 0] ** 2 + w[..., 1] ** 2) + w[..., 2] ** 2) <= view_distance
    return (dot >= dist * np.asarray(cos_view, float)[:, None]) & near


def claimable(level: Level, lamps_on, guard_lamp, abandoned) -> np.ndarray:
    """(..., L) bool: lamps a guard would come to relight if it saw them.

    Dark, lit when the level starts, with a switch (a guard walks to it: a lamp without
    one, dark only in a state made by hand, has nowhere to be relit), not claimed by a
    guard (``guard_lamp`` (..., G)) and not given up on."""
    L = len(level.lamps)
    gl = np.asarray(guard_lamp)
    claimed = (gl[..., None] == np.arange(L)).any(axis=-2) if gl.shape[-1] else \
        np.zeros(np.shape(lamps_on), bool)
    return (~np.asarray(lamps_on, bool) & relightable(level)
            & ~claimed & ~np.asarray(abandoned, bool))


def relightable(level: Level) -> np.ndarray:
    """(L,) bool: the lamps a guard may relight, those lit when the level starts that
    have a switch."""
    has_switch = np.array([lamp.switch is not None for lamp in level.lamps], bool)
    return np.asarray(level.lamps_on_at_start, bool).reshape(-1) & has_switch


def release(lamps_on, guard_lamp, abandoned, sees, heard, give_up, state):
    """Guards going to relight a lamp (``guard_lamp`` >= 0) that drop it, of one world
    ((G,) rows) or many ((..., G)).

    A guard that perceives or hears the player (``sees``, ``heard``) drops its lamp and
    reacts as to any stimulus; one whose search timed out (``give_up``) drops it and the
    lamp is given up on (nobody comes for it until the player works its switch); a
    suspicious one whose lamp is lit already (the player lit it first) returns.

    Parameters
    ----------
    lamps_on, abandoned : ndarray, shape (..., L), bool
    guard_lamp : ndarray, shape (..., G), int
    sees, heard, give_up : ndarray, shape (..., G), bool
    state : ndarray, shape (..., G), int8
        The guards' states after this step's other state changes.

    Returns
    -------
    guard_lamp, abandoned, state : ndarray
        New arrays (a returning guard's state is RETURNING).
    done : ndarray, shape (..., G), bool
        The guards that return (their paths back are the caller's to find).
    """
    from umbra.game.world.guards import RETURNING, SUSPICIOUS

    gl, abandoned = np.array(guard_lamp), np.array(abandoned, bool)
    has = gl >= 0
    released = has & (np.asarray(sees, bool) | np.asarray(heard, bool))
    gave_up = has & ~released & np.asarray(give_up, bool)
    where = np.nonzero(gave_up)
    abandoned[where[:-1] + (gl[gave_up],)] = True
    lit_now = np.take_along_axis(np.asarray(lamps_on, bool), np.maximum(gl, 0), axis=-1)
    done = has & ~released & ~gave_up & (np.asarray(state) == SUSPICIOUS) & lit_now
    state = np.where(done, RETURNING, state).astype(np.int8)
    gl[released | gave_up | done] = NO_LAMP
    return gl, abandoned, state, done


def notice(occluders, witness, want, calm, apex, axis, cos_view, eyes, bodies,
           view_distance: float) -> np.ndarray:
    """(G,) the lamp each calm guard of one world claims this step, or :data:`NO_LAMP`.

    Parameters
    ----------
    occluders : umbra.engine.occlusion.Occluders
    witness : ndarray, shape (L, 2, 3)
        :func:`umbra.game.world.switches.witness_points`.
    want : ndarray, shape (L,), bool
        :func:`claimable` for this world.
    calm : ndarray, shape (G,), bool
        Guards that may notice (patrolling or returning).
    apex, axis, cos_view, eyes :
        As for :func:`in_view`.
    bodies : (box_min, box_max), each (G, 3)
        The guards' body boxes (a guard sees past its own).
    view_distance : float

    Returns
    -------
    ndarray of int, shape (G,)
        Guards in level order; each takes the first lamp (file order) it sees of those
        not yet taken this step.
    """
    G = len(calm)
    out = np.full(G, NO_LAMP, np.int64)
    lamps = np.flatnonzero(want)
    if not len(lamps) or not np.any(calm):
        return out
    pts = np.asarray(witness, float)[lamps].reshape(-1, 3)
    seen = in_view(apex, axis, cos_view, eyes, pts, view_distance) & np.asarray(calm)[:, None]
    if seen.any():   # ray cast only the pairs in view
        g_idx, p_idx = np.nonzero(seen)
        a = np.asarray(eyes, float)[g_idx]
        vis = occluders.segment_visible(a, pts[p_idx], bodies[0], bodies[1], g_idx)
        seen[g_idx, p_idx] = np.asarray(vis) > 0.5
    seen = seen.reshape(G, len(lamps), 2).any(axis=2)
    taken = np.zeros(len(lamps), bool)
    for g in range(G):
        free = np.flatnonzero(seen[g] & ~taken)
        if len(free):
            taken[free[0]] = True
            out[g] = lamps[free[0]]
    return out


WAIT, RELIGHT, WALK, BLOCKED = "wait", "relight", "walk", "blocked"


def relight_path_end(arena, lamp: int, pos, had_path: bool, waiting: bool):
    """What a guard on its way to relight ``lamp`` does at the end of its path.

    Parameters
    ----------
    arena : Arena
    lamp : int
    pos : array_like, shape (2,)
        The guard's position.
    had_path : bool
        It just walked the last waypoint of a path (else it stood, done pausing).
    waiting : bool
        It is standing at the switch (``World.guard_searching`` of a guard with a lamp).

    Returns
    -------
    kind : str
        :data:`WAIT` (at the switch: stand ``relight_seconds``), :data:`RELIGHT` (done
        standing: light the lamp and return), :data:`WALK` (a path to the switch) or
        :data:`BLOCKED` (no way there: look again in 0.5 s; the search clock runs).
    path : ndarray, shape (K, 2), or None
        The path for :data:`WALK`.
    """
    sw = np.asarray(arena.level.lamps[lamp].switch, float)
    d = np.asarray(pos, float) - sw
    near = bool(np.hypot(d[0], d[1]) <= arena.tuning.use_radius)
    if near:
        return (RELIGHT if waiting and not had_path else WAIT), None
    p = arena.paths.path(pos, sw)
    if p is None or not len(p):
        return BLOCKED, None
    return WALK, p


class LampTables:
    """What the lamp rules need of an arena, computed once (:func:`lamp_tables_of`):
    each lamp's witness points (L, 2, 3), the guards' view-cone cosines (G,) (as
    detection's) and view distance, whether the level has a switch at all, and for the
    compiled form (:mod:`umbra.game.world.compiled.lamps`) the same facts as contiguous
    arrays: the lamps lit at the start (L,), those of them a guard may relight (with a
    switch, :func:`relightable`), the switch points (S, 2) and their lamps (S,), and
    each lamp's switch (L, 2; zeros for a lamp without one)."""

    def __init__(self, arena):
        from umbra.game.world.switches import witness_points

        level, T = arena.level, arena.tuning
        self.witness = np.ascontiguousarray(witness_points(level))
        outer = np.array([g.light.outer_angle for g in level.guards], float)
        self.cos_view = np.cos(np.minimum(outer + np.radians(T.peripheral_margin), np.pi))
        self.view_distance = float(T.view_distance)
        self.has_switch = bool(len(level.switch_lamps))
        self.start_on = np.ascontiguousarray(level.lamps_on_at_start, bool)
        self.relightable = np.ascontiguousarray(relightable(level))
        self.switch_points = np.ascontiguousarray(
            np.asarray(level.switch_points, float).reshape(-1, 2))
        self.switch_lamps = np.ascontiguousarray(level.switch_lamps, np.int64).reshape(-1)
        self.switch_xz = np.array([(0.0, 0.0) if lamp.switch is None else lamp.switch
                                   for lamp in level.lamps], float).reshape(-1, 2)


def _tables(arena) -> LampTables:
    return LampTables(arena)


lamp_tables_of = per_arena(_tables)

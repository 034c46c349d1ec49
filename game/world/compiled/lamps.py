"""Compiled kernels of the lamp rules (numba), B worlds at once.

The readable reference is :mod:`umbra.game.world.lamps` (one world, numpy); each public
function here is the compiled form of the function of that module with the same name,
for B worlds, and gives the same bits (``tests/test_lamp_kernels.py`` compares them from
random states on the switch levels):

* :func:`use_switches`: the use input; it also reports, from the same pass over the
  batch, whether anything lamp-related can happen later in the step (a player standing
  at a switch, a switch worked, a lamp off, a lamp a guard could come for, a guard on
  its way to one), so the rest of the step skips the lamp rules when nothing can;
* :func:`heard_switch`: guards within the switch's noise;
* :func:`darken`: an off lamp adds nothing to the light sums;
* :func:`release` and :func:`claimable`: guards going to relight a lamp drop it, give
  up on it or return (its lamp is lit), then the lamps a guard would come for;
* :func:`notice`: the lamp each calm guard claims (view cone, view distance, line of
  sight through boxes and the other guards' bodies): one kernel that tests only the
  lines of sight that can change a claim; on a level with meshes it marks every
  candidate line, the glue tests those against the meshes in Python and a second kernel
  claims (as :mod:`umbra.game.world.compiled.sight` does for the player).

The rare events that search paths (a guard at the end of its path to a switch,
:func:`umbra.game.world.lamps.relight_path_end`) stay in Python
(:mod:`umbra.game.world.compiled.events`). Constants are defined here, not imported
(see :mod:`umbra.game.world.compiled.common`); ``tests/test_lamp_kernels.py`` checks
they equal the reference's.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from umbra.game.world.compiled.common import JIT, PATROL, RETURNING, SUSPICIOUS, blocked_, max_

NO_LAMP = -1          # umbra.game.world.lamps.NO_LAMP
BUSY_EPS = 1e-9       # umbra.game.world.lamps.BUSY_EPS


# -- use ----------------------------------------------------------------------------
@njit(**JIT)
def reach_(sw_pts, sw_lamps, p0, p1, r):
    """:func:`umbra.game.world.switches.switch_in_reach` at (p0, p1): the lamp, or -1."""
    S = len(sw_pts)
    if S == 0:
        return -1
    k, best = 0, np.inf
    for s in range(S):
        d0, d1 = sw_pts[s, 0] - p0, sw_pts[s, 1] - p1
        d2 = d0 * d0 + d1 * d1
        if d2 < best or s == 0:   # argmin: the first of equal distances
            k, best = s, d2
    return sw_lamps[k] if best <= r * r else -1


@njit(**JIT)
def use_(playing, use, held, busy, ppos, on, abandoned, guard_lamp, relightable, sw_pts,
         sw_lamps, r, use_seconds, dt,
         # outputs
         on_out, abandoned_out, busy_out, switched, frozen):
    """The use input of B worlds into the outputs; returns the flags of
    :func:`use_switches` (frozen, switched, off, wanted, claimed: any in the batch)."""
    B, L = on.shape
    any_frozen = any_switched = any_off = any_want = any_claimed = False
    for b in range(B):
        for k in range(L):
            on_out[b, k], abandoned_out[b, k] = on[b, k], abandoned[b, k]
        still = busy[b] > BUSY_EPS
        busy_out[b] = max_(busy[b] - dt, 0.0) if still else 0.0
        switched[b] = False
        if use[b] and not held[b] and not still and playing[b]:
            k = reach_(sw_pts, sw_lamps, ppos[b, 0], ppos[b, 1], r)
            if k >= 0:
                on_out[b, k] = not on_out[b, k]
                abandoned_out[b, k] = False
                switched[b] = True
                left = use_seconds - dt
                busy_out[b] = 0.0 if 0.0 > left else left   # Python's max(left, 0.0)
        frozen[b] = still or switched[b]
        any_frozen |= frozen[b]
        any_switched |= switched[b]
        for k in range(L):
            if not on_out[b, k]:
                any_off = True
                any_want |= relightable[k] and not abandoned_out[b, k]
        for g in range(guard_lamp.shape[1]):
            any_claimed |= guard_lamp[b, g] >= 0
    return any_frozen, any_switched, any_off, any_want, any_claimed


def use_switches(tables, tuning, lamps_on, abandoned, guard_lamp, ppos, use, held, busy,
                 dt: float, playing):
    """:func:`umbra.game.world.lamps.use_switches` of B worlds, and what can happen next.

    Parameters
    ----------
    tables : umbra.game.world.lamps.LampTables
    tuning : Tuning
        ``use_radius`` and ``use_seconds``.
    lamps_on, abandoned : ndarray, shape (B, L), bool
    guard_lamp : ndarray, shape (B, G), int
        Read for the ``claimed`` flag only.
    ppos, use, held, busy, dt, playing :
        As for the reference.

    Returns
    -------
    lamps_on, abandoned, busy, switched, frozen : ndarray
        The reference's five results (new arrays).
    flags : tuple of bool
        Whether, anywhere in the batch, a player stands working a switch, a switch was
        worked, a lamp is off, a dark lamp a guard may relight (lit at the start, with a
        switch) is not given up on, a guard is on its way to relight a lamp. Lamps are only lit and claims only
        dropped later in the step, so each flag False means that rule has nothing to do.
    """
    B, L = lamps_on.shape
    on, ab = np.empty((B, L), bool), np.empty((B, L), bool)
    nb, sw, fr = np.empty(B), np.empty(B, bool), np.empty(B, bool)
    flags = use_(playing, use, held, busy, ppos, lamps_on, abandoned, guard_lamp,
                 tables.relightable, tables.switch_points, tables.switch_lamps,
                 float(tuning.use_radius), float(tuning.use_seconds), float(dt),
                 on, ab, nb, sw, fr)
    return on, ab, nb, sw, fr, flags


# -- hearing and light ----------------------------------------------------------------
@njit(**JIT)
def heard_(gpos, ppos, switched, radius, out):
    B, G = out.shape
    for b in range(B):
        for g in range(G):
            out[b, g] = switched[b] and np.hypot(gpos[b, g, 0] - ppos[b, 0],
                                                 gpos[b, g, 1] - ppos[b, 1]) <= radius


def heard_switch(gpos, ppos, switched, radius: float) -> np.ndarray:
    """:func:`umbra.game.world.lamps.heard_switch` of B worlds: (B, G) guards within
    ``radius`` of a player who worked a switch (``gpos`` (B, G, 2), ``ppos`` (B, 2),
    ``switched`` (B,))."""
    out = np.empty(gpos.shape[:2], bool)
    heard_(gpos, ppos, switched, float(radius), out)
    return out


@njit(**JIT)
def darken_(on, e):
    B, L = on.shape
    for b in range(B):
        for k in range(L):
            if not on[b, k]:
                for p in range(e.shape[2]):
                    e[b, k, p] = 0.0


def darken(lamps_on, e) -> None:
    """Zero the exposures ``e`` (B, lights, P) of the lamps that are off (``lamps_on``
    (B, L), lamps first among the lights): the reference leaves an off lamp out of its
    lights (:func:`umbra.game.world.lights.level_lights`)."""
    darken_(lamps_on, e)


# -- claims -----------------------------------------------------------------------------
@njit(**JIT)
def want_(b, on, relightable, abandoned, guard_lamp, want):
    """Row b of :func:`claimable` into ``want``; returns whether any lamp is wanted."""
    wanted = False
    for k in range(on.shape[1]):
        w = not on[b, k] and relightable[k] and not abandoned[b, k]
        if w:
            for g in range(guard_lamp.shape[1]):
                if guard_lamp[b, g] == k:
                    w = False
        want[b, k] = w
        wanted |= w
    return wanted


@njit(**JIT)
def release_(playing, guard_lamp, on, abandoned, sees, heard, give_up, state, relightable,
             # outputs
             gl_out, abandoned_out, state_out, done, want):
    """:func:`release` into the outputs; returns (any done, any world to look in)."""
    B, G = state.shape
    L = on.shape[1]
    any_done = any_look = False
    for b in range(B):
        for k in range(L):
            abandoned_out[b, k] = abandoned[b, k]
        for g in range(G):
            k = guard_lamp[b, g]
            gl_out[b, g], state_out[b, g], done[b, g] = k, state[b, g], False
            if k < 0 or not playing[b]:
                continue
            if sees[b, g] or heard[b, g]:          # released: it reacts to the player
                gl_out[b, g] = NO_LAMP
            elif give_up[b, g]:                     # gave up: nobody comes again
                abandoned_out[b, k] = True
                gl_out[b, g] = NO_LAMP
            elif state[b, g] == SUSPICIOUS and on[b, k]:   # lit already: back to patrol
                done[b, g] = True
                state_out[b, g] = RETURNING
                gl_out[b, g] = NO_LAMP
                any_done = True
        calm = False
        for g in range(G):
            calm |= state_out[b, g] == PATROL or state_out[b, g] == RETURNING
        wanted = playing[b] and want_(b, on, relightable, abandoned_out, gl_out, want)
        if not playing[b]:
            for k in range(L):
                want[b, k] = False
        any_look |= wanted and calm
    return any_done, any_look


def release(tables, playing, guard_lamp, lamps_on, abandoned, sees, heard, give_up, state):
    """The first half of the lamp events of B worlds (the reference's ``_lamp_events``):
    a guard going to relight a lamp drops it when it perceives or hears the player
    (``sees``, ``heard``), gives up on it when its search timed out (``give_up``; the
    lamp is then abandoned) or returns when the lamp is lit already.

    Returns
    -------
    guard_lamp, abandoned, state : ndarray
        New arrays.
    done : ndarray, shape (B, G), bool
        Guards that return (their paths back are the caller's).
    want : ndarray, shape (B, L), bool
        :func:`claimable` after the releases, in playing worlds.
    any_done, any_look : bool
        Any ``done``; any world with a wanted lamp and a calm guard.
    """
    B, G = state.shape
    L = lamps_on.shape[1]
    gl, ab, st = np.empty_like(guard_lamp), np.empty((B, L), bool), np.empty((B, G), np.int8)
    done, want = np.empty((B, G), bool), np.empty((B, L), bool)
    any_done, any_look = release_(playing, guard_lamp, lamps_on, abandoned, sees, heard,
                                  give_up, state, tables.relightable, gl, ab, st, done, want)
    return gl, ab, st, done, want, any_done, any_look


@njit(**JIT)
def claimable_(on, relightable, abandoned, guard_lamp, want):
    for b in range(on.shape[0]):
        want_(b, on, relightable, abandoned, guard_lamp, want)


def claimable(tables, lamps_on, guard_lamp, abandoned) -> np.ndarray:
    """:func:`umbra.game.world.lamps.claimable` of B worlds: (B, L) lamps a guard would
    come to relight if it saw them (``lamps_on``, ``abandoned`` (B, L), ``guard_lamp``
    (B, G))."""
    want = np.empty(lamps_on.shape, bool)
    claimable_(lamps_on, tables.relightable, abandoned, guard_lamp, want)
    return want


# -- noticing -------------------------------------------------------------------------
@njit(**JIT)
def see_(look, want, state, apex, axis, cos_view, gpos, witness, eye_h, view_distance,
         boxes, body_lo, body_hi, has_mesh,
         # outputs
         seen, new):
    """Which wanted lamps the calm guards of the worlds ``look`` marks see (cone, view
    distance, boxes and bodies), and (no meshes: ``has_mesh`` False) their claims into
    ``new``: guards in level order take the first wanted lamp (file order) they see that
    no guard took this step, so a lamp taken, or a lamp's second point once its first
    is seen, is not tested. With meshes every candidate is marked in ``seen`` (B, G, L, 2)
    for the glue's mesh test, and :func:`claim_` claims. Returns whether any claim."""
    B, G = state.shape
    L = want.shape[1]
    taken = np.zeros(L, np.bool_)
    any_new = False
    for b in range(B):
        for g in range(G):
            new[b, g] = NO_LAMP
            if has_mesh:
                for k in range(L):
                    seen[b, g, k, 0] = seen[b, g, k, 1] = False
        if not look[b]:
            continue
        taken[:] = False
        for g in range(G):
            if not (state[b, g] == PATROL or state[b, g] == RETURNING):
                continue
            a0, a1, a2 = axis[b, g, 0], axis[b, g, 1], axis[b, g, 2]
            n = max_(np.sqrt((a0 ** 2 + a1 ** 2) + a2 ** 2), 1e-300)
            a0, a1, a2 = a0 / n, a1 / n, a2 / n
            e0, e1, e2 = gpos[b, g, 0], eye_h, gpos[b, g, 1]
            for k in range(L):
                if not want[b, k] or taken[k]:
                    continue
                for p in range(2):
                    x0, x1, x2 = witness[k, p, 0], witness[k, p, 1], witness[k, p, 2]
                    v0, v1, v2 = x0 - apex[b, g, 0], x1 - apex[b, g, 1], x2 - apex[b, g, 2]
                    dist = np.sqrt((v0 ** 2 + v1 ** 2) + v2 ** 2)
                    dot = (v0 * a0 + v2 * a2) + v1 * a1
                    w0, w1, w2 = x0 - e0, x1 - e1, x2 - e2
                    near = np.sqrt((w0 ** 2 + w1 ** 2) + w2 ** 2) <= view_distance
                    if not (dot >= dist * cos_view[g] and near):
                        continue
                    if blocked_(e0, e1, e2, x0, x1, x2, gpos[b], g, boxes, body_lo, body_hi):
                        continue
                    if has_mesh:
                        seen[b, g, k, p] = True
                    else:
                        taken[k] = True
                        break
                if taken[k]:
                    new[b, g] = k
                    any_new = True
                    break
    return any_new


@njit(**JIT)
def claim_(look, want, seen, new):
    """The claims of :func:`see_` from ``seen`` (after the mesh test); returns whether
    any."""
    B, G = new.shape
    L = want.shape[1]
    taken = np.zeros(L, np.bool_)
    any_new = False
    for b in range(B):
        if not look[b]:
            continue
        taken[:] = False
        for g in range(G):
            for k in range(L):
                if want[b, k] and not taken[k] and (seen[b, g, k, 0] or seen[b, g, k, 1]):
                    taken[k] = True
                    new[b, g] = k
                    any_new = True
                    break
    return any_new


def notice(kernels, tables, look, want, state, apex, axis, gpos):
    """:func:`umbra.game.world.lamps.notice` of B worlds (the worlds ``look`` marks;
    calm guards are those patrolling or returning in ``state``).

    Parameters
    ----------
    kernels : umbra.game.world.compiled.tables.Kernels
        The arena's occluders (boxes through their grid, meshes in Python).
    tables : umbra.game.world.lamps.LampTables
    look : ndarray, shape (B,), bool
    want : ndarray, shape (B, L), bool
    state : ndarray, shape (B, G), int8
    apex, axis : ndarray, shape (B, G, 3)
        The guards' carried lights.
    gpos : ndarray, shape (B, G, 2)

    Returns
    -------
    new : ndarray of int, shape (B, G)
        The lamp each guard claims, or :data:`NO_LAMP`.
    any_new : bool
    """
    K = kernels
    B, G = state.shape
    L = want.shape[1]
    new = np.empty((B, G), np.int64)
    seen = np.empty((B, G, L, 2) if K.has_mesh else (1, 1, 1, 2), bool)
    any_new = see_(look, want, state, apex, axis, tables.cos_view, gpos, tables.witness,
                   K.eye_h, float(tables.view_distance), K.boxes, K.body_lo, K.body_hi,
                   K.has_mesh, seen, new)
    if not K.has_mesh:
        return new, any_new
    # The pairs boxes and bodies leave clear, against the meshes (trimesh, in Python).
    wb, gk, lk, pk = np.nonzero(seen)
    eyes = np.empty((len(wb), 3))
    eyes[:, 0], eyes[:, 1], eyes[:, 2] = gpos[wb, gk, 0], K.eye_h, gpos[wb, gk, 1]
    blk = K.occluders.mesh_blocks(eyes, tables.witness[lk, pk])
    seen[wb[blk], gk[blk], lk[blk], pk[blk]] = False
    return new, claim_(look, want, seen, new)


def warm_up(arena) -> None:
    """Compile (or load from numba's cache) every lamp kernel, on one world of ``arena``
    (any level: the kernels' argument types do not depend on it, switches or not)."""
    from umbra.game.world.compiled.tables import kernels_of
    from umbra.game.world.lamps import lamp_tables_of

    K, T = kernels_of(arena), lamp_tables_of(arena)
    G, L = arena.n_guards, len(arena.level.lamps)
    on, one = np.ones((1, L), bool), np.ones(1, bool)
    no, state = np.zeros((1, G), bool), np.zeros((1, G), np.int8)
    gl, gpos = np.full((1, G), NO_LAMP, np.int64), np.zeros((1, G, 2))
    use_switches(T, arena.tuning, on, ~on, gl, np.zeros((1, 2)), one, ~one, np.zeros(1),
                 1 / 60, one)
    heard_switch(gpos, np.zeros((1, 2)), one, 1.0)
    darken(on, np.zeros((1, L + G, 3)))
    release(T, one, gl, on, ~on, no, no, no, state)
    claimable(T, on, gl, ~on)
    notice(K, T, one, ~on, state, np.zeros((1, G, 3)), np.ones((1, G, 3)), gpos)
    claim_(one, ~on, np.zeros((1, G, L, 2), bool), gl.copy())   # the mesh levels' claims

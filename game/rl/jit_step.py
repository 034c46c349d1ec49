"""The rest of an environment's step after the move, in one compiled call (numba).

:func:`after_advance` runs, for B worlds, what :func:`umbra.game.world.compiled.step.step_batch`
runs after :func:`umbra.game.world.compiled.move.advance` and numpy's ``arctan2`` (the
guards' walk, the lights, the exposure, the guards' looks and senses, their decisions,
each world's status) and then the observation, reward and end flags of
:func:`umbra.game.rl.jit_observe.observe_all`: the same kernels called in the same order
on the same arrays, so the same bits. A world leaves it (the later stages skip it, its
rows of the outputs are left undefined, its code is written) where its step needs
Python: a guard at the end of its path with something to decide (random draws, a path
search), a segment a mesh may block (trimesh), a guard giving up its search, or a
suspicious guard that may need a new path; the caller then runs the batched step of
those worlds (:mod:`umbra.game.rl.fused`).
"""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.experimental import structref

from umbra.game.rl.jit_observe import observe_all
from umbra.game.world.compiled.common import JIT
from umbra.game.world.compiled.common import max_, min_
from umbra.game.world.compiled.lamps import darken_, heard_
from umbra.game.world.compiled.move import walk
from umbra.game.world.compiled.sight import decide, expose, light, light_culled, look, sense

DONE, PATH_END, MESH_LIGHT, MESH_SIGHT, PATHS = 0, 1, 2, 3, 4
""":func:`after_advance`'s codes per world: the step and observation are done, or where it left."""


@njit(**JIT)
def repath_needed_(b, repath, path_pts, path_len, wp, gpos, target, dist):
    """Whether a guard of world b that ``repath`` marks may get a new path
    (:func:`umbra.game.world.compiled.events.new_paths`: its path's end, or its own
    position without a path, is more than ``dist`` from its target, or it has no waypoint
    left). The distance is compared squared with a relative margin of 1e-9 either way, so
    a guard near the threshold counts as needing one (the glue then decides with numpy's
    own ``norm``); every guard this clears is one ``new_paths`` leaves alone."""
    for g in range(repath.shape[1]):
        if not repath[b, g]:
            continue
        n = path_len[b, g]
        if wp[b, g] >= n:
            return True
        e0 = path_pts[b, g, n - 1, 0] if n else gpos[b, g, 0]
        e1 = path_pts[b, g, n - 1, 1] if n else gpos[b, g, 1]
        d0, d1 = e0 - target[b, g, 0], e1 - target[b, g, 1]
        if d0 * d0 + d1 * d1 >= dist * dist * (1.0 - 1e-9):
            return True
    return False


@njit(**JIT)
def lights_(cull, culling, playing, time, state, sweep0, gpos, heading, ppos, stance, cs,
            guards, lamps, cones, boxes, solids, body_lo, body_hi, sweep, yaw, apex, axis,
            points, e, pend):
    """The batched step's light stage: :func:`~umbra.game.world.compiled.sight.light_culled`
    where the arena's tables cull (its far guards' lamps left NaN, which the observation
    places where it needs them), else :func:`~umbra.game.world.compiled.sight.light`."""
    if cull:
        return light_culled(playing, time, state, sweep0, gpos, heading, ppos, stance, cs,
                            guards, lamps, cones, boxes, solids, body_lo, body_hi, culling,
                            sweep, yaw, apex, axis, points, e, pend)
    return light(playing, time, state, sweep0, gpos, heading, ppos, stance, cs, guards, lamps,
                 cones, boxes, solids, body_lo, body_hi, sweep, yaw, apex, axis, points, e, pend)


@njit(**JIT)
def leave_(play, left, code, mask):
    """Worlds still in ``play`` with any entry of ``mask`` (B, ...) set leave it, with
    ``code`` in ``left``."""
    for b in range(play.shape[0]):
        if play[b]:
            m = mask[b].ravel()
            for i in range(m.size):
                if m[i]:
                    play[b], left[b] = False, code
                    break


@njit(**JIT)
def copy_rows_(src, out):
    """``out[...] = src`` for arrays of one shape (flat loop: no temporary)."""
    a, o = src.ravel(), out.ravel()
    for i in range(a.size):
        o[i] = a[i]


@structref.register
class PackType(types.StructRef):
    """The numba type of :class:`Pack`."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class Pack(structref.StructRefProxy):
    """Four values (tuples of arrays) as one compiled argument: numba unboxes a
    Pack's arrays once, when it is made, and each call takes it as one pointer (a call
    with the arrays themselves unboxes each, ~0.15 us an array: after_advance's 150 were
    a quarter of a one-world step). The Pack holds a reference to each array.

    Parameters
    ----------
    a, b, c, d
        The values, read in compiled code as ``pack.a`` ... ``pack.d``.
    """

    def __new__(cls, a, b, c, d):
        return structref.StructRefProxy.__new__(cls, a, b, c, d)


structref.define_proxy(Pack, PackType, ["a", "b", "c", "d"])


@njit(**JIT)
def after_advance(playing, rows, time0, lamp_rules, before, a_look, a_goal, pack,
                  stop_at_ends):
    """Walk, lights, perception and decisions of B worlds after ``advance``, then their
    observations and rewards; returns how many of the worlds ``playing`` marks left at
    a stage that needs Python for them (the later stages skip them, their codes are in
    ``left``, their rows of ``out`` and ``obs`` are undefined; no observation where all
    left). Where a guard is at the end of its path (:func:`walk_`, the first stage): with
    ``stop_at_ends``, returns -1 right after the walk, for the caller to handle those
    guards and call :func:`after_walk` for the rest; else its world leaves with
    :data:`PATH_END`.

    ``playing`` (B,) bool; ``rows`` (B, 5) the inputs (the use column is read);
    ``time0`` (B,) the batch's time; ``a_look``, ``a_goal`` (B, G) numpy's ``arctan2``
    of ``advance``'s look and goal vectors; ``lamp_rules`` (whether a lamp may be off,
    whether a switch was worked, who worked it, its noise's radius, a work array);
    ``before`` (the batch's arrays read). ``pack`` (a :class:`Pack`) holds the rest, in
    the order unpacked below: ``tables`` (the arena's kernel tables, ``REPATH_DIST`` and
    the light culling's), ``scratch`` (work arrays, overwritten; its last two, ``play``
    (B,) bool and ``left`` (B,) int8, say which worlds stayed and why the others left),
    ``view`` (the observer's 18 static arguments of ``observe_all``, then ``stepped``,
    ``max_steps``, the reward terms and ``dt``), and ``(moved, out,
    obs)``: ``advance``'s outputs and the look and goal vectors (``gpos``, ``heading``,
    ``timer`` updated in place), the next batch's new arrays, ``observe_all``'s outputs.
    """
    ended = walk_(playing, before, a_look, a_goal, pack)
    if ended and stop_at_ends:
        return -1
    return after_walk(playing, rows, time0, lamp_rules, before, before[0], ended, pack)


@njit(**JIT)
def walk_(playing, before, a_look, a_goal, pack):
    """The guards' walk of :func:`after_advance` (:func:`umbra.game.world.compiled.move.walk`):
    writes the next ``pause`` and ``wp`` of ``pack``'s outputs and the ``ended`` mask of
    its scratch (the guards at the end of their path with something to decide, which
    :func:`umbra.game.world.compiled.events.path_ends` handles); returns whether any."""
    tables, scratch, ring = pack.a, pack.b, pack.d
    moved, out = ring[0], ring[1]
    state0, pause0, wp0, path_pts, path_len0 = before[0], before[1], before[2], before[3], \
        before[4]
    gpos, heading, d_look, d_goal = moved[4], moved[5], moved[8], moved[9]
    guard_speed, cs = tables[0], tables[1]
    return walk(playing, state0, pause0, wp0, path_pts, path_len0, guard_speed, cs, d_look,
                a_look, d_goal, a_goal, gpos, heading, out[0], out[1], scratch[0])


@njit(**JIT)
def after_walk(playing, rows, time0, lamp_rules, before, state, leave_ended, pack):
    """:func:`after_advance` after :func:`walk_`: the lights, perception, decisions and
    observations. ``state`` (B, G) is the guards' states after their path ends were
    handled (the lights and decisions read it, the senses read ``before``'s, as the
    batched step's stages do), and ``before``'s paths, path lengths and searching flags
    are the handled ones too (``pack``'s ``pause`` written by the caller);
    ``leave_ended``: the worlds with a guard at its path's end (the scratch's ``ended``)
    leave with :data:`PATH_END` instead (nobody handled them). Returns how many of the
    worlds ``playing`` marks left."""
    tables, scratch, view, ring = pack.a, pack.b, pack.c, pack.d
    moved, out, obs = ring
    state0, pause0, wp0, path_pts, path_len0, sweep0, meter0, target0, searching0, \
        lamps_on, status0, frame0 = before
    ppos, pvel, stance, noise, gpos, heading, prog, timer, d_look, d_goal = moved
    guard_speed, cs, guards, lamps, cones, boxes, solids, body_lo, body_hi, cos_view, \
        visibility, exit_lo, exit_hi, repath_dist, cull, culling = tables
    ended, e, pend, want, los, close_d, pend2, becomes, repath, give_up, apex, axis, \
        points, play, left = scratch
    darken, hear, switched, switch_noise, heard_sw = lamp_rules
    pause, wp, sweep, yaw, ept, exposure, sees, heard, meter, target, searching, new_state, \
        status, path_len, frame, time, use = out
    dt = cs[0].dt
    B = len(time)
    for b in range(B):
        time[b] = time0[b] + dt   # the batched step's ``batch.time + dt``
        use[b] = rows[b, 4] > 0.5
        play[b], left[b] = playing[b], DONE
    if leave_ended:
        leave_(play, left, PATH_END, ended)
    pend[:] = False
    if lights_(cull, culling, play, time, state, sweep0, gpos, heading, ppos, stance, cs,
               guards, lamps, cones, boxes, solids, body_lo, body_hi, sweep, yaw, apex, axis,
               points, e, pend):
        leave_(play, left, MESH_LIGHT, pend)
    if darken:
        darken_(lamps_on, e)
    expose(play, e, cs, ept, exposure)
    if look(play, gpos, ppos, points, ept, apex, axis, cos_view, cs, boxes, body_lo, body_hi,
            want, los, close_d, pend2):
        leave_(play, left, MESH_SIGHT, pend2)
    sense(play, state0, meter0, gpos, ppos, points, ept, want, los, close_d, stance, noise,
          visibility, cs, sees, heard, meter)
    if hear and gpos.shape[1]:   # a switch is heard like a sprint (compiled.step.perceive)
        hear_switch_(gpos, ppos, switched, switch_noise, cs[0].suspicious_at, heard_sw, heard,
                     meter)
    copy_rows_(target0, target)
    copy_rows_(searching0, searching)
    becomes[:] = False
    repath[:] = False
    give_up[:] = False
    any_b, any_r, any_g = decide(play, state, ppos, sees, heard, meter, target, timer,
                                 searching, pause, wp, exit_lo, exit_hi, cs, new_state, status,
                                 becomes, repath, give_up)
    if any_g:
        leave_(play, left, PATHS, give_up)
    copy_rows_(path_len0, path_len)
    if any_b:   # a guard turning suspicious drops its path (Events.clear)
        clear_paths_(becomes, path_len)
    if any_r:
        leave_repath_(play, left, repath, path_pts, path_len, wp, gpos, target, repath_dist)
    stay = 0
    for b in range(B):
        frame[b] = frame0[b] + 1
        stay += play[b]
    if stay:
        observe_next_(ppos, pvel, gpos, heading, new_state, meter, yaw, stance, exposure,
                      lamps_on, play, apex, axis, status0, status, frame, view, obs)
    return left_(playing, play)


@njit(**JIT)
def leave_repath_(play, left, repath, path_pts, path_len, wp, gpos, target, dist):
    """Worlds still in ``play`` with a guard that may need a new path
    (:func:`repath_needed_`) leave it with :data:`PATHS`."""
    for b in range(play.shape[0]):
        if play[b] and repath_needed_(b, repath, path_pts, path_len, wp, gpos, target, dist):
            play[b], left[b] = False, PATHS


@njit(**JIT)
def left_(playing, play):
    """How many worlds ``playing`` marks are no longer in ``play``."""
    k = 0
    for b in range(play.shape[0]):
        k += playing[b] and not play[b]
    return k


@njit(**JIT)
def hear_switch_(gpos, ppos, switched, radius, suspicious_at, heard_sw, heard, meter):
    """Guards within ``radius`` of a player who worked a switch hear it: heard, and the
    meter at least ``suspicious_at`` (:func:`umbra.game.world.compiled.step.perceive`)."""
    heard_(gpos, ppos, switched, radius, heard_sw)
    B, G = heard_sw.shape
    for b in range(B):
        for g in range(G):
            if heard_sw[b, g]:
                heard[b, g] = True
                meter[b, g] = max_(meter[b, g], suspicious_at)


@njit(**JIT)
def clear_paths_(becomes, path_len):
    """A guard turning suspicious drops its path
    (:meth:`umbra.game.world.compiled.events.Events.clear`)."""
    B, G = becomes.shape
    for b in range(B):
        for g in range(G):
            if becomes[b, g]:
                path_len[b, g] = 0


@njit(**JIT)
def observe_next_(ppos, pvel, gpos, heading, state, meter, yaw, stance, exposure, lamps_on,
                  lit, apex, axis, status0, status, frame, view, obs):
    """:func:`umbra.game.rl.jit_observe.observe_all` of the next batch (its guards'
    lamps as the step placed them), with the observer's ``view`` and outputs ``obs``."""
    alert_at, lo, cell, shape, half, light_h, occ, light_r, cs1, guards1, cones1, solids1, \
        n_lamps, exit_c, switch_xz, has_switch, switch_lamps, lamp_light, stepped, max_steps, \
        terms, dt_obs = view
    player, grows, patch, stance_o, expo_o, exit_o, lamps_o, r, terminated, truncated = obs
    observe_all(ppos, pvel, gpos, heading, state, meter, yaw, stance, exposure, lamps_on,
                alert_at, lo, cell, shape, half, light_h, occ, light_r, cs1, guards1, cones1,
                solids1, n_lamps, exit_c, switch_xz, has_switch, switch_lamps, lamp_light,
                lit, apex, axis, True, status0, status, frame, stepped, max_steps, terms,
                dt_obs, player, grows, patch, stance_o, expo_o, exit_o, lamps_o, r, terminated,
                truncated)


@njit(**JIT)
def action_rows_(move, stance, use, out):
    """:func:`umbra.game.rl.observe.action_rows` of B worlds' actions in one loop (the same
    numbers: the moves clipped to [-1, 1] in float64, the stance's sprint and sneak
    columns, use); returns 0, or 1 where a move is not finite, 2 where a stance is not
    0, 1 or 2, 3 where use is not 0 or 1 (``out`` then partly written: the caller's
    checks report it)."""
    for b in range(move.shape[0]):
        m0, m1 = np.float64(move[b, 0]), np.float64(move[b, 1])
        if not (np.isfinite(m0) and np.isfinite(m1)):
            return 1
        s, u = stance[b], use[b]
        if s != 0 and s != 1 and s != 2:
            return 2
        if u != 0 and u != 1:
            return 3
        out[b, 0] = min_(max_(m0, -1.0), 1.0)
        out[b, 1] = min_(max_(m1, -1.0), 1.0)
        out[b, 2] = 1.0 if s == 2 else 0.0
        out[b, 3] = 1.0 if s == 1 else 0.0
        out[b, 4] = 1.0 if u == 1 else 0.0
    return 0

"""Compiled drivers of the step's kernels for a batch whose worlds play different levels.

A mixed batch (:class:`umbra.game.world.levelstack.Mix`) keeps its levels' tables in a
:class:`~umbra.game.world.levelstack.LevelStack`: one slot per level, the tables that
have a level's own shapes (walls, routes, grids, lamps) padded per slot
(:mod:`umbra.game.world.compiled.padded`: each run's tables are views, ``*_at``),
the fixed-shape ones (constants, guard speeds, bounds, exits, view cones) in arrays with
a leading slot axis. The batch's worlds fall in runs of consecutive worlds on one level
(``runs`` (R + 1,) the first world of each run and the end, ``slots`` (R,) each run's
slot); each driver here runs the one-level kernel of
:mod:`umbra.game.world.compiled.move` / :mod:`~umbra.game.world.compiled.sight` in its
``_range`` form (worlds ``b0 .. b1 - 1`` of the whole arrays, constants ``cs[ci]``: no
views to make, which cost about a microsecond a run) on each run with that run's tables,
inlined into the driver (:func:`inlined`). So a world's numbers are the one-level
kernel's, from its own rows and its own level's tables: the same bits as the world
stepped alone (``tests/test_mixed_batch.py``), and no rule is written twice.

With a new level every reset nearly every run is one world, so what a run costs beside
its worlds' work counts: the kernel's call (its ~30 array arguments), reading the
run's tables and the kernel's scratch arrays. The first is gone with the inlining (the
step's drivers on 256 one-world runs 1.5 -> 1.2 ms, one thread, against 0.5 ms for one
run of the same 256 worlds), the second with the padded tables (views, where a typed
list's items cost a reference count on each of ~100 arrays a run).
"""

from __future__ import annotations

from numba import njit

from umbra.game.world.compiled import move, sight
from umbra.game.world.compiled.common import JIT
from umbra.game.world.compiled.padded import (culling_at, cones_at, grid_at, guards_at, lamps_at,
                                              route_at, walls_at)


def inlined(kernel):
    """``kernel`` (a one-level kernel's ``_range`` form) compiled again from its own
    Python function to be inlined where a driver calls it (numba's ``inline="always"``:
    the same code, typed and inlined at the call, so the same operations and bits).

    A call with more than 30 positional arguments is compiled by CPython as ``f(*args)``,
    which numba's inliner refuses: such a call passes its last argument by keyword
    (numba then unpacks both), as :func:`advance_mixed` does."""
    return njit(inline="always", **JIT)(kernel.py_func)


advance_range, walk_range = inlined(move.advance_range), inlined(move.walk_range)
light_range, light_culled_range = inlined(sight.light_range), inlined(sight.light_culled_range)
place_rest_range, expose_range = inlined(sight.place_rest_range), inlined(sight.expose_range)
look_range, sense_range = inlined(sight.look_range), inlined(sight.sense_range)
decide_range = inlined(sight.decide_range)


@njit(**JIT)
def advance_mixed(runs, slots, cs, speed, lo, hi, walls, route,
                  playing, inp, ppos0, gpos0, heading0, prog0, state, timer0, searching,
                  pause0, target, path_pts, path_len, wp,
                  ppos, pvel, stance, noise, gpos, heading, prog, timer, d_look, d_goal):
    """:func:`umbra.game.world.compiled.move.advance` run by run."""
    for r in range(len(slots)):
        k = slots[r]
        advance_range(runs[r], runs[r + 1], k, playing, inp, ppos0, gpos0, heading0, prog0,
                      state, timer0, searching, pause0, target, path_pts, path_len, wp,
                      speed[k], cs, lo[k], hi[k], walls_at(walls, k), route_at(route, k), ppos,
                      pvel, stance, noise, gpos, heading, prog, timer, d_look,
                      d_goal=d_goal)   # a keyword: over 30 arguments (see inlined)


@njit(**JIT)
def walk_mixed(runs, slots, cs, speed, playing, state, pause0, wp0, path_pts, path_len,
               d_look, a_look, d_goal, a_goal, gpos, heading, pause, wp, ended):
    """:func:`umbra.game.world.compiled.move.walk` run by run."""
    any_ended = False
    for r in range(len(slots)):
        k = slots[r]
        if walk_range(runs[r], runs[r + 1], k, playing, state, pause0, wp0, path_pts,
                      path_len, speed[k], cs, d_look, a_look, d_goal, a_goal, gpos, heading,
                      pause, wp, ended):
            any_ended = True
    return any_ended


@njit(**JIT)
def light_mixed(runs, slots, cull, cs, guards, lamps, cones, boxes, solids, culling,
                body_lo, body_hi, playing, time, state, sweep0, gpos, heading, ppos, stance,
                sweep, yaw, apex, axis, points, e, pend):
    """:func:`umbra.game.world.compiled.sight.light_culled` (``cull``) or
    :func:`~umbra.game.world.compiled.sight.light` run by run."""
    any_pend = False
    for r in range(len(slots)):
        s, t, k = runs[r], runs[r + 1], slots[r]
        if cull:
            p = light_culled_range(s, t, k, playing, time, state, sweep0, gpos, heading, ppos,
                                   stance, cs, guards_at(guards, k), lamps_at(lamps, k),
                                   cones_at(cones, k), grid_at(boxes, k), grid_at(solids, k),
                                   body_lo, body_hi, culling_at(culling, k), sweep, yaw, apex,
                                   axis, points, e, pend)
        else:
            p = light_range(s, t, k, playing, time, state, sweep0, gpos, heading, ppos, stance,
                            cs, guards_at(guards, k), lamps_at(lamps, k), cones_at(cones, k),
                            grid_at(boxes, k), grid_at(solids, k), body_lo, body_hi, sweep, yaw,
                            apex, axis, points, e, pend)
        any_pend = any_pend or p
    return any_pend


@njit(**JIT)
def place_rest_mixed(runs, slots, cs, guards, solids, look_, gpos, heading, yaw, apex, axis):
    """:func:`umbra.game.world.compiled.sight.place_rest` run by run."""
    for r in range(len(slots)):
        k = slots[r]
        place_rest_range(runs[r], runs[r + 1], k, look_, gpos, heading, yaw, cs,
                         guards_at(guards, k), grid_at(solids, k), apex, axis)


@njit(**JIT)
def expose_mixed(runs, slots, cs, playing, e, ept, exposure):
    """:func:`umbra.game.world.compiled.sight.expose` run by run."""
    for r in range(len(slots)):
        expose_range(runs[r], runs[r + 1], slots[r], playing, e, cs, ept, exposure)


@njit(**JIT)
def look_mixed(runs, slots, cs, cos_view, boxes, body_lo, body_hi, playing, gpos, ppos,
               points, ept, apex, axis, want, los, close_d, pend):
    """:func:`umbra.game.world.compiled.sight.look` run by run."""
    any_pend = False
    for r in range(len(slots)):
        k = slots[r]
        if look_range(runs[r], runs[r + 1], k, playing, gpos, ppos, points, ept, apex, axis,
                      cos_view[k], cs, grid_at(boxes, k), body_lo, body_hi, want, los, close_d,
                      pend):
            any_pend = True
    return any_pend


@njit(**JIT)
def sense_mixed(runs, slots, cs, visibility, playing, state0, meter0, gpos, ppos, points,
                ept, want, los, close_d, stance, noise, sees, heard, meter):
    """:func:`umbra.game.world.compiled.sight.sense` run by run."""
    for r in range(len(slots)):
        k = slots[r]
        sense_range(runs[r], runs[r + 1], k, playing, state0, meter0, gpos, ppos, points, ept,
                    want, los, close_d, stance, noise, visibility[k], cs, sees, heard, meter)


@njit(**JIT)
def decide_mixed(runs, slots, cs, exit_lo, exit_hi, playing, state, ppos, sees, heard, meter,
                 target, timer, searching, pause, wp, new_state, status, becomes, repath,
                 give_up):
    """:func:`umbra.game.world.compiled.sight.decide` run by run."""
    any_b = any_r = any_g = False
    for r in range(len(slots)):
        k = slots[r]
        b, p, g = decide_range(runs[r], runs[r + 1], k, playing, state, ppos, sees, heard,
                               meter, target, timer, searching, pause, wp, exit_lo[k],
                               exit_hi[k], cs, new_state, status, becomes, repath, give_up)
        any_b, any_r, any_g = any_b or b, any_r or p, any_g or g
    return any_b, any_r, any_g

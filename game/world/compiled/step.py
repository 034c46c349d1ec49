"""The compiled step of B worlds: :func:`step_batch`, in four public stages.

:func:`move`, :func:`lights`, :func:`perceive` and :func:`events` are the stages of
:func:`umbra.game.world.reference.step_reference` for B worlds at once (same names, same
order, same bits; ``tests/test_step_backends.py`` compares each stage with the
reference's). The kernels (:mod:`~umbra.game.world.compiled.move`,
:mod:`~umbra.game.world.compiled.sight`, :mod:`~umbra.game.world.compiled.lamps`) do the
per-tick work over (world, guard, point);
this module allocates their outputs and runs in Python what is rare or not numeric:
numpy's ``arctan2`` (see :mod:`~umbra.game.world.compiled.common`), mesh occlusion
(trimesh), and the per-guard events that draw random numbers or search paths
(:mod:`~umbra.game.world.compiled.events`).

Every playing world of a batch is bit-identical to that world stepped alone: each
world's numbers depend only on its own rows, and its random draws come from its own
generator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from umbra.game.world.batch import PLAYING, WorldBatch, check_actions
from umbra.game.world.compiled import lamps as lamp_kernels
from umbra.game.world.compiled import mixed as mixed_kernels
from umbra.game.world.compiled import move as move_kernels
from umbra.game.world.compiled import sight as sight_kernels
from umbra.game.world import lamps
from umbra.game.world.guards import SUSPICIOUS
from umbra.game.world.player import input_rows
from umbra.game.world.compiled.events import (
    Events, lamp_path_ends, new_paths, path_ends, paths_back)
from umbra.game.world.compiled.stack import Mix
from umbra.game.world.compiled.tables import Kernels, kernels_of
from umbra.game.world.compiled.threads import run_mixed
from umbra.game.world.state import DT

E = np.empty

NO_FLAGS = (False, False, False, False, False)
"""The lamp flags of a level without switches (:func:`umbra.game.world.compiled.lamps.use_switches`:
nobody stands at a switch or worked one, no lamp is off or wanted, nobody relights one)."""


@dataclass
class Moved:
    """What :func:`move` leaves: the player's and guards' new poses and walking state,
    and the events object holding the paths and generators (B leading)."""

    player_pos: np.ndarray
    player_vel: np.ndarray
    player_stance: np.ndarray
    player_noise: np.ndarray
    guard_pos: np.ndarray
    guard_heading: np.ndarray
    guard_progress: np.ndarray
    guard_timer: np.ndarray
    guard_pause: np.ndarray
    guard_wp: np.ndarray
    guard_state: np.ndarray
    guard_searching: np.ndarray
    events: Events
    lamps_on: np.ndarray = None
    lamps_abandoned: np.ndarray = None
    player_busy: np.ndarray = None
    player_use_held: np.ndarray = None
    player_switched: np.ndarray = None
    guard_lamp: np.ndarray = None
    lamp_flags: tuple = NO_FLAGS


@dataclass
class Lit:
    """What :func:`lights` leaves: sweeps, yaws, the guards' lamps (apex, unit axis),
    the player's sample points (B, 3, 3) and their exposures (B, 3), the meter (B,)."""

    guard_sweep: np.ndarray
    guard_yaw: np.ndarray
    apex: np.ndarray
    axis: np.ndarray
    points: np.ndarray
    point_exposure: np.ndarray
    exposure: np.ndarray


@dataclass
class Sensed:
    """What :func:`perceive` leaves: who perceives (B, G), who hears, the new meters."""

    guard_sees: np.ndarray
    guard_heard: np.ndarray
    guard_meter: np.ndarray


def move(batch: WorldBatch, inp: np.ndarray, dt: float, playing: np.ndarray) -> Moved:
    """Stage 1: the player moves (collision), guards walk by their state, and guards at
    the end of their path decide what next (:func:`~umbra.game.world.compiled.events.path_ends`)."""
    A = batch.arena
    K, cs = tables_of(A, dt)
    B, G = batch.guard_heading.shape
    inp = input_rows(inp)   # a stage called with rows of 4 (no use column)
    use = inp[:, lamps.USE_COLUMN] > 0.5
    tables = None if isinstance(A, Mix) else lamps.lamp_tables_of(A)   # a Mix has no switch
    if tables is not None and tables.has_switch:
        on, abandoned, busy, switched, frozen, flags = lamp_kernels.use_switches(
            tables, A.tuning, batch.lamps_on, batch.lamps_abandoned, batch.guard_lamp,
            batch.player_pos, use, batch.player_use_held, batch.player_busy, dt, playing)
    else:   # no switch anywhere: nothing to work (what use_switches gives, for less)
        on, abandoned, busy = batch.lamps_on, batch.lamps_abandoned, batch.player_busy
        switched = np.zeros(B, bool)
        flags = NO_FLAGS
    if flags[0]:   # working a switch: the player stands (the stance is kept)
        inp = inp.copy()
        inp[frozen, :2] = 0.0
    ppos, pvel, stance, noise = E((B, 2)), E((B, 2)), E(B, np.int8), E(B, bool)
    gpos, heading, prog, timer = E((B, G, 2)), E((B, G)), E((B, G)), E((B, G))
    d_look, d_goal = E((B, G, 2)), E((B, G, 2))
    world = (playing, inp, batch.player_pos, batch.guard_pos, batch.guard_heading,
             batch.guard_progress, batch.guard_state, batch.guard_timer, batch.guard_searching,
             batch.guard_pause, batch.guard_target, batch.path_pts, batch.path_len,
             batch.guard_wp)
    out = (ppos, pvel, stance, noise, gpos, heading, prog, timer, d_look, d_goal)
    if isinstance(A, Mix):
        run_mixed(mixed_kernels.advance_mixed, A.runs, A.slots, cs, K.guard_speed, K.lo, K.hi,
                  K.walls, K.route, *world, *out, n=K.threads)
    else:
        move_kernels.advance_range(0, B, 0, *world, K.guard_speed, cs, K.lo, K.hi, K.walls,
                                   K.route, *out)
    # numpy's arctan2, on the same differences the reference takes it of.
    a_look = np.arctan2(d_look[..., 1], d_look[..., 0])
    a_goal = np.arctan2(d_goal[..., 1], d_goal[..., 0])
    pause, wp, ended = E((B, G)), E((B, G), np.int64), E((B, G), bool)
    world = (playing, batch.guard_state, batch.guard_pause, batch.guard_wp, batch.path_pts,
             batch.path_len)
    out = (d_look, a_look, d_goal, a_goal, gpos, heading, pause, wp, ended)
    any_ended = mixed_kernels.walk_mixed(A.runs, A.slots, cs, K.guard_speed, *world, *out) \
        if isinstance(A, Mix) else move_kernels.walk_range(0, B, 0, *world, K.guard_speed, cs,
                                                              *out)
    ev = Events(batch, batch.path_pts, batch.path_len)
    state, searching, guard_lamp = batch.guard_state, batch.guard_searching, batch.guard_lamp
    if any_ended:
        state, pause, searching = path_ends(A, ev, ended, state, pause, searching,
                                            batch.guard_target, gpos, guard_lamp)
        if flags[4]:   # a guard on its way to relight a lamp
            state, pause, searching, timer, guard_lamp, on, relit = lamp_path_ends(
                A, ev, ended, state, pause, searching, timer, guard_lamp, on, gpos)
            if relit.any():
                prog, wp = paths_back(A, ev, relit, gpos, prog, wp)
    return Moved(ppos, pvel, stance, noise, gpos, heading, prog, timer, pause, wp, state,
                 searching, ev, on, abandoned, busy, use, switched, guard_lamp, flags)


def tables_of(A, dt: float):
    """The kernels' tables of a batch's arena (:class:`Kernels`) or mix (its
    :class:`~umbra.game.world.compiled.stack.LevelStack`), and the constants for ``dt``."""
    K = A.stack if isinstance(A, Mix) else kernels_of(A)
    return K, K.constants(dt)


def _by_level(A, pend) -> list:
    """(kernels, index arrays) per level of the entries ``pend`` marks
    (``np.nonzero(pend)``, the world first): one arena's :class:`Kernels` and every
    entry, or a mix's levels one by one with their worlds' entries."""
    pairs = np.nonzero(pend)
    if not isinstance(A, Mix):
        return [(kernels_of(A), pairs)]
    lv = A.lv[pairs[0]]
    return [(kernels_of(A.stack.arenas[k]), [v[lv == k] for v in pairs]) for k in np.unique(lv)]


def _mesh_lights(A, pend, points, apex, e):
    """Zero the point-light pairs ``pend`` marks whose segment a mesh blocks."""
    for K, pairs in _by_level(A, pend):
        _mesh_lights_of(K, pairs, points, apex, e)


def _mesh_lights_of(K: Kernels, pairs, points, apex, e):
    """:func:`_mesh_lights` for the ``pairs`` (world, light, point indices) of one level."""
    wb, lk, pk = pairs
    Lm = K.n_lamps
    pos = np.empty((len(apex), Lm + apex.shape[1], 3))
    pos[:, :Lm], pos[:, Lm:] = K.lamps[0], apex
    blk = K.occluders.mesh_blocks(points[wb, pk], pos[wb, lk])
    e[wb[blk], lk[blk], pk[blk]] = 0.0


def lights(batch: WorldBatch, moved: Moved, time: np.ndarray, dt: float,
           playing: np.ndarray) -> Lit:
    """Stage 2: sweeps ramp towards their state's amplitude, the guards' lamps are
    placed at the new poses, and every light is evaluated (occluded by boxes, other
    guards' bodies and meshes) at the player's sample points at ``time`` (B,)."""
    A = batch.arena
    K, cs = tables_of(A, dt)
    B, G = batch.guard_heading.shape
    L = K.n_lamps + G
    sweep, yaw, apex, axis = E((B, G)), E((B, G)), E((B, G, 3)), E((B, G, 3))
    # The pending-mesh mask is read for every world (np.nonzero): zeros where a world
    # does not play, or garbage would send uninitialised segments to the mesh test.
    points, e, pend = E((B, 3, 3)), E((B, L, 3)), np.zeros((B, L, 3), bool)
    world = (playing, time, moved.guard_state, batch.guard_sweep, moved.guard_pos,
             moved.guard_heading, moved.player_pos, moved.player_stance)
    out = (sweep, yaw, apex, axis, points, e, pend)
    tabs = (K.guards, K.lamps, K.cones, K.boxes, K.solids)
    # Culled (tables.CULL): far lights skipped, far guards' lamps left unplaced (NaN).
    if isinstance(A, Mix):
        any_pend = any(run_mixed(mixed_kernels.light_mixed, A.runs, A.slots, K.cull, cs,
                                 *tabs, K.culling, K.body_lo, K.body_hi, *world, *out,
                                 n=K.threads))
    elif K.cull:
        any_pend = sight_kernels.light_culled_range(0, B, 0, *world, cs, *tabs, K.body_lo,
                                                    K.body_hi, K.culling, *out)
    else:
        any_pend = sight_kernels.light_range(0, B, 0, *world, cs, *tabs, K.body_lo, K.body_hi,
                                             *out)
    if any_pend:
        _mesh_lights(A, pend, points, apex, e)
    if moved.lamp_flags[2]:   # a lamp that is off adds nothing (the reference leaves it out)
        lamp_kernels.darken(moved.lamps_on, e)
    ept, exposure = E((B, 3)), E(B)
    if isinstance(A, Mix):
        mixed_kernels.expose_mixed(A.runs, A.slots, cs, playing, e, ept, exposure)
    else:
        sight_kernels.expose_range(0, B, 0, playing, e, cs, ept, exposure)
    return Lit(sweep, yaw, apex, axis, points, ept, exposure)


def _mesh_sight(A, pend, gpos, points, los):
    """Clear lines of sight ``pend`` marks that a mesh blocks."""
    for K, pairs in _by_level(A, pend):
        _mesh_sight_of(K, pairs, gpos, points, los)


def _mesh_sight_of(K: Kernels, pairs, gpos, points, los):
    """:func:`_mesh_sight` for the ``pairs`` (world, guard, point indices) of one level."""
    wb, gk, pk = pairs
    eyes = np.empty((len(wb), 3))
    eyes[:, 0], eyes[:, 1], eyes[:, 2] = gpos[wb, gk, 0], K.eye_h, gpos[wb, gk, 1]
    blk = K.occluders.mesh_blocks(eyes, points[wb, pk])
    los[wb[blk], gk[blk], pk[blk]] = False


def perceive(batch: WorldBatch, moved: Moved, lit: Lit, dt: float, playing: np.ndarray) -> Sensed:
    """Stage 3: which guards see (view cone, range, light, line of sight) or touch the
    player, their meters (filled, or drained unless suspicious at the step's start),
    and who hears a sprint (the meter jumps to ``suspicious_at``)."""
    A = batch.arena
    K, cs = tables_of(A, dt)
    B, G = batch.guard_heading.shape
    gpos = moved.guard_pos
    want, los, close_d = E((B, G, 3), bool), E((B, G, 3), bool), E((B, G), bool)
    pend = np.zeros((B, G, 3), bool)
    world = (playing, gpos, moved.player_pos, lit.points, lit.point_exposure, lit.apex,
             lit.axis)
    out = (want, los, close_d, pend)
    if mixed_kernels.look_mixed(A.runs, A.slots, cs, K.cos_view, K.boxes, K.body_lo,
                                K.body_hi, *world, *out) if isinstance(A, Mix) else \
            sight_kernels.look_range(0, B, 0, *world, K.cos_view, cs, K.boxes, K.body_lo,
                                     K.body_hi, *out):
        _mesh_sight(A, pend, gpos, lit.points, los)
    sees, heard, meter = E((B, G), bool), E((B, G), bool), E((B, G))
    world = (playing, batch.guard_state, batch.guard_meter, gpos, moved.player_pos,
             lit.points, lit.point_exposure, want, los, close_d, moved.player_stance,
             moved.player_noise)
    if isinstance(A, Mix):
        mixed_kernels.sense_mixed(A.runs, A.slots, cs, K.visibility, *world, sees, heard, meter)
    else:
        sight_kernels.sense_range(0, B, 0, *world, K.visibility, cs, sees, heard, meter)
    if moved.lamp_flags[1] and G:   # a switch is heard like a sprint
        heard_sw = lamp_kernels.heard_switch(gpos, moved.player_pos,
                                             moved.player_switched & playing,
                                             batch.arena.tuning.switch_noise)
        heard = heard | heard_sw
        meter = np.where(heard_sw, np.maximum(meter, batch.arena.tuning.suspicious_at), meter)
    return Sensed(sees, heard, meter)


def events(batch: WorldBatch, moved: Moved, lit: Lit, sensed: Sensed, time: np.ndarray,
           dt: float, playing: np.ndarray) -> WorldBatch:
    """Stage 4: state changes (suspicion, new search paths, giving up, the alarm) and
    each world's status; returns the next batch (worlds not playing are unchanged)."""
    A = batch.arena
    K, cs = tables_of(A, dt)
    B, G = batch.guard_heading.shape
    # The kernel updates these in place: copies, so that the stages' outputs stay as
    # they were left (the stage tests read them after this one).
    ev, pause, wp, prog = moved.events, moved.guard_pause.copy(), moved.guard_wp.copy(), \
        moved.guard_progress
    gpos, timer = moved.guard_pos, moved.guard_timer.copy()
    target, searching = batch.guard_target.copy(), moved.guard_searching.copy()
    new_state = E((B, G), np.int8)
    # The event masks are read for every world: zeros where a world does not play.
    Z = np.zeros
    status, becomes, repath, give_up = E(B, np.int8), Z((B, G), bool), Z((B, G), bool), \
        Z((B, G), bool)
    world = (playing, moved.guard_state, moved.player_pos, sensed.guard_sees,
             sensed.guard_heard, sensed.guard_meter, target, timer, searching, pause, wp)
    out = (new_state, status, becomes, repath, give_up)
    any_b, any_r, any_g = mixed_kernels.decide_mixed(
        A.runs, A.slots, cs, K.exit_lo, K.exit_hi, *world, *out) if isinstance(A, Mix) else \
        sight_kernels.decide_range(0, B, 0, *world, K.exit_lo, K.exit_hi, cs, *out)
    if any_b:
        ev.clear(becomes)
    if any_r:
        wp = new_paths(A, ev, repath, gpos, target, wp)
    if any_g:
        prog, wp = paths_back(A, ev, give_up, gpos, prog, wp)
    gl, abandoned = moved.guard_lamp, moved.lamps_abandoned
    if moved.lamp_flags[3] or moved.lamp_flags[4]:   # a lamp to come for, or a guard coming
        new_state, target, timer, searching, pause, prog, wp, gl, abandoned = _lamp_events(
            batch, moved, lit, sensed, give_up, new_state, target, timer, searching, pause,
            prog, wp, playing)
    new = WorldBatch.of(
        arena=A, seed=batch.seed, frame=batch.frame + 1, time=time, status=status,
        player_pos=moved.player_pos, player_vel=moved.player_vel,
        player_stance=moved.player_stance, player_noise=moved.player_noise,
        exposure=lit.exposure, point_exposure=lit.point_exposure, guard_pos=gpos,
        guard_heading=moved.guard_heading, guard_progress=prog, guard_state=new_state,
        guard_meter=sensed.guard_meter, guard_target=target, guard_timer=timer,
        guard_pause=pause, guard_sweep=lit.guard_sweep, guard_searching=searching,
        guard_yaw=lit.guard_yaw, guard_sees=sensed.guard_sees, guard_heard=sensed.guard_heard,
        guard_wp=wp, path_pts=ev.path_pts, path_len=ev.path_len, rng_state=ev.states(),
        player_busy=moved.player_busy, player_use_held=moved.player_use_held,
        player_switched=moved.player_switched, guard_lamp=gl, lamps_on=moved.lamps_on,
        lamps_abandoned=abandoned)
    return new.select(playing, batch)


def _lamp_events(batch, moved, lit, sensed, give_up, state, target, timer, searching, pause,
                 prog, wp, playing):
    """The lamp rules' state changes for B worlds, as the reference's ``_lamp_events``:
    guards going to relight a lamp drop it (they perceive or hear the player), give up
    on it, or return (it is lit already)
    (:func:`umbra.game.world.compiled.lamps.release`); then calm guards notice dark lamps
    (:func:`umbra.game.world.compiled.lamps.notice`, one call for every world that has a
    lamp to notice)."""
    A = batch.arena
    ev, gpos = moved.events, moved.guard_pos
    tables = lamps.lamp_tables_of(A)
    gl, abandoned, state, done, want, any_done, any_look = lamp_kernels.release(
        tables, playing, moved.guard_lamp, moved.lamps_on, moved.lamps_abandoned,
        sensed.guard_sees, sensed.guard_heard, give_up, state)
    if any_done:
        prog, wp = paths_back(A, ev, done, gpos, prog, wp)
    if not any_look:
        return state, target, timer, searching, pause, prog, wp, gl, abandoned
    look = want.any(axis=1)   # release: only worlds with a calm guard matter, see_ skips the rest
    K = kernels_of(A)         # the lamps the light stage culled, for the view cones
    sight_kernels.place_rest(look, gpos, moved.guard_heading, lit.guard_yaw, K.constants(DT),
                             K.guards, K.solids, lit.apex, lit.axis)
    new, any_new = lamp_kernels.notice(K, tables, look, want, state, lit.apex,
                                       lit.axis, gpos)
    if not any_new:
        return state, target, timer, searching, pause, prog, wp, gl, abandoned
    claims = new >= 0
    T = A.tuning
    gl = np.where(claims, new, gl)
    state = np.where(claims, SUSPICIOUS, state).astype(np.int8)
    target = np.where(claims[..., None], tables.switch_xz[np.maximum(new, 0)], target)
    timer, searching = np.where(claims, 0.0, timer), np.where(claims, False, searching)
    pause, wp = np.where(claims, T.suspicious_pause, pause), np.where(claims, 0, wp)
    ev.clear(claims)
    return state, target, timer, searching, pause, prog, wp, gl, abandoned


def step_batch(batch: WorldBatch, inputs=None, dt: float = DT, active=None) -> WorldBatch:
    """Advance every playing world of ``batch`` by ``dt`` under its row of ``inputs``.

    The four stages in order (:func:`move`, :func:`lights`, :func:`perceive`,
    :func:`events`); the same update as :func:`umbra.game.world.reference.step_reference`
    for each world, bit for bit. Never mutates ``batch``.

    Parameters
    ----------
    batch : WorldBatch
    inputs : array_like, shape (B, 5) or (B, 4), optional
        ``[move_x, move_z, sprint, sneak, use]`` per world (held when > 0.5; rows of 4
        have no use); None: no input anywhere.
    dt : float
        Seconds, > 0.
    active : array_like of bool, shape (B,), optional
        Step only these worlds (the others are returned unchanged, as finished ones
        are); default all.

    Returns
    -------
    WorldBatch
    """
    return step_batch_lights(batch, inputs, dt, active, every_lamp=False)[0]


def step_batch_lights(batch: WorldBatch, inputs=None, dt: float = DT, active=None,
                      every_lamp: bool = True):
    """:func:`step_batch`, and the guards' lamps it placed, for an observation of the
    next batch that would place them again (:mod:`umbra.game.rl.observe`).

    ``every_lamp``: also place the lamps the culled light stage skipped (guards far from
    the player), so that every returned lamp is placed; False leaves them NaN (what
    :func:`step_batch` needs, which discards them).

    Returns
    -------
    WorldBatch
        :func:`step_batch`'s result.
    tuple or None
        ``(stepped (B,), apex (B, G, 3), unit axis (B, G, 3))``: the lamps of the worlds
        that stepped, at their new poses (other rows undefined); None where none stepped.
    """
    inp = check_actions(inputs, len(batch))
    if not dt > 0 or not np.isfinite(dt):
        raise ValueError(f"dt must be finite and > 0, got {dt}")
    playing = batch.status == PLAYING
    if active is not None:
        playing = playing & np.asarray(active, bool)
    if not playing.any():
        return batch, None
    dt = float(dt)
    time = batch.time + dt
    moved = move(batch, inp, dt, playing)
    lit = lights(batch, moved, time, dt, playing)
    sensed = perceive(batch, moved, lit, dt, playing)
    after = events(batch, moved, lit, sensed, time, dt, playing)
    A = batch.arena
    K, cs = tables_of(A, DT)
    if every_lamp and K.cull:   # far guards' lamps were culled (NaN); an observation reads all
        world = (playing, moved.guard_pos, moved.guard_heading, lit.guard_yaw)
        if isinstance(A, Mix):
            mixed_kernels.place_rest_mixed(A.runs, A.slots, cs, K.guards, K.solids, *world,
                                           lit.apex, lit.axis)
        else:
            sight_kernels.place_rest_range(0, len(batch), 0, *world, cs, K.guards, K.solids,
                                           lit.apex, lit.axis)
    return after, (playing, lit.apex, lit.axis)


def fresh_lights(batch: WorldBatch) -> WorldBatch:
    """``batch`` (fresh worlds: guards patrolling at full sweep) with its lights
    evaluated at its own time: sweep offsets, point exposures and the meter."""
    B, G = batch.guard_heading.shape
    playing = np.ones(B, bool)
    ev = Events(batch, batch.path_pts, batch.path_len)
    moved = Moved(batch.player_pos, batch.player_vel, batch.player_stance, batch.player_noise,
                  batch.guard_pos, batch.guard_heading, batch.guard_progress, batch.guard_timer,
                  batch.guard_pause, batch.guard_wp, batch.guard_state, batch.guard_searching, ev,
                  batch.lamps_on, batch.lamps_abandoned, batch.player_busy,
                  batch.player_use_held, batch.player_switched, batch.guard_lamp,
                  # any lamp may be off at the start (``on = false``)
                  (False, False, True, False, False) if batch.lamps_on.size else NO_FLAGS)
    lit = lights(batch, moved, batch.time, DT, playing)
    return WorldBatch.of(**{**batch.__dict__, "guard_yaw": lit.guard_yaw,
                            "point_exposure": lit.point_exposure, "exposure": lit.exposure})

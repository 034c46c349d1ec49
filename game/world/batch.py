"""B worlds of one level stepped by one numpy program: :class:`WorldBatch` and :func:`step_batch`.

Every array of :class:`~umbra.game.world.state.World` gets a leading batch axis (B, …); each
world keeps its own PCG64 generator (``rng_state``, one state per world) and its own
frame, time and status, so worlds of a batch may be at different moments (a vector
environment resets them one by one). :func:`step_batch` is *the* update: a single
world is the B = 1 case (:func:`umbra.game.world.update.step` wraps it), and B worlds stepped
together are bit-identical to each stepped alone, because every operation is
elementwise over the batch, reductions run over fixed small axes in a fixed order, and
the rare events that draw random numbers or search a path (a guard reaching the end of
its path, starting or giving up a search) are handled per (world, guard) in a fixed
order with that world's own generator.

Guards' paths are padded arrays (B, G, K, 2) with lengths (B, G); a world's path rows
beyond its length are meaningless.

Inputs are validated here, once per call, at the boundary; nothing checks the internal
state per tick.
"""

from __future__ import annotations

import os

import numpy as np

from umbra.game.world import detection
from umbra.game.world.batch_events import (  # noqa: F401 (DRAWS re-exported)
    DRAWS, _Events, ends_of_paths, new_paths, path_ends, paths_back)
from umbra.game.world.batch_move import _move, _sample_points, _walls
from umbra.game.world.batch_sight import sight_of
from umbra.game.world.batch_state import (  # noqa: F401
    CAUGHT,
    ESCAPED,
    PLAYING,
    WorldBatch,
    check_actions,
    new_batch,
    reset_where,
)
from umbra.game.world.guards import (
    ALERT,
    PATROL,
    RETURNING,
    SUSPICIOUS,
    turn_towards,
    walk_towards,
)
from umbra.game.world.player import STANCE_SNEAK, STANCE_SPRINT, STANCE_WALK
from umbra.game.world.state import DT

_SWEEP_RAMP = 2.0    # per second: how fast a guard's light sweep fades in and out


# -- the step -------------------------------------------------------------------------
BACKENDS = ("compiled", "numpy")
"""Implementations of :func:`step_batch`: numba kernels (:mod:`umbra.game.world.batch_compiled`)
or the numpy program below; the same bits either way (tests step every level both ways)."""

BACKEND = os.environ.get("UMBRA_STEP", "compiled")
"""The default backend (environment variable ``UMBRA_STEP``, default ``compiled``)."""


def step_batch(batch: WorldBatch, inputs=None, dt: float = DT, active=None,
               backend: str | None = None) -> WorldBatch:
    """Advance every playing world of ``batch`` by ``dt`` under its row of ``inputs``.

    The same update as :func:`umbra.game.world.step` (whose docstring gives the order), for
    B worlds at once; worlds no longer playing are returned unchanged. Never mutates
    ``batch``.

    Parameters
    ----------
    batch : WorldBatch
    inputs : array_like, shape (B, 4), optional
        ``[move_x, move_z, sprint, sneak]`` per world (sprint/sneak held when > 0.5);
        None: no input anywhere.
    dt : float
        Seconds, > 0.
    active : array_like of bool, shape (B,), optional
        Step only these worlds (the others are returned unchanged, as finished ones
        are); default all.
    backend : {"compiled", "numpy"}, optional
        Default :data:`BACKEND`.

    Returns
    -------
    WorldBatch
    """
    B = len(batch)
    inp = check_actions(inputs, B)
    if not dt > 0 or not np.isfinite(dt):
        raise ValueError(f"dt must be finite and > 0, got {dt}")
    playing = batch.status == PLAYING
    if active is not None:
        playing = playing & np.asarray(active, bool)
    if not playing.any():
        return batch
    backend = BACKEND if backend is None else backend
    if backend == "compiled":
        from umbra.game.world.batch_compiled import step_compiled
        return step_compiled(batch, inp, float(dt), playing)
    if backend != "numpy":
        raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    A, T = batch.arena, batch.arena.tuning
    S = sight_of(A)
    level = A.level
    G = A.n_guards
    time = batch.time + dt

    # -- player ---------------------------------------------------------------------
    sneak, sprint = inp[:, 3] > 0.5, inp[:, 2] > 0.5
    stance = np.where(sneak, STANCE_SNEAK, np.where(sprint, STANCE_SPRINT, STANCE_WALK)).astype(np.int8)
    m = np.minimum(np.maximum(inp[:, :2], -1.0), 1.0)
    mn = np.hypot(m[:, 0], m[:, 1])
    m = np.where((mn > 1.0)[:, None], m / np.where(mn > 1.0, mn, 1.0)[:, None], m)
    speed = np.array([T.walk_speed, T.sneak_speed, T.sprint_speed])[stance]
    want = m * speed[:, None]
    r = T.player_radius
    lo = np.asarray(level.world_min, float) + r
    hi = np.asarray(level.world_max, float) + (-r)
    ppos, pvel = _move(batch.player_pos, want, dt, r, _walls(A), lo, hi)
    noise = (stance == STANCE_SPRINT) & (np.hypot(pvel[:, 0], pvel[:, 1]) > 0.5 * T.walk_speed)

    # -- guards move ----------------------------------------------------------------
    pos, heading = batch.guard_pos, batch.guard_heading
    prog, state = batch.guard_progress, batch.guard_state
    pause, searching = batch.guard_pause, batch.guard_searching
    timer = batch.guard_timer + np.where((state == SUSPICIOUS) & ~searching, 0.0, dt)
    target = batch.guard_target
    path_pts, path_len, wp = batch.path_pts, batch.path_len, batch.guard_wp
    turn_rate, turn_stop = np.radians(T.guard_turn_rate), np.radians(T.guard_turn_stop)

    patrol = state == PATROL
    if patrol.any():
        route_heading = A.routes.heading(prog)
        new_h, err = turn_towards(heading, route_heading, turn_rate * dt)
        prog = np.where(patrol & (err <= turn_stop), prog + A.guard_speed * dt, prog)
        rpos, _ = A.routes.pose(prog)
        pos = np.where(patrol[..., None], rpos, pos)
        heading = np.where(patrol, new_h, heading)

    standing = ((state == SUSPICIOUS) & (pause > 0)) | (state == ALERT)
    if standing.any():
        look = np.where((state == ALERT)[..., None], ppos[:, None, :], target)
        d = look - pos
        far = np.hypot(d[..., 0], d[..., 1]) > 1e-6
        new_h, _ = turn_towards(heading, np.arctan2(d[..., 1], d[..., 0]), turn_rate * dt)
        heading = np.where(standing & far, new_h, heading)
    pause = np.where(state == SUSPICIOUS, np.maximum(pause - dt, 0.0), pause)

    has_wp = wp < path_len
    walking = ((state == RETURNING) | ((state == SUSPICIOUS) & (pause <= 0))) & has_wp
    if walking.any():
        K = path_pts.shape[2]
        bi, gi = np.indices(wp.shape)
        goal = np.where(has_wp[..., None], path_pts[bi, gi, np.minimum(wp, K - 1)], pos)
        gspeed = np.where(state == SUSPICIOUS, T.investigate_speed, A.guard_speed)
        pos, heading, arrived = walk_towards(pos, heading, goal, gspeed, dt, turn_rate,
                                             turn_stop, walking)
        wp = wp + arrived

    ev = _Events(batch, path_pts, path_len)
    at_end, ended = ends_of_paths(state, pause, wp, path_len, playing)
    if at_end.any():
        wp = np.where(at_end, 0, wp)
        if ended.any():
            state, pause, searching = path_ends(A, ev, ended, state, pause, searching, target, pos)

    # -- lights and perception ------------------------------------------------------
    sweep_target = np.where((state == PATROL) | (state == RETURNING), 1.0,
                            np.where(state == SUSPICIOUS, 0.5, 0.0))
    sweep = batch.guard_sweep + np.minimum(np.maximum(sweep_target - batch.guard_sweep,
                                                      -_SWEEP_RAMP * dt), _SWEEP_RAMP * dt)
    yaw = S.sweep_yaws(time, sweep)
    apex, axis, basis = S.guard_lights(pos, heading, yaw)
    points = _sample_points(ppos, stance, T)
    e = S.exposure(points, apex, basis, pos)
    vis = np.array([T.walk_visibility, T.sneak_visibility, T.sprint_visibility])[stance]
    perceived, rate = S.perceive(apex, axis, pos, ppos, points, e, vis)
    # Staged alert (detection.update_meters): suspicious guards fill faster and hold.
    meter = detection.update_meters(batch.guard_meter, perceived, rate, dt, T,
                                    suspicious=batch.guard_state == SUSPICIOUS)
    heard = np.zeros((B, G), bool)
    if noise.any() and G:
        dd = pos - ppos[:, None, :]
        heard = noise[:, None] & (np.hypot(dd[..., 0], dd[..., 1]) <= T.noise_radius)

    # -- transitions ----------------------------------------------------------------
    meter = np.where(heard, np.maximum(meter, T.suspicious_at), meter)
    stimulus = (perceived | heard) & (state != ALERT)
    calm = (state == PATROL) | (state == RETURNING)
    becomes = stimulus & calm & ((meter >= T.suspicious_at) | heard)
    refresh = stimulus & ((state == SUSPICIOUS) | becomes)
    if refresh.any():
        target = np.where(refresh[..., None], ppos[:, None, :], target)
        timer = np.where(refresh, 0.0, timer)
        searching = np.where(refresh, False, searching)
    if becomes.any():
        pause = np.where(becomes, T.suspicious_pause, pause)
        ev.clear(becomes & playing[:, None])
        wp = np.where(becomes, 0, wp)
        state = np.where(becomes, SUSPICIOUS, state).astype(np.int8)
    # A suspicious guard walking to an old target gets a path to the new one.
    repath = refresh & ~becomes & (state == SUSPICIOUS) & (pause <= 0) & playing[:, None]
    if repath.any():
        wp = new_paths(A, ev, repath, pos, target, wp)
    # The search times out: walk back to the nearest point of the route.
    give_up = (state == SUSPICIOUS) & (timer >= T.search_time) & playing[:, None]
    if give_up.any():
        prog, wp = paths_back(A, ev, give_up, pos, prog, wp)
        state = np.where(give_up, RETURNING, state).astype(np.int8)
    state = np.where(meter >= T.alert_at, ALERT, state).astype(np.int8)

    ex_lo, ex_hi = np.asarray(level.exit_min, float), np.asarray(level.exit_max, float)
    escaped = np.all(ppos >= ex_lo, axis=1) & np.all(ppos <= ex_hi, axis=1)
    status = np.where(escaped, ESCAPED, np.where((state == ALERT).any(axis=1), CAUGHT, PLAYING))

    new = WorldBatch.of(
        arena=A, seed=batch.seed, frame=batch.frame + 1, time=time, status=status.astype(np.int8),
        player_pos=ppos, player_vel=pvel, player_stance=stance, player_noise=noise,
        exposure=e.max(axis=1), point_exposure=e, guard_pos=pos, guard_heading=heading,
        guard_progress=prog, guard_state=state, guard_meter=meter, guard_target=target,
        guard_timer=timer, guard_pause=pause, guard_sweep=sweep, guard_searching=searching,
        guard_yaw=yaw, guard_sees=perceived, guard_heard=heard, guard_wp=wp,
        path_pts=ev.path_pts, path_len=ev.path_len, rng_state=ev.states())
    return new.select(playing, batch)


def rollout_batch(batch: WorldBatch, inputs, dt: float = DT) -> list[WorldBatch]:
    """Step through (T, B, 4) inputs; one batch per step, stopping once no world plays."""
    out = []
    for inp in inputs:
        batch = step_batch(batch, inp, dt)
        out.append(batch)
        if not batch.playing.any():
            break
    return out

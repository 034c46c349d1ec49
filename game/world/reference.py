"""The per-world reference step: the update as it was before the batched step.

:func:`step_reference` advances one :class:`~umbra.game.world.state.World` with per-guard
:class:`umbra.engine.cone.Spotlight` objects, :func:`umbra.game.world.detection.point_exposure` /
:func:`~umbra.game.world.detection.perceive` and the brute-force occlusion test. It is kept,
unchanged in behaviour, as the selectable old algorithm: ``tests/test_batched_world.py``
checks that :func:`umbra.game.world.batch.step_batch` reproduces it bit for bit, and
``bench/sim.py`` times both. Not used by the game.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from umbra.game.world import detection
from umbra.game.world.arena import Arena
# The batched step's constants: one definition, since the two steps must agree bit for bit.
from umbra.game.world.batch import _SWEEP_RAMP
from umbra.game.world.batch_events import _REPATH_DIST
from umbra.game.world.bodies import guard_bodies
from umbra.game.world.guards import (
    ALERT,
    PATROL,
    RETURNING,
    SUSPICIOUS,
    turn_towards,
    walk_towards,
)
from umbra.game.world.lights import level_lights, sweep_yaws
from umbra.game.world.player import (
    STANCE_SPRINT,
    Inputs,
    desired_velocity,
    move,
    sample_points,
)
from umbra.game.world.state import _NO_PATH, DT, World, check_seed



def _in_rect(p, lo, hi) -> bool:
    return bool(np.all(p >= np.asarray(lo, float)) and np.all(p <= np.asarray(hi, float)))


# -- the step -------------------------------------------------------------------------
def step_reference(world: World, inputs: Inputs | np.ndarray | None = None, dt: float = DT) -> World:
    """Advance ``world`` by ``dt`` seconds under ``inputs``; returns a new world.

    Order: the player moves (with collision) -> guards move by their state -> lights
    are placed at the new poses -> exposure and perception -> meters -> state
    transitions -> episode status. A world that is no longer 'playing' is returned
    unchanged.

    Parameters
    ----------
    world : World
        Not modified.
    inputs : Inputs or array_like, shape (4,), optional
        ``[move_x, move_z, sprint, sneak]`` rows are converted by
        :meth:`Inputs.from_array`; None means no input (stand still, walking stance).
    dt : float
        Step length in seconds, default :data:`DT` (1/60 s).

    Returns
    -------
    World
        The next world: frame + 1, time + dt, and status ``"playing"``, ``"escaped"``
        or ``"caught"``.
    """
    if world.status != "playing":
        return world
    if inputs is None:
        inputs = Inputs()
    elif not isinstance(inputs, Inputs):
        inputs = Inputs.from_array(inputs)
    A, T, level = world.arena, world.tuning, world.level
    G = A.n_guards
    time = world.time + dt
    rng = np.random.Generator(np.random.PCG64())
    rng.bit_generator.state = world.rng_state

    # -- player ---------------------------------------------------------------------
    stance = inputs.stance
    want = desired_velocity(inputs, T)
    ppos, pvel = move(world.player_pos, want, dt, T.player_radius, A.rect_min, A.rect_max,
                      level.world_min, level.world_max, A.mesh_walls)
    noise = stance == STANCE_SPRINT and float(np.hypot(*pvel)) > 0.5 * T.walk_speed

    # -- guards move ----------------------------------------------------------------
    pos, heading = world.guard_pos.copy(), world.guard_heading.copy()
    prog, state = world.guard_progress.copy(), world.guard_state.copy()
    pause, searching = world.guard_pause.copy(), world.guard_searching.copy()
    # The search clock runs once the guard has got to the spot (or found no way there),
    # so a far-away noise is investigated rather than forgotten on the way.
    timer = world.guard_timer + np.where((world.guard_state == SUSPICIOUS) & ~searching, 0.0, dt)
    target = world.guard_target.copy()
    paths, wp = list(world.guard_paths), world.guard_wp.copy()
    turn_rate, turn_stop = np.radians(T.guard_turn_rate), np.radians(T.guard_turn_stop)

    patrol = state == PATROL
    if patrol.any():
        _, route_heading = A.routes.pose(prog)
        new_h, err = turn_towards(heading, route_heading, turn_rate * dt)
        prog = np.where(patrol & (err <= turn_stop), prog + A.guard_speed * dt, prog)
        rpos, _ = A.routes.pose(prog)
        pos = np.where(patrol[:, None], rpos, pos)
        heading = np.where(patrol, new_h, heading)

    # Standing guards (pausing suspicious ones, alert ones) turn to what they look at.
    standing = ((state == SUSPICIOUS) & (pause > 0)) | (state == ALERT)
    if standing.any():
        look = np.where((state == ALERT)[:, None], ppos, target)
        d = look - pos
        far = np.hypot(d[:, 0], d[:, 1]) > 1e-6
        new_h, _ = turn_towards(heading, np.arctan2(d[:, 1], d[:, 0]), turn_rate * dt)
        heading = np.where(standing & far, new_h, heading)
    pause = np.where(state == SUSPICIOUS, np.maximum(pause - dt, 0.0), pause)

    has_wp = np.array([wp[g] < len(paths[g]) for g in range(G)], bool)
    walking = ((state == RETURNING) | ((state == SUSPICIOUS) & (pause <= 0))) & has_wp
    if walking.any():
        goal = np.array([paths[g][wp[g]] if has_wp[g] else pos[g] for g in range(G)]).reshape(G, 2)
        speed = np.where(state == SUSPICIOUS, T.investigate_speed, A.guard_speed)
        pos, heading, arrived = walk_towards(pos, heading, goal, speed, dt, turn_rate,
                                             turn_stop, walking)
        wp = wp + arrived
    for g in range(G):  # guards whose path just ran out (a few events per episode)
        if wp[g] < len(paths[g]) or state[g] not in (SUSPICIOUS, RETURNING):
            continue
        if state[g] == RETURNING:
            state[g] = PATROL
            paths[g], wp[g] = _NO_PATH, 0
        elif pause[g] <= 0:
            if len(paths[g]):
                # Got to the spot: stand and look (turning to the target) for a moment.
                pause[g] = rng.uniform(0.5, 1.5)
                paths[g] = _NO_PATH
            else:
                # Walk to the target, or once there wander to a random spot around it.
                at_target = np.linalg.norm(target[g] - pos[g]) <= 0.75
                searching[g] |= at_target
                spot = (target[g] + rng.uniform(-1, 1, 2) * T.search_radius if at_target
                        else target[g])
                paths[g] = _path_or_empty(A, pos[g], spot)
                if not len(paths[g]):
                    pause[g] = 0.5  # nowhere to go: look again before the next try
                    searching[g] = True
            wp[g] = 0

    # -- lights and perception ------------------------------------------------------
    sweep_target = np.where((state == PATROL) | (state == RETURNING), 1.0,
                            np.where(state == SUSPICIOUS, 0.5, 0.0))
    sweep = world.guard_sweep + np.clip(sweep_target - world.guard_sweep, -_SWEEP_RAMP * dt, _SWEEP_RAMP * dt)
    yaw = sweep_yaws(A.level, time, sweep)
    lights = level_lights(level, pos, heading, time, yaw)
    guard_lights = lights[len(level.lamps):]
    points = sample_points(ppos, stance, T)
    bodies = guard_bodies(pos)   # the boxes the renderer draws: they block light and sight
    e = detection.point_exposure(A.occluders, lights, points, level.ambient, bodies)
    eyes = np.column_stack([pos[:, 0], np.full(G, T.guard_eye_height), pos[:, 1]])
    vis = (T.walk_visibility, T.sneak_visibility, T.sprint_visibility)[stance]
    _, perceived, rate = detection.perceive(A.occluders, guard_lights, eyes, pos, ppos, points, e,
                                            T, stance_visibility=vis, bodies=bodies)
    meter = detection.update_meters(world.guard_meter, perceived, rate, dt, T,
                                    suspicious=world.guard_state == SUSPICIOUS)
    heard = np.zeros(G, bool)
    if noise and G:
        heard = np.hypot(*(pos - ppos).T) <= T.noise_radius

    # -- transitions ----------------------------------------------------------------
    meter = np.where(heard, np.maximum(meter, T.suspicious_at), meter)
    stimulus = (perceived | heard) & (state != ALERT)
    calm = (state == PATROL) | (state == RETURNING)
    becomes_suspicious = stimulus & calm & ((meter >= T.suspicious_at) | heard)
    refresh = stimulus & ((state == SUSPICIOUS) | becomes_suspicious)
    target = np.where(refresh[:, None], ppos, target)
    timer = np.where(refresh, 0.0, timer)
    searching = np.where(refresh, False, searching)
    pause = np.where(becomes_suspicious, T.suspicious_pause, pause)
    for g in np.nonzero(becomes_suspicious)[0]:
        paths[g], wp[g] = _NO_PATH, 0
    state = np.where(becomes_suspicious, SUSPICIOUS, state).astype(np.int8)
    # A suspicious guard walking to an old target gets a path to the new one.
    for g in np.nonzero(refresh & ~becomes_suspicious & (state == SUSPICIOUS) & (pause <= 0))[0]:
        end = paths[g][-1] if len(paths[g]) else pos[g]
        if np.linalg.norm(end - target[g]) > _REPATH_DIST or wp[g] >= len(paths[g]):
            paths[g], wp[g] = _path_or_empty(A, pos[g], target[g]), 0
    # The search times out: walk back to the nearest point of the route.
    give_up = (state == SUSPICIOUS) & (timer >= T.search_time)
    if give_up.any():
        near = A.routes.nearest_progress(pos)
        back, _ = A.routes.pose(near)
        for g in np.nonzero(give_up)[0]:
            prog[g] = near[g]
            p = A.paths.path(pos[g], back[g])
            paths[g], wp[g] = (np.asarray([back[g]]) if p is None or not len(p) else p), 0
        state = np.where(give_up, RETURNING, state).astype(np.int8)
    alert = meter >= T.alert_at
    state = np.where(alert, ALERT, state).astype(np.int8)

    status = "playing"
    if _in_rect(ppos, level.exit_min, level.exit_max):
        status = "escaped"
    elif (state == ALERT).any():
        status = "caught"

    return replace(
        world, frame=world.frame + 1, time=time, status=status, player_pos=ppos, player_vel=pvel,
        player_stance=stance, player_noise=bool(noise), exposure=float(e.max()), point_exposure=e,
        guard_pos=pos, guard_heading=heading, guard_progress=prog, guard_state=state,
        guard_meter=meter, guard_target=target, guard_timer=timer, guard_pause=pause,
        guard_sweep=sweep, guard_searching=searching, guard_yaw=yaw, guard_sees=perceived, guard_heard=heard,
        guard_paths=tuple(paths), guard_wp=wp, rng_state=rng.bit_generator.state)


def _path_or_empty(arena: Arena, a, b) -> np.ndarray:
    p = arena.paths.path(a, b)
    return _NO_PATH if p is None else p


def new_world_reference(level, seed: int = 0) -> World:
    """:func:`umbra.game.world.state.new_world` as it was: exposures from the per-world path."""
    from umbra.game.world.state import new_world_fields

    seed = check_seed(seed)
    arena = level if isinstance(level, Arena) else Arena.from_level(level)
    w = World(**new_world_fields(arena, seed))
    pos, heading = w.guard_pos, w.guard_heading
    yaw = sweep_yaws(arena.level, 0.0, w.guard_sweep)
    e = detection.point_exposure(arena.occluders, level_lights(arena.level, pos, heading, 0.0, yaw),
                                 w.sample_points(), arena.level.ambient, guard_bodies(pos))
    return replace(w, guard_yaw=yaw, point_exposure=e, exposure=float(e.max()))

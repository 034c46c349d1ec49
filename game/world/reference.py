"""The reference step: the world's rules, readable, for one world (the tests' oracle).

:func:`step_reference` advances one :class:`~umbra.game.world.state.World` in four
stages, each a public function: :func:`move` (the player and the guards),
:func:`lights` (sweeps, carried lamps as :class:`umbra.engine.cone.Spotlight` objects,
the player's exposure through :func:`umbra.game.world.detection.point_exposure`),
:func:`perceive` (:func:`umbra.game.world.detection.perceive`, meters, hearing) and
:func:`events` (state changes, search paths, status). The rules themselves live beside
it, one module per rule: :mod:`~umbra.game.world.player`, :mod:`~umbra.game.world.guards`,
:mod:`~umbra.game.world.lights`, :mod:`~umbra.game.world.detection`.

The compiled step (:mod:`umbra.game.world.compiled.step`) has the same four stages for B
worlds and gives the same bits; ``tests/test_step_backends.py`` compares the two stage
by stage and step by step on every bundled level. Everything that plays uses the
compiled step; ``UMBRA_STEP=reference`` selects this one (:mod:`umbra.game.world.update`).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from umbra.game.world import detection, lamps
from umbra.game.world.arena import Arena
from umbra.game.world.bodies import guard_bodies
from umbra.game.world.guards import (
    ALERT,
    PATROL,
    REPATH_DIST,
    RETURNING,
    SUSPICIOUS,
    turn_towards,
    walk_towards,
)
from umbra.game.world.lights import SWEEP_RAMP, level_lights, sweep_yaws
from umbra.game.world.player import (
    STANCE_SPRINT,
    Inputs,
    desired_velocity,
    move as move_player,
    sample_points,
)
from umbra.game.world.state import DRAWS, DT, NO_PATH, World, check_seed, new_world_fields


def _in_rect(p, lo, hi) -> bool:
    return bool(np.all(p >= np.asarray(lo, float)) and np.all(p <= np.asarray(hi, float)))


@dataclass
class Moved:
    """What :func:`move` leaves: the player's and guards' new poses and walking state
    (arrays over guards), the paths, and the world's generator."""

    player_pos: np.ndarray
    player_vel: np.ndarray
    player_stance: int
    player_noise: bool
    guard_pos: np.ndarray
    guard_heading: np.ndarray
    guard_progress: np.ndarray
    guard_timer: np.ndarray
    guard_pause: np.ndarray
    guard_wp: np.ndarray
    guard_state: np.ndarray
    guard_searching: np.ndarray
    paths: list
    rng: np.random.Generator
    lamps_on: np.ndarray = None
    lamps_abandoned: np.ndarray = None
    player_busy: float = 0.0
    player_use_held: bool = False
    player_switched: bool = False
    guard_lamp: np.ndarray = None


@dataclass
class Lit:
    """What :func:`lights` leaves: sweeps and yaws (G,), every light now (lamps, then
    guards'), the player's sample points (P, 3) and their exposures (P,)."""

    guard_sweep: np.ndarray
    guard_yaw: np.ndarray
    lights: list
    points: np.ndarray
    point_exposure: np.ndarray


@dataclass
class Sensed:
    """What :func:`perceive` leaves: who perceives (G,), who hears, the new meters."""

    guard_sees: np.ndarray
    guard_heard: np.ndarray
    guard_meter: np.ndarray


# -- stage 1: movement ------------------------------------------------------------------
def move(world: World, inputs: Inputs, dt: float) -> Moved:
    """The player moves (with collision), then each guard by its state: patrolling
    ones along their route, standing ones turn to what they look at, searching and
    returning ones walk their path; a guard at its path's end decides what next."""
    A, T, level = world.arena, world.tuning, world.level
    rng = np.random.Generator(np.random.PCG64())
    rng.bit_generator.state = world.rng_state
    # A press of use works the switch in reach; the player stands while it is worked.
    on, abandoned, busy, switched, frozen = lamps.use_switches(
        level, world.lamps_on[None], world.lamps_abandoned[None], world.player_pos[None],
        np.array([inputs.use]), np.array([world.player_use_held]), np.array([world.player_busy]),
        dt, np.array([True]))
    if frozen[0]:
        inputs = replace(inputs, move_x=0.0, move_z=0.0)
    stance = inputs.stance
    ppos, pvel = move_player(world.player_pos, desired_velocity(inputs, T), dt, T.player_radius,
                             A.rect_min, A.rect_max, level.world_min, level.world_max,
                             A.mesh_walls)
    noise = stance == STANCE_SPRINT and float(np.hypot(*pvel)) > 0.5 * T.walk_speed
    m = Moved(ppos, pvel, stance, bool(noise), world.guard_pos.copy(), world.guard_heading.copy(),
              world.guard_progress.copy(), None, world.guard_pause.copy(), world.guard_wp.copy(),
              world.guard_state.copy(), world.guard_searching.copy(), list(world.guard_paths), rng,
              on[0], abandoned[0], float(busy[0]), bool(inputs.use), bool(switched[0]),
              world.guard_lamp.copy())
    # The search clock runs once the guard has got to the spot (or found no way there),
    # so a far-away noise is investigated rather than forgotten on the way.
    m.guard_timer = world.guard_timer + np.where(
        (world.guard_state == SUSPICIOUS) & ~m.guard_searching, 0.0, dt)
    _walk_guards(world, m, dt)
    _path_ends(world, m)
    return m


def _walk_guards(world: World, m: Moved, dt: float) -> None:
    """Patrolling guards walk their route (after turning to it), standing ones turn to
    what they look at, searching and returning ones walk their path's next waypoint."""
    A, T = world.arena, world.tuning
    G = A.n_guards
    pos, heading, prog, state, pause = m.guard_pos, m.guard_heading, m.guard_progress, \
        m.guard_state, m.guard_pause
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
        look = np.where((state == ALERT)[:, None], m.player_pos, world.guard_target)
        d = look - pos
        far = np.hypot(d[:, 0], d[:, 1]) > 1e-6
        new_h, _ = turn_towards(heading, np.arctan2(d[:, 1], d[:, 0]), turn_rate * dt)
        heading = np.where(standing & far, new_h, heading)
    pause = np.where(state == SUSPICIOUS, np.maximum(pause - dt, 0.0), pause)
    paths, wp = m.paths, m.guard_wp
    has_wp = np.array([wp[g] < len(paths[g]) for g in range(G)], bool)
    walking = ((state == RETURNING) | ((state == SUSPICIOUS) & (pause <= 0))) & has_wp
    if walking.any():
        goal = np.array([paths[g][wp[g]] if has_wp[g] else pos[g] for g in range(G)]).reshape(G, 2)
        speed = np.where(state == SUSPICIOUS, T.investigate_speed, A.guard_speed)
        pos, heading, arrived = walk_towards(pos, heading, goal, speed, dt, turn_rate,
                                             turn_stop, walking)
        wp = wp + arrived
    m.guard_pos, m.guard_heading, m.guard_progress, m.guard_pause, m.guard_wp = \
        pos, heading, prog, pause, wp


def _path_ends(world: World, m: Moved) -> None:
    """Guards whose path just ran out (a few events per episode): a returning one
    patrols again; a searching one stands and looks, walks to its target, or wanders
    to a random spot around it."""
    A, T = world.arena, world.tuning
    state, pause, searching, paths, wp = m.guard_state, m.guard_pause, m.guard_searching, \
        m.paths, m.guard_wp
    for g in range(A.n_guards):
        if wp[g] < len(paths[g]) or state[g] not in (SUSPICIOUS, RETURNING):
            continue
        if state[g] == RETURNING:
            state[g] = PATROL
            paths[g], wp[g] = NO_PATH, 0
        elif pause[g] <= 0 and m.guard_lamp[g] >= 0:
            _relight_end(world, m, g)
            wp[g] = 0
        elif pause[g] <= 0:
            DRAWS[0] += 1
            if len(paths[g]):
                # Got to the spot: stand and look (turning to the target) for a moment.
                pause[g] = m.rng.uniform(0.5, 1.5)
                paths[g] = NO_PATH
            else:
                # Walk to the target, or once there wander to a random spot around it.
                target = world.guard_target[g]
                at_target = np.linalg.norm(target - m.guard_pos[g]) <= 0.75
                searching[g] |= at_target
                spot = (target + m.rng.uniform(-1, 1, 2) * T.search_radius if at_target
                        else target)
                paths[g] = _path_or_empty(A, m.guard_pos[g], spot)
                if not len(paths[g]):
                    pause[g] = 0.5  # nowhere to go: look again before the next try
                    searching[g] = True
            wp[g] = 0


def _relight_end(world: World, m: Moved, g: int) -> None:
    """Guard ``g`` on its way to relight a lamp is at its path's end
    (:func:`umbra.game.world.lamps.relight_path_end`): it stands at the switch, lights the
    lamp and returns, walks there, or finds no way and looks again."""
    A, T = world.arena, world.tuning
    lamp = int(m.guard_lamp[g])
    kind, p = lamps.relight_path_end(A, lamp, m.guard_pos[g], bool(len(m.paths[g])),
                                     bool(m.guard_searching[g]))
    if kind == lamps.WAIT:
        m.guard_pause[g], m.guard_searching[g], m.guard_timer[g] = T.relight_seconds, True, 0.0
        m.paths[g] = NO_PATH
    elif kind == lamps.RELIGHT:
        m.lamps_on[lamp], m.guard_lamp[g] = True, lamps.NO_LAMP
        m.guard_state[g] = RETURNING
        _path_back(A, m.guard_pos, m.guard_progress, m.paths, g)
    elif kind == lamps.WALK:
        m.paths[g] = p
    else:
        m.paths[g], m.guard_pause[g], m.guard_searching[g] = NO_PATH, 0.5, True


def _path_back(A: Arena, pos, prog, paths, g: int) -> None:
    """Guard ``g`` walks back to the nearest point of its route (``prog`` and ``paths``
    updated in place)."""
    near = A.routes.nearest_progress(pos)
    back, _ = A.routes.pose(near)
    prog[g] = near[g]
    p = A.paths.path(pos[g], back[g])
    paths[g] = np.asarray([back[g]]) if p is None or not len(p) else p


# -- stage 2: lights ------------------------------------------------------------------
def lights(world: World, m: Moved, time: float, dt: float) -> Lit:
    """Sweeps ramp towards their state's amplitude (1 calm, 0.5 suspicious, 0 alert),
    every light is placed at the new poses, and the player's sample points are lit by
    all of them (boxes, meshes and the other guards' bodies occlude)."""
    A, level = world.arena, world.level
    state = m.guard_state
    sweep_target = np.where((state == PATROL) | (state == RETURNING), 1.0,
                            np.where(state == SUSPICIOUS, 0.5, 0.0))
    sweep = world.guard_sweep + np.clip(sweep_target - world.guard_sweep, -SWEEP_RAMP * dt,
                                        SWEEP_RAMP * dt)
    yaw = sweep_yaws(level, time, sweep)
    every = level_lights(level, m.guard_pos, m.guard_heading, time, yaw, m.lamps_on)
    points = sample_points(m.player_pos, m.player_stance, world.tuning)
    e = detection.point_exposure(A.occluders, every, points, level.ambient,
                                 guard_bodies(m.guard_pos))
    return Lit(sweep, yaw, every, points, e)


# -- stage 3: perception ----------------------------------------------------------------
def perceive(world: World, m: Moved, lit: Lit, dt: float) -> Sensed:
    """Which guards perceive the player (:func:`umbra.game.world.detection.perceive`),
    their meters (:func:`~umbra.game.world.detection.update_meters`, with the suspicion
    of the step's start), and who hears a sprint (its meter jumps to ``suspicious_at``)."""
    A, T = world.arena, world.tuning
    G = A.n_guards
    pos, ppos = m.guard_pos, m.player_pos
    eyes = np.column_stack([pos[:, 0], np.full(G, T.guard_eye_height), pos[:, 1]])
    vis = (T.walk_visibility, T.sneak_visibility, T.sprint_visibility)[m.player_stance]
    # The renderer's guard bodies block light and sight.
    _, perceived, rate = detection.perceive(
        A.occluders, lit.lights[len(lit.lights) - G:], eyes, pos, ppos, lit.points,
        lit.point_exposure, T, stance_visibility=vis, bodies=guard_bodies(pos))
    meter = detection.update_meters(world.guard_meter, perceived, rate, dt, T,
                                    suspicious=world.guard_state == SUSPICIOUS)
    heard = np.zeros(G, bool)
    if m.player_noise and G:
        heard = np.hypot(*(pos - ppos).T) <= T.noise_radius
    if m.player_switched and G:
        heard = heard | lamps.heard_switch(pos, ppos, True, T.switch_noise)
    meter = np.where(heard, np.maximum(meter, T.suspicious_at), meter)
    return Sensed(perceived, heard, meter)


# -- stage 4: events --------------------------------------------------------------------
def events(world: World, m: Moved, lit: Lit, sensed: Sensed, time: float) -> World:
    """State changes: a calm guard that perceives or hears enough becomes suspicious
    (it stands, then searches where the player was), a suspicious one follows a moved
    target, a search that timed out walks back to the route, a full meter raises the
    alarm; then the episode's status. Returns the next world."""
    A, T, level = world.arena, world.tuning, world.level
    state, meter, pos, ppos = m.guard_state, sensed.guard_meter, m.guard_pos, m.player_pos
    pause, searching, paths, wp, prog = m.guard_pause, m.guard_searching, list(m.paths), \
        m.guard_wp.copy(), m.guard_progress.copy()
    stimulus = (sensed.guard_sees | sensed.guard_heard) & (state != ALERT)
    calm = (state == PATROL) | (state == RETURNING)
    becomes = stimulus & calm & ((meter >= T.suspicious_at) | sensed.guard_heard)
    refresh = stimulus & ((state == SUSPICIOUS) | becomes)
    target = np.where(refresh[:, None], ppos, world.guard_target)
    timer = np.where(refresh, 0.0, m.guard_timer)
    searching = np.where(refresh, False, searching)
    pause = np.where(becomes, T.suspicious_pause, pause)
    for g in np.nonzero(becomes)[0]:
        paths[g], wp[g] = NO_PATH, 0
    state = np.where(becomes, SUSPICIOUS, state).astype(np.int8)
    # A suspicious guard walking to an old target gets a path to the new one.
    for g in np.nonzero(refresh & ~becomes & (state == SUSPICIOUS) & (pause <= 0))[0]:
        end = paths[g][-1] if len(paths[g]) else pos[g]
        if np.linalg.norm(end - target[g]) > REPATH_DIST or wp[g] >= len(paths[g]):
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
    state = np.where(meter >= T.alert_at, ALERT, state).astype(np.int8)
    gl, abandoned = m.guard_lamp.copy(), m.lamps_abandoned.copy()
    if lamps.lamp_tables_of(A).has_switch:
        state, target, timer, searching, pause = _lamp_events(
            world, m, lit, sensed, give_up, state, gl, abandoned, target, timer, searching,
            pause, paths, wp, prog)
    status = "playing"
    if _in_rect(ppos, level.exit_min, level.exit_max):
        status = "escaped"
    elif (state == ALERT).any():
        status = "caught"
    e = lit.point_exposure
    return replace(
        world, frame=world.frame + 1, time=time, status=status, player_pos=ppos,
        player_vel=m.player_vel, player_stance=m.player_stance, player_noise=m.player_noise,
        exposure=float(e.max()), point_exposure=e, guard_pos=pos, guard_heading=m.guard_heading,
        guard_progress=prog, guard_state=state, guard_meter=meter, guard_target=target,
        guard_timer=timer, guard_pause=pause, guard_sweep=lit.guard_sweep,
        guard_searching=searching, guard_yaw=lit.guard_yaw, guard_sees=sensed.guard_sees,
        guard_heard=sensed.guard_heard, guard_paths=tuple(paths), guard_wp=wp,
        rng_state=m.rng.bit_generator.state, player_busy=m.player_busy,
        player_use_held=m.player_use_held, player_switched=m.player_switched, guard_lamp=gl,
        lamps_on=m.lamps_on, lamps_abandoned=abandoned)


def _lamp_events(world, m, lit, sensed, give_up, state, gl, abandoned, target, timer,
                 searching, pause, paths, wp, prog):
    """The lamp rules' state changes (:mod:`umbra.game.world.lamps`): a guard going to
    relight a lamp drops it when it perceives or hears the player, gives up on it, or
    returns when the lamp is lit already; then calm guards notice dark lamps. ``gl``
    (guard_lamp), ``abandoned``, ``paths``, ``wp`` and ``prog`` are updated in place;
    returns the new (state, target, timer, searching, pause)."""
    A, T, level = world.arena, world.tuning, world.level
    G = A.n_guards
    pos = m.guard_pos
    gl[:], abandoned[:], state, done = lamps.release(
        m.lamps_on, gl, abandoned, sensed.guard_sees, sensed.guard_heard, give_up, state)
    for g in np.nonzero(done)[0]:
        _path_back(A, pos, prog, paths, g)
        wp[g] = 0
    want = lamps.claimable(level, m.lamps_on, gl, abandoned)
    calm = (state == PATROL) | (state == RETURNING)
    if not (want.any() and calm.any()):
        return state, target, timer, searching, pause
    tables = lamps.lamp_tables_of(A)
    guard_lights = lit.lights[len(lit.lights) - G:]
    apex = np.array([l.position for l in guard_lights], float).reshape(G, 3)
    axis = np.array([l.direction for l in guard_lights], float).reshape(G, 3)
    eyes = np.column_stack([pos[:, 0], np.full(G, T.guard_eye_height), pos[:, 1]])
    new = lamps.notice(A.occluders, tables.witness, want, calm, apex, axis, tables.cos_view,
                       eyes, guard_bodies(pos), T.view_distance)
    claims = new >= 0
    if not claims.any():
        return state, target, timer, searching, pause
    sw = np.array([level.lamps[k].switch if k >= 0 else (0.0, 0.0) for k in new], float)
    gl[claims] = new[claims]
    for g in np.nonzero(claims)[0]:
        paths[g], wp[g] = NO_PATH, 0
    return (np.where(claims, SUSPICIOUS, state).astype(np.int8),
            np.where(claims[:, None], sw, target), np.where(claims, 0.0, timer),
            np.where(claims, False, searching), np.where(claims, T.suspicious_pause, pause))


# -- the step -------------------------------------------------------------------------
def step_reference(world: World, inputs: Inputs | np.ndarray | None = None, dt: float = DT) -> World:
    """Advance ``world`` by ``dt`` seconds under ``inputs``; returns a new world.

    The four stages in order: :func:`move`, :func:`lights`, :func:`perceive`,
    :func:`events`. A world that is no longer 'playing' is returned unchanged.

    Parameters
    ----------
    world : World
        Not modified.
    inputs : Inputs or array_like, shape (5,) or (4,), optional
        ``[move_x, move_z, sprint, sneak, use]`` rows (no ``use`` column: not held) are
        converted by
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
    time = world.time + dt
    m = move(world, inputs, dt)
    lit = lights(world, m, time, dt)
    sensed = perceive(world, m, lit, dt)
    return events(world, m, lit, sensed, time)


def _path_or_empty(arena: Arena, a, b) -> np.ndarray:
    p = arena.paths.path(a, b)
    return NO_PATH if p is None else p


def new_world_reference(level, seed: int = 0) -> World:
    """:func:`umbra.game.world.update.new_world` through the reference's lights."""
    seed = check_seed(seed)
    arena = level if isinstance(level, Arena) else Arena.from_level(level)
    w = World(**new_world_fields(arena, seed))
    pos, heading = w.guard_pos, w.guard_heading
    yaw = sweep_yaws(arena.level, 0.0, w.guard_sweep)
    e = detection.point_exposure(arena.occluders,
                                 level_lights(arena.level, pos, heading, 0.0, yaw, w.lamps_on),
                                 w.sample_points(), arena.level.ambient, guard_bodies(pos))
    return replace(w, guard_yaw=yaw, point_exposure=e, exposure=float(e.max()))

"""The game state and its fixed-timestep update: ``world = step(world, inputs, dt)``.

State is plain numpy arrays and scalars in a frozen :class:`World`; :func:`step` never
mutates its argument and returns a new world, so a rollout can be replayed, forked or
compared (Gymnasium's functional style). Everything that does not change during an
episode (the level, occluders, walk grid, path graph, route tables, colliders) lives in
an :class:`Arena` built once per level and shared by every world of that level.

Determinism: the only randomness (where a searching guard wanders next) is drawn from a
PCG64 generator whose state is part of the world, so the same seed and the same input
sequence give bit-identical worlds.

No GL here: this module imports numpy, scipy and the pure engine modules only.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from game import detection
from game.guards import (ALERT, PATROL, RETURNING, STATE_NAMES, SUSPICIOUS, RouteTable,
                         turn_towards, walk_towards)
from game.level import Level
from game.lights import level_lights, sweep_offset
from game.pathing import PathFinder
from game.player import (STANCE_NAMES, STANCE_SNEAK, STANCE_SPRINT, STANCE_WALK, Inputs,
                         body_height, colliders, desired_velocity, move, sample_points)

DT = 1.0 / 60.0
"""Default fixed timestep (s): 60 Hz."""

STATUSES = ("playing", "caught", "escaped")

_SWEEP_RAMP = 2.0    # per second: how fast a guard's light sweep fades in and out
_REPATH_DIST = 1.0   # m: a moving target this far from a path's end gets a new path
_NO_PATH = np.zeros((0, 2))


@dataclass(frozen=True, eq=False)
class Arena:
    """Everything static about a level that the step needs, built once per level.

    Attributes
    ----------
    level : Level
    tuning : Tuning
    occluders : engine.occlusion.Occluders
        Static boxes and meshes (guards' and player's bodies do not occlude).
    paths : PathFinder
        Walk grid and its graph, for guards' paths.
    routes : RouteTable
    rect_min, rect_max : (B, 2) arrays
        Floor rectangles the player collides with.
    guard_speed : (G,) array
    """

    level: Level
    tuning: object
    occluders: object
    paths: PathFinder
    routes: RouteTable
    rect_min: np.ndarray
    rect_max: np.ndarray
    guard_speed: np.ndarray

    @classmethod
    def from_level(cls, level: Level, cell: float = 0.25) -> "Arena":
        from engine.occlusion import Occluders

        tuning = level.tuning
        meshes = ()
        if level.meshes:  # only levels with meshes pay for trimesh
            import trimesh

            meshes = tuple(trimesh.Trimesh(vertices=m.vertices, faces=m.faces, process=False)
                           for m in level.meshes)
        occ = Occluders(level.box_min, level.box_max, meshes=meshes)
        rmin, rmax = colliders(level)
        return cls(level=level, tuning=tuning, occluders=occ,
                   paths=PathFinder.from_level(level, cell=cell, radius=tuning.player_radius),
                   routes=RouteTable.from_guards(level.guards), rect_min=rmin, rect_max=rmax,
                   guard_speed=np.array([g.speed for g in level.guards], float))

    @property
    def n_guards(self) -> int:
        return len(self.level.guards)


@dataclass(frozen=True, eq=False)
class World:
    """One moment of an episode. Arrays are (G, …) over guards in level order.

    Attributes
    ----------
    arena : Arena
        Static level data (shared, never copied).
    seed : int
    frame : int
        Steps taken.
    time : float
        Seconds of game time.
    status : str
        'playing', 'caught' or 'escaped'; once not playing, :func:`step` is a no-op.
    player_pos, player_vel : (2,) arrays
        Floor position (x, z) and achieved velocity (m/s).
    player_stance : int
        :data:`game.player.STANCE_WALK`, ``STANCE_SNEAK`` or ``STANCE_SPRINT``.
    player_noise : bool
        The player made noise (sprinted while moving) this step.
    exposure : float
        The light meter: the brightest sample point's exposure (ambient included).
    point_exposure : (P,) array
        Exposure of each sample point (feet, centre, head; two when sneaking).
    guard_pos : (G, 2), guard_heading : (G,)
        Floor position and facing (``atan2(dz, dx)``).
    guard_progress : (G,)
        Arc length along the route (where PATROL continues from).
    guard_state : (G,) int
        PATROL, SUSPICIOUS, ALERT or RETURNING (:mod:`game.guards`).
    guard_meter : (G,)
        Detection meter in [0, alert_at].
    guard_target : (G, 2)
        Last seen or heard player position (meaningful while SUSPICIOUS).
    guard_timer : (G,)
        The search clock: seconds spent searching since the last stimulus (it starts
        once the guard has reached the investigated spot).
    guard_pause : (G,)
        Seconds left standing still (turning to the target) before walking.
    guard_searching : (G,) bool
        A suspicious guard has reached the investigated spot and is searching around it.
    guard_sweep : (G,)
        Sweep amplitude factor in [0, 1] (a guard investigating holds its light still).
    guard_yaw : (G,)
        Current sweep offset of each carried light (radians).
    guard_sees : (G,) bool
        Perceived the player this step (sight or close range).
    guard_heard : (G,) bool
        Heard the player this step.
    guard_paths : tuple of (K, 2) arrays
        Each guard's current path (empty when none); ``guard_wp`` indexes its next
        waypoint.
    guard_wp : (G,) int
    rng_state : dict
        State of the PCG64 generator.
    """

    arena: Arena
    seed: int
    frame: int
    time: float
    status: str
    player_pos: np.ndarray
    player_vel: np.ndarray
    player_stance: int
    player_noise: bool
    exposure: float
    point_exposure: np.ndarray
    guard_pos: np.ndarray
    guard_heading: np.ndarray
    guard_progress: np.ndarray
    guard_state: np.ndarray
    guard_meter: np.ndarray
    guard_target: np.ndarray
    guard_timer: np.ndarray
    guard_pause: np.ndarray
    guard_sweep: np.ndarray
    guard_searching: np.ndarray
    guard_yaw: np.ndarray
    guard_sees: np.ndarray
    guard_heard: np.ndarray
    guard_paths: tuple = field(default=())
    guard_wp: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    rng_state: dict = field(default_factory=dict)

    # -- conveniences -----------------------------------------------------------------
    @property
    def level(self) -> Level:
        return self.arena.level

    @property
    def tuning(self):
        return self.arena.tuning

    @property
    def awareness(self) -> np.ndarray:
        """Each guard's meter as a fraction of ``alert_at`` (what the HUD shows)."""
        return self.guard_meter / self.tuning.alert_at

    @property
    def guard_state_names(self) -> tuple[str, ...]:
        return tuple(STATE_NAMES[s] for s in self.guard_state)

    @property
    def stance_name(self) -> str:
        return STANCE_NAMES[self.player_stance]

    @property
    def player_height(self) -> float:
        return body_height(self.player_stance, self.tuning)

    def lights(self):
        """Every spotlight now: lamps, then guards' lights (via :func:`game.lights.level_lights`)."""
        return level_lights(self.level, self.guard_pos, self.guard_heading, self.time, self.guard_yaw)

    def sample_points(self) -> np.ndarray:
        """The player's sample points (P, 3) in the current stance."""
        return sample_points(self.player_pos, self.player_stance, self.tuning)

    def frame_description(self, camera):
        """What the renderer draws for this world (:func:`game.scene.build_frame`)."""
        from game.scene import build_frame

        return build_frame(self.level, camera, self.time, self.guard_pos, self.guard_heading,
                           self.guard_yaw, self.player_pos, self.player_height)

    def summary(self) -> dict:
        """A JSON-friendly snapshot (logs, tests)."""
        return {"frame": self.frame, "time": round(self.time, 6), "status": self.status,
                "player": [float(v) for v in self.player_pos], "stance": self.stance_name,
                "exposure": float(self.exposure), "meters": [float(m) for m in self.guard_meter],
                "states": list(self.guard_state_names)}


# -- construction ---------------------------------------------------------------------
MAX_SEED = 2**63 - 1
"""Largest world seed: seeds are integers in ``0 .. MAX_SEED`` (a signed 64-bit range)."""


def check_seed(seed) -> int:
    """``seed`` as an int, or ValueError unless it is an integer in ``0 .. MAX_SEED``."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"seed must be an integer, got {seed!r}")
    seed = int(seed)
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    if seed > MAX_SEED:
        raise ValueError(f"seed must be <= {MAX_SEED} (2**63 - 1), got {seed}")
    return seed


def new_world(level: Level | Arena, seed: int = 0) -> World:
    """The world at the start of an episode: player at the start, guards at route start.

    Parameters
    ----------
    level : Level or Arena
        A Level is turned into an :class:`Arena` first (occluders, path finder,
        route table); pass an Arena to reuse those across episodes.
    seed : int
        Seeds the world's PCG64 generator (its state is stored in ``rng_state``);
        ``0 <= seed <= MAX_SEED``, else ValueError.

    Returns
    -------
    World
        Frame 0, time 0, status ``"playing"``, walking stance, guards patrolling at
        arc length 0 with zero meters, and the player's point exposures already
        evaluated under the lights at time 0.
    """
    seed = check_seed(seed)
    arena = level if isinstance(level, Arena) else Arena.from_level(level)
    G = arena.n_guards
    pos, heading = arena.routes.pose(np.zeros(G))
    rng = np.random.Generator(np.random.PCG64(seed))
    w = World(arena=arena, seed=int(seed), frame=0, time=0.0, status="playing",
              player_pos=np.asarray(arena.level.player_start, float).copy(), player_vel=np.zeros(2),
              player_stance=STANCE_WALK, player_noise=False, exposure=0.0,
              point_exposure=np.zeros(3), guard_pos=pos, guard_heading=heading,
              guard_progress=np.zeros(G), guard_state=np.full(G, PATROL, np.int8),
              guard_meter=np.zeros(G), guard_target=pos.copy(), guard_timer=np.zeros(G),
              guard_pause=np.zeros(G), guard_sweep=np.ones(G), guard_searching=np.zeros(G, bool), guard_yaw=np.zeros(G),
              guard_sees=np.zeros(G, bool), guard_heard=np.zeros(G, bool),
              guard_paths=tuple(_NO_PATH for _ in range(G)), guard_wp=np.zeros(G, int),
              rng_state=rng.bit_generator.state)
    yaw = _sweep_yaws(arena, 0.0, w.guard_sweep)
    e = detection.point_exposure(arena.occluders, level_lights(arena.level, pos, heading, 0.0, yaw),
                                 w.sample_points(), arena.level.ambient)
    return replace(w, guard_yaw=yaw, point_exposure=e, exposure=float(e.max()))


def _sweep_yaws(arena: Arena, time: float, amp: np.ndarray) -> np.ndarray:
    # Same per-guard phase as game.lights.level_lights' default, so a guard that never
    # deviates from its patrol sweeps exactly like the level preview.
    return np.array([amp[g] * sweep_offset(guard.light, time, phase=0.37 * g)
                     for g, guard in enumerate(arena.level.guards)], float)


def _in_rect(p, lo, hi) -> bool:
    return bool(np.all(p >= np.asarray(lo, float)) and np.all(p <= np.asarray(hi, float)))


# -- the step -------------------------------------------------------------------------
def step(world: World, inputs: Inputs | np.ndarray | None = None, dt: float = DT) -> World:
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
                      level.world_min, level.world_max)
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
    yaw = _sweep_yaws(A, time, sweep)
    lights = level_lights(level, pos, heading, time, yaw)
    guard_lights = lights[len(level.lamps):]
    points = sample_points(ppos, stance, T)
    e = detection.point_exposure(A.occluders, lights, points, level.ambient)
    eyes = np.column_stack([pos[:, 0], np.full(G, T.guard_eye_height), pos[:, 1]])
    vis = (T.walk_visibility, T.sneak_visibility, T.sprint_visibility)[stance]
    _, perceived, rate = detection.perceive(A.occluders, guard_lights, eyes, pos, ppos, points, e,
                                            T, stance_visibility=vis)
    meter = detection.update_meters(world.guard_meter, perceived, rate, dt, T)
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


def rollout(world: World, inputs, dt: float = DT) -> list[World]:
    """Step through a sequence of inputs, stopping early when the episode ends.

    Parameters
    ----------
    world : World
        The starting world (not included in the result).
    inputs : iterable
        Each an :class:`Inputs` or a (4,) array row ``[move_x, move_z, sprint,
        sneak]``, e.g. an (N, 4) array.
    dt : float
        Step length in seconds, default :data:`DT`.

    Returns
    -------
    list of World
        One world per step taken: ``len(inputs)`` worlds, or fewer when a step ends
        the episode (that world is the last one).
    """
    out = []
    for inp in inputs:
        world = step(world, inp, dt)
        out.append(world)
        if world.status != "playing":
            break
    return out


__all__ = ["DT", "STATUSES", "Arena", "World", "new_world", "step", "rollout", "Inputs",
           "STANCE_WALK", "STANCE_SNEAK", "STANCE_SPRINT", "PATROL", "SUSPICIOUS", "ALERT",
           "RETURNING"]

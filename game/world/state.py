"""The state of one world: the frozen :class:`World`, its seed and its fresh fields.

State is plain numpy arrays and scalars in a frozen :class:`World`; :func:`step` never
mutates its argument and returns a new world, so a rollout can be replayed, forked or
compared (Gymnasium's functional style). Everything that does not change during an
episode (the level, occluders, walk grid, path graph, route tables, colliders) lives in
an :class:`Arena` built once per level and shared by every world of that level.

Determinism: the only randomness (where a searching guard wanders next) is drawn from a
PCG64 generator whose state is part of the world, so the same seed and the same input
sequence give bit-identical worlds.

No GL here: numpy, scipy and the pure engine modules only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from umbra.game.level.model import Level
from umbra.game.world.arena import Arena
from umbra.game.world.guards import PATROL, STATE_NAMES
from umbra.game.world.lights import level_lights
from umbra.game.world.player import STANCE_NAMES, STANCE_WALK, body_height, sample_points

DT = 1.0 / 60.0
"""Default fixed timestep (s): 60 Hz."""

STATUSES = ("playing", "caught", "escaped")

DRAWS = [0]
"""How many times any step has opened a world's generator to draw (process-wide count,
both forms of the step). The seed enters a world only through these draws, so a
computation during which the count did not change would have been the same for every
seed (the planner uses this)."""

NO_PATH = np.zeros((0, 2))
"""A guard with no path (an empty (0, 2) array of waypoints)."""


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
        :data:`umbra.game.world.player.STANCE_WALK`, ``STANCE_SNEAK`` or ``STANCE_SPRINT``.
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
        PATROL, SUSPICIOUS, ALERT or RETURNING (:mod:`umbra.game.world.guards`).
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
    player_busy : float
        Seconds the player still stands working a lamp switch (:mod:`umbra.game.world.lamps`).
    player_use_held : bool
        The use input was held this step (a press is use held after a step without).
    player_switched : bool
        The player worked a switch this step (guards within ``switch_noise`` heard it).
    guard_lamp : (G,) int
        The lamp (index in file order) each guard is going to relight, or -1.
    lamps_on : (L,) bool
        Each lamp's state, in file order (from the level's ``on`` at the start).
    lamps_abandoned : (L,) bool
        Lamps a guard gave up relighting (no way to the switch): no guard comes for
        them until the player works their switch.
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
    player_busy: float = 0.0
    player_use_held: bool = False
    player_switched: bool = False
    guard_lamp: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    lamps_on: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    lamps_abandoned: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))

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
        """Every spotlight now: lamps, then guards' lights (via :func:`umbra.game.world.lights.level_lights`)."""
        return level_lights(self.level, self.guard_pos, self.guard_heading, self.time, self.guard_yaw,
                            self.lamps_on)

    def sample_points(self) -> np.ndarray:
        """The player's sample points (P, 3) in the current stance."""
        return sample_points(self.player_pos, self.player_stance, self.tuning)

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


def new_world_fields(arena: Arena, seed: int) -> dict:
    """The fields of a fresh world before its lights are evaluated (exposure 0)."""
    G = arena.n_guards
    pos, heading = arena.routes.pose(np.zeros(G))
    rng = np.random.Generator(np.random.PCG64(seed))
    return dict(arena=arena, seed=int(seed), frame=0, time=0.0, status="playing",
                player_pos=np.asarray(arena.level.player_start, float).copy(), player_vel=np.zeros(2),
                player_stance=STANCE_WALK, player_noise=False, exposure=0.0,
                point_exposure=np.zeros(3), guard_pos=pos, guard_heading=heading,
                guard_progress=np.zeros(G), guard_state=np.full(G, PATROL, np.int8),
                guard_meter=np.zeros(G), guard_target=pos.copy(), guard_timer=np.zeros(G),
                guard_pause=np.zeros(G), guard_sweep=np.ones(G), guard_searching=np.zeros(G, bool),
                guard_yaw=np.zeros(G), guard_sees=np.zeros(G, bool), guard_heard=np.zeros(G, bool),
                guard_paths=tuple(NO_PATH for _ in range(G)), guard_wp=np.zeros(G, int),
                rng_state=rng.bit_generator.state, player_busy=0.0, player_use_held=False,
                player_switched=False, guard_lamp=np.full(G, -1, np.int64),
                lamps_on=np.array(arena.level.lamps_on_at_start, bool),
                lamps_abandoned=np.zeros(len(arena.level.lamps), bool))

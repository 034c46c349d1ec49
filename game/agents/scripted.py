"""Scripted policies for headless episodes: ``policy(world) -> Inputs``.

:data:`POLICIES` names them; :func:`make_policy` builds a fresh one per episode:

* ``planner``: the stop-and-go search of :func:`umbra.game.agents.planner.plan_escape`,
  planned once at the start (in the episode's own seeded world) and played back;
* ``idle``: stand still at the start;
* ``random``: a seeded random walk (a new heading every 0.5-2 s, walking or sneaking);
* ``rush``: walk the shortest grid path straight to the exit, ignoring the guards;
* ``capture``: :func:`umbra.game.agents.planner.plan_capture`, walking at the nearest guard;
* ``switcher``: :class:`umbra.game.agents.switcher.Switcher`, working every lamp switch in
  turn, then walking to the exit (to watch guards relight lamps).
"""

from __future__ import annotations

import math
import weakref
from typing import Callable

import numpy as np

from umbra.game.agents.planner import towards
from umbra.game.world.arena import Arena
from umbra.game.world.player import IDLE, INPUT_COLUMNS, Inputs, input_rows
from umbra.game.world.state import World

POLICIES = ("planner", "idle", "random", "rush", "capture", "switcher")
"""Names accepted by :func:`make_policy`."""


Policy = Callable[[World], Inputs]


# -- policies -------------------------------------------------------------------------
class Playback:
    """Plays a fixed (T, 5) input sequence by frame (rows of 4: use = 0), then stands still."""

    def __init__(self, rows: np.ndarray):
        rows = input_rows(np.asarray(rows, float).reshape(len(rows), -1) if len(rows) else
                          np.zeros((0, INPUT_COLUMNS)))
        self.rows = [Inputs.from_array(r) for r in rows]
        # The same rows as one (T, 5) array, for runners that index all worlds at once.
        self.rows_array = np.array([r.to_array() for r in self.rows],
                                   float).reshape(-1, INPUT_COLUMNS)

    def __call__(self, world: World) -> Inputs:
        return self.rows[world.frame] if world.frame < len(self.rows) else IDLE


class _Waypoints:
    """Walks a waypoint list (the rush policy)."""

    def __init__(self, waypoints, reach: float = 0.2):
        self.wps = np.asarray(waypoints, float).reshape(-1, 2)
        self.reach = reach
        self.k = 0

    def __call__(self, world: World) -> Inputs:

        if not len(self.wps):
            return IDLE
        p = world.player_pos
        while self.k < len(self.wps) - 1 and np.hypot(*(self.wps[self.k] - p)) < self.reach:
            self.k += 1
        return towards(p, self.wps[self.k])


class _RandomWalk:
    """A seeded random walk: hold a random heading and stance for 0.5-2 s, then redraw
    (sooner when a wall stops the player)."""

    def __init__(self, seed: int):
        # Its own stream, independent of the world's generator of the same seed.
        self.rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), 0x5EED])))
        self.until = -1
        self.inputs = IDLE

    def __call__(self, world: World) -> Inputs:
        stuck = world.frame > 0 and float(np.hypot(*world.player_vel)) < 0.05 and self.inputs != IDLE
        if world.frame >= self.until or stuck:
            a = self.rng.uniform(-math.pi, math.pi)
            sneak = bool(self.rng.random() < 0.3)
            self.inputs = Inputs(math.cos(a), math.sin(a), sneak=sneak)
            self.until = world.frame + int(self.rng.integers(30, 121))
        return self.inputs


_SEED_FREE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _seed_free_plan(planner, arena: Arena, seed: int) -> np.ndarray:
    """The inputs of ``planner(arena, seed=seed)``, reused across seeds when exact.

    A world's seed matters only where a step draws from the world's generator (a
    searching guard picking its next spot). If no step drew while a plan was made, the
    plan is the same for every seed: every other world of the search would have gone
    through the very same states. Such a plan is kept per arena and planner and
    returned for any seed; otherwise each seed plans for itself.
    """
    from umbra.game.world.state import DRAWS

    key = planner   # the planning function itself (a test may substitute its own)
    cached = _SEED_FREE.get(arena, {}).get(key)
    if cached is not None:
        return cached
    before = DRAWS[0]
    inputs = planner(arena, seed=seed).inputs
    if DRAWS[0] == before:
        _SEED_FREE.setdefault(arena, {})[key] = inputs
    return inputs


def make_policy(name: str, arena: Arena, seed: int = 0) -> Policy:
    """A fresh policy for one episode.

    Parameters
    ----------
    name : str
        One of :data:`POLICIES`.
    arena : Arena
    seed : int
        The episode seed (the planner plans in the world of this seed; the random walk
        seeds its own generator from it).

    Returns
    -------
    callable
        ``policy(world) -> Inputs``; it may keep state, so use one per episode.
    """
    if name == "idle":
        return lambda world: IDLE
    if name == "random":
        return _RandomWalk(seed)
    if name == "rush":
        from umbra.game.agents.planner import exit_centre

        path = arena.paths.path(arena.level.player_start, exit_centre(arena))
        return _Waypoints(np.zeros((0, 2)) if path is None else path)
    if name == "planner":
        from umbra.game.agents.planner import plan_escape

        return Playback(_seed_free_plan(plan_escape, arena, seed))
    if name == "capture":
        from umbra.game.agents.planner import plan_capture

        return Playback(_seed_free_plan(plan_capture, arena, seed))
    if name == "switcher":
        from umbra.game.agents.switcher import Switcher

        return Switcher(arena)
    raise ValueError(f"unknown policy {name!r}; expected one of {', '.join(POLICIES)}")

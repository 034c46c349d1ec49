"""Every shipped level can be won and lost, shown with the headless simulation.

Winning uses a small stop-and-go planner: follow the grid path to the exit and, before
each short move, fork the (pure) world and look 1.5 s ahead; advance if no guard would
perceive the player, otherwise wait, otherwise back off along the way it came. Losing
walks straight at the nearest guard.
"""

from __future__ import annotations

import numpy as np
import pytest

from game.level import load_level
from game.pathing import PathFinder
from game.player import Inputs
from game.world import new_world, step
from umbra.paths import level_dir

LEVELS = sorted(p.stem for p in level_dir().glob("*.toml"))
DECIDE = 10          # steps per decision
LOOKAHEAD = 90       # steps simulated ahead (1.5 s)


def towards(world, goal, sneak=False):
    d = np.asarray(goal, float) - world.player_pos
    n = float(np.hypot(*d))
    if n < 1e-6:
        return Inputs(sneak=sneak)
    s = min(1.0, n / 0.1)
    return Inputs(d[0] / n * s, d[1] / n * s, sneak=sneak)


class PathFollower:
    """Walks a waypoint list forwards or backwards (the planner's three moves)."""

    def __init__(self, waypoints):
        self.wps = np.asarray(waypoints, float)
        self.k = 0

    def copy(self):
        f = PathFollower(self.wps)
        f.k = self.k
        return f

    def inputs(self, world, move: int, sneak: bool) -> Inputs:
        if move == 0:
            return Inputs(sneak=sneak)
        if move > 0:
            while self.k < len(self.wps) - 1 and np.hypot(*(self.wps[self.k] - world.player_pos)) < 0.1:
                self.k += 1
            return towards(world, self.wps[self.k], sneak)
        back = max(self.k - 1, 0)
        if np.hypot(*(self.wps[back] - world.player_pos)) < 0.1 and self.k > 0:
            self.k -= 1
        return towards(world, self.wps[max(self.k - 1, 0)], sneak)


def simulate(world, follower, move, n, sneak):
    """Fork and run ``n`` steps of one move; whether no guard perceived the player."""
    f = follower.copy()
    for _ in range(n):
        world = step(world, f.inputs(world, move, sneak))
        if world.status == "escaped":
            return world, f, True
        if world.status != "playing" or world.guard_sees.any():
            return world, f, False
    return world, f, True


def plan_escape(level, max_expansions=1500, seed=0):
    """Depth-first stop-and-go search to the exit.

    Each node is a world at a decision point; its moves are tried in the order advance,
    wait, back off, each only if a 1.5 s look-ahead of that move is unseen. A node with
    no safe move left is abandoned and the search backs up to the previous decision
    (forking is free: :func:`game.world.step` never mutates a world).

    Returns the final world and the inputs that led to it.
    """
    pf = PathFinder.from_level(level)
    goal = (np.asarray(level.exit_min) + np.asarray(level.exit_max)) / 2
    path = pf.path(level.player_start, goal)
    assert path is not None, "exit unreachable"
    start = new_world(level, seed=seed)
    # Stack entries: [world, follower, moves left to try, inputs that led here].
    stack = [[start, PathFollower(np.vstack([level.player_start, path])), [1, 0, -1], []]]
    best = start
    for _ in range(max_expansions):
        if not stack:
            break
        world, follower, moves, used = stack[-1]
        if world.status == "escaped":
            return world, used
        if not moves:
            stack.pop()
            continue
        move = moves.pop(0)
        _, _, safe = simulate(world, follower, move, LOOKAHEAD, True)
        if not safe:
            continue
        f = follower.copy()
        w, inputs = world, []
        for _ in range(DECIDE):
            inp = f.inputs(w, move, True)
            inputs.append(inp)
            w = step(w, inp)
            if w.status != "playing":
                break
        if w.status == "caught":
            continue
        stack.append([w, f, [1, 0, -1], used + inputs])
        best = w
    return (stack[-1][0], stack[-1][3]) if stack else (best, [])


def plan_capture(level, max_steps=60 * 90, seed=0):
    """Walk (not sneak) straight at the nearest guard, re-planning the path as it moves."""
    pf = PathFinder.from_level(level)
    world = new_world(level, seed=seed)
    path = None
    for i in range(max_steps):
        if world.status != "playing":
            break
        if i % 20 == 0:
            g = int(np.argmin(np.hypot(*(world.guard_pos - world.player_pos).T)))
            path = pf.path(world.player_pos, world.guard_pos[g])
            k = 0
        if path is None or not len(path):
            inp = towards(world, world.guard_pos[g])
        else:
            while k < len(path) - 1 and np.hypot(*(path[k] - world.player_pos)) < 0.2:
                k += 1
            inp = towards(world, path[k])
        world = step(world, inp)
    return world


@pytest.mark.slow
@pytest.mark.parametrize("name", LEVELS)
def test_level_can_be_won(name):
    level = load_level(level_dir() / f"{name}.toml")
    world, used = plan_escape(level)
    assert world.status == "escaped", (name, world.summary())
    # Replaying the planner's inputs reproduces the win (the sim is deterministic).
    w = new_world(level, seed=0)
    for inp in used:
        w = step(w, inp)
    assert w.status == "escaped" and w.frame == world.frame


@pytest.mark.slow
@pytest.mark.parametrize("name", LEVELS)
def test_level_can_be_lost(name):
    level = load_level(level_dir() / f"{name}.toml")
    world = plan_capture(level)
    assert world.status == "caught", (name, world.summary())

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


def dark_path(level, pf, goal):
    """Grid path to ``goal`` that prefers darkness and keeps off patrol routes.

    The path finder's own graph, re-weighted: each edge costs its length times
    ``1 + 30 * lamp light + 4 * (near a patrol route)`` averaged over its two cells.
    Unsmoothed (smoothing would cut back across the light it avoids).
    """
    from scipy.sparse.csgraph import dijkstra

    from engine.occlusion import Occluders, lit_exposure
    from game.guards import RouteTable

    xz = pf.grid.to_world(pf.cells)
    occ = Occluders(level.box_min, level.box_max)
    pts = np.column_stack([xz[:, 0], np.full(len(xz), 0.85), xz[:, 1]])
    lit = lit_exposure(occ, [l.light for l in level.lamps], pts) if level.lamps else np.zeros(len(xz))
    routes = RouteTable.from_guards(level.guards)
    near = np.zeros(len(xz))
    for g in range(len(level.guards)):  # distance of every cell to the route polyline
        a, b = routes.points[g, :-1], routes.points[g, 1:]
        d = b - a
        dd = np.maximum((d * d).sum(-1), 1e-12)
        t = np.clip(((xz[:, None, :] - a[None]) * d[None]).sum(-1) / dd, 0, 1)
        dist = np.linalg.norm(xz[:, None, :] - (a[None] + t[..., None] * d[None]), axis=-1).min(1)
        near = np.maximum(near, dist < 3.0)
    pen = 1.0 + 30.0 * np.minimum(lit, 1.0) + 4.0 * near
    g = pf.graph.copy().tocsr()
    rows = np.repeat(np.arange(g.shape[0]), np.diff(g.indptr))
    g.data = g.data * 0.5 * (pen[rows] + pen[g.indices])
    src = int(pf.node[pf.grid.nearest_free(level.player_start)])
    dst = int(pf.node[pf.grid.nearest_free(goal, max_dist=1.0)])
    _, pred = dijkstra(g, directed=False, indices=src, return_predecessors=True)
    chain = [dst]
    while chain[-1] != src:
        chain.append(int(pred[chain[-1]]))
    return xz[np.array(chain[::-1])]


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
    path = dark_path(level, pf, goal)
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

""":func:`warm_up`: compile (first start) or load from numba's disk cache (later starts)
every kernel of the compiled step, reporting progress, before anything steps a world
(:func:`warm_up_mixed`: the drivers of batches of many levels).

A fresh install compiles for about 15 s on the first step; the window calls this in a
background thread while it draws a loading line (:mod:`umbra.game.view.session`), so
the first frame of play never waits. Where the package folder cannot be written (a
read-only install) numba caches in its user-wide folder instead (or ``NUMBA_CACHE_DIR``);
where no cache can be written at all, the kernels still compile, for this process only.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

# One guard with a path to walk, a lamp, a box and the player in sneak: every kernel
# runs on its first call (the kernels' argument types do not depend on the level).
WARM_LEVEL = """
[level]
name = "warm-up"
ambient = 0.1
[world]
min = [0.0, 0.0]
max = [10.0, 10.0]
[player]
start = [2.0, 2.0]
[exit]
min = [8.5, 8.5]
max = [9.5, 9.5]
[[box]]
name = "crate"
min = [4.0, 0.0, 4.0]
max = [5.0, 1.0, 5.0]
[[lamp]]
name = "lamp"
position = [3.0, 2.8, 3.0]
direction = [0.0, -1.0, 0.0]
range = 5.0
outer_angle = 35.0
intensity = 6.0
[[guard]]
name = "guard"
patrol = [[2.0, 7.0], [7.0, 7.0]]
"""

STAGES = ("move", "lights", "perceive", "events")
"""The stages :func:`warm_up` runs, in order (one progress report after each)."""


def warm_up(progress: Callable[[int, int, str], None] | None = None, arena=None) -> float:
    """Compile or load every kernel of the compiled step by running each stage once.

    Parameters
    ----------
    progress : callable, optional
        Called as ``progress(done, total, stage)`` before each stage (``done`` of
        ``total`` finished) and once at the end (``done == total``, stage ``"ready"``).
    arena : Arena, optional
        A level to run on; default a small built-in one.

    Returns
    -------
    float
        Seconds it took (about 15 the first time, well under one from the cache).
    """
    from umbra.game.level import load_level_text
    from umbra.game.world.arena import Arena
    from umbra.game.world.batch import WorldBatch
    from umbra.game.world.compiled import lamps as lamp_kernels
    from umbra.game.world.compiled import sight as sight_kernels
    from umbra.game.world.compiled import step as compiled
    from umbra.game.world.compiled.tables import kernels_of
    from umbra.game.world.state import DT, World, new_world_fields

    t0 = time.perf_counter()
    report = progress or (lambda done, total, stage: None)
    if arena is None:
        arena = Arena.from_level(load_level_text(WARM_LEVEL, "warm-up.toml"))
    batch = WorldBatch.stack([World(**new_world_fields(arena, 0))])
    inp = np.array([[1.0, 0.0, 0.0, 1.0]])
    playing, t = np.ones(1, bool), batch.time + DT
    n = len(STAGES)
    report(0, n, "move")
    moved = compiled.move(batch, inp, DT, playing)
    report(1, n, "lights")
    lit = compiled.lights(batch, moved, t, DT, playing)
    report(2, n, "perceive")
    sensed = compiled.perceive(batch, moved, lit, DT, playing)
    report(3, n, "events")
    compiled.events(batch, moved, lit, sensed, t, DT, playing)
    lamp_kernels.warm_up(arena)   # the lamp rules' kernels run only on levels with switches
    # ... and so does placing the lamps the light stage culled (for their view cones).
    K = kernels_of(arena)
    sight_kernels.place_rest(playing, batch.guard_pos, batch.guard_heading, lit.guard_yaw,
                             K.constants(DT), K.guards, K.solids, lit.apex.copy(),
                             lit.axis.copy())
    # Guards' paths string-pull with a compiled line of sight (umbra.game.world.pathing).
    arena.paths.line_of_sight(np.zeros(2), np.ones(2))
    # ... and answer requests compiled (umbra.game.world.compiled.paths): one of each kind.
    start = np.asarray(arena.level.player_start, float)
    arena.paths.path(start, start + 0.01)
    arena.paths.path(start, np.asarray(arena.level.guards[0].patrol[0], float)
                     if arena.level.guards else start + 1.0)
    report(n, n, "ready")
    return time.perf_counter() - t0


def warm_up_mixed(arena=None) -> float:
    """Compile or load the mixed batch's drivers (:mod:`umbra.game.world.compiled.mixed`)
    and its padded tables by stepping two worlds in two slots of ``arena`` (default the
    built-in level) once. Apart from :func:`warm_up`: only mixed batches
    (``Umbra-Procgen-v0``'s vector env) need them, and loading the drivers' code
    costs most of a second that the window's start has no use for. Returns seconds."""
    from umbra.game.level import load_level_text
    from umbra.game.world.arena import Arena
    from umbra.game.world.compiled.stack import LevelStack
    from umbra.game.world.compiled.step import step_batch_lights
    from umbra.game.world.update import new_mixed_batch

    t0 = time.perf_counter()
    if arena is None:
        arena = Arena.from_level(load_level_text(WARM_LEVEL, "warm-up.toml"))
    mixed = new_mixed_batch(LevelStack(arena, 2), [0, 1], [0, 1])
    step_batch_lights(mixed, np.array([[1.0, 0.0, 0.0, 1.0, 0.0]] * 2))
    return time.perf_counter() - t0

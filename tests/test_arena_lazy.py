"""An arena builds its path finder at the first path request, the same one as before."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from umbra.game.level import load_level
from umbra.game.rl.levels import generated_arena
from umbra.game.world.arena import Arena
from umbra.game.world.pathing import PathFinder
from umbra.game.world.update import new_batch, step_batch

WAREHOUSE = Path(__file__).resolve().parent.parent / "levels" / "warehouse.toml"


def test_the_path_finder_is_built_at_its_first_use_and_kept():
    lv = load_level(WAREHOUSE)
    arena = Arena.from_level(lv)
    assert not arena.has_paths
    new_batch(arena, [0, 1])                          # a fresh world asks for no path
    assert not arena.has_paths
    pf = arena.paths
    assert arena.has_paths and arena.paths is pf
    eager = PathFinder.from_level(lv, cell=0.25, radius=lv.tuning.player_radius)
    a, b = np.asarray(lv.player_start, float), np.asarray(lv.guards[0].patrol[0], float)
    got, want = pf.path(a, b), eager.path(a, b)
    assert got is not None and len(got) >= 1 and np.array_equal(got, want)
    assert np.array_equal(pf.grid.free, eager.grid.free)
    assert len(pf._routes) == len(eager._routes) > 0   # the patrols' trees, as before


def test_generated_arenas_keep_no_patrol_trees_and_step_without_a_path_finder():
    arena = generated_arena("easy", 123456)
    b = new_batch(arena, [3])
    for _ in range(5):                                  # standing still: nobody leaves a route
        b = step_batch(b, np.zeros((1, 5)))
    assert not arena.has_paths
    assert len(arena.paths._routes) == 0 and len(arena.paths.cells) > 0


def test_an_arena_copied_from_its_fields_builds_the_same_path_finder():
    lv = load_level(WAREHOUSE)
    arena = Arena.from_level(lv)
    arena.paths
    copy = Arena(**arena.__dict__)
    assert not copy.has_paths and copy.level is arena.level
    a, b = np.asarray(lv.player_start, float), np.asarray(lv.guards[1].patrol[0], float)
    assert np.array_equal(copy.paths.path(a, b), arena.paths.path(a, b))

"""The observer's rasters from the shared grid equal those built cell by cell, bit for bit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from umbra.game.level import load_level
from umbra.game.rl.levels import generated_arena
from umbra.game.rl.observe import Observer, boxes_cover, rasters_of
from umbra.game.world.arena import Arena
from umbra.game.world.update import new_batch

LEVELS = Path(__file__).resolve().parent.parent / "levels"


def same_rasters(a: Observer, b: Observer) -> None:
    assert a.shape == b.shape
    for name in ("occ", "light", "lamp_light"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype == np.float32 and x.shape == y.shape, name
        assert x.tobytes() == y.tobytes(), name


@pytest.mark.parametrize("name", ["warehouse", "courtyard", "gallery", "decoy"])
def test_shared_rasters_equal_the_plain_ones_on_bundled_levels(name):
    arena = Arena.from_level(load_level(LEVELS / f"{name}.toml"))
    for patch, cell in ((9, 0.5), (5, 0.35)):
        fast, plain = Observer(arena, patch, cell), Observer(arena, patch, cell, shared=False)
        same_rasters(fast, plain)
        assert max(fast.light.max(), fast.lamp_light.max()) > 0       # lamps light
        assert 0 < fast.occ.mean() < 1                                # walls block
    if name in ("gallery", "decoy"):                                 # switchable lamps
        assert fast.lamp_light.shape[0] == len(arena.level.switch_lamps) > 0
        assert fast.lamp_light.max() > 0


def test_shared_rasters_equal_the_plain_ones_on_generated_levels_and_observe_alike():
    for difficulty in ("easy", "normal", "hard"):
        for seed in (5, 6):
            arena = generated_arena(difficulty, 9000 + seed)
            fast, plain = Observer(arena), Observer(arena, shared=False)
            same_rasters(fast, plain)
            b = new_batch(arena, [1, 2])
            got, want = fast.observe(b), plain.observe(b)
            for k in want:
                assert got[k].tobytes() == want[k].tobytes(), (difficulty, seed, k)


def test_levels_of_one_size_share_one_raster_grid():
    a, b = generated_arena("normal", 777001), generated_arena("normal", 777002)
    lo, hi = a.level.world_min, a.level.world_max
    assert np.array_equal(hi, b.level.world_max)
    assert rasters_of(lo, hi, 9, 0.5) is rasters_of(b.level.world_min, b.level.world_max, 9, 0.5)
    assert rasters_of(lo, hi, 9, 0.5) is not rasters_of(lo, hi, 7, 0.5)


def test_boxes_cover_marks_points_in_or_on_a_rectangle():
    xs, zs = np.array([0.0, 1.0, 2.0, 3.0]), np.array([0.0, 1.0, 2.0])
    got = boxes_cover(xs, zs, [[1.0, 0.5], [2.5, 2.0]], [[2.0, 1.0], [9.0, 9.0]])
    want = np.array([[0, 0, 0, 0], [0, 1, 1, 0], [0, 0, 0, 1]], bool)
    assert np.array_equal(got, want)
    assert not boxes_cover(xs, zs, np.zeros((0, 2)), np.zeros((0, 2))).any()

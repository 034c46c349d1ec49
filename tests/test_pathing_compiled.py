"""Guards' path requests compiled (game/world/compiled/paths.py) and in plain Python:
the same paths, bit for bit, on every bundled level."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.game.level import load_level
from umbra.game.level.walkgrid import WalkGrid
from umbra.game.world.compiled import paths as compiled_paths
from umbra.game.world.pathing import PathFinder
from umbra.paths import bundled_levels, resolve_level


def _pairs(lv, rng, n):
    """Random (start, goal) pairs: anywhere on the plan, near each other, on the patrols."""
    lo, hi = np.asarray(lv.world_min, float), np.asarray(lv.world_max, float)
    starts = rng.uniform(lo, hi, (n, 2))
    goals = np.vstack([rng.uniform(lo, hi, (n // 2, 2)),
                       starts[n // 2:] + rng.uniform(-3, 3, (n - n // 2, 2))])
    patrol = np.vstack([np.asarray(g.patrol, float) for g in lv.guards] or [np.zeros((0, 2))])
    if len(patrol):
        k = rng.integers(0, len(patrol), n // 4)
        starts[:n // 4] = patrol[k] + rng.normal(0, 0.2, (n // 4, 2))
    return starts, goals


@pytest.mark.parametrize("name", bundled_levels())
def test_compiled_paths_equal_the_plain_form_on_every_bundled_level(name, tmp_path, monkeypatch):
    monkeypatch.setenv("UMBRA_CACHE_DIR", str(tmp_path))
    lv = load_level(resolve_level(name))
    grid = WalkGrid.from_level(lv, cell=0.25, radius=0.3)
    fast, plain = PathFinder(grid, compiled=True), PathFinder(grid, compiled=False)
    assert fast._kernel_args is not None and plain._kernel_args is None
    starts, goals = _pairs(lv, np.random.default_rng(7), 60)
    found = 0
    for a, b in zip(starts, goals):
        for snap in (1.5, 0.4):
            want, got = plain.path(a, b, snap), fast.path(a, b, snap)
            assert (want is None) == (got is None), (a, b, snap)
            if want is not None:
                found += 1
                assert want.shape == got.shape and want.tobytes() == got.tobytes(), (a, b, snap)
    assert found >= 20   # the comparison is not all "unreachable"


def test_compiled_snap_equals_nearest_free():
    lv = load_level(resolve_level("warehouse"))
    grid = WalkGrid.from_level(lv, cell=0.25, radius=0.3)
    free = np.ascontiguousarray(grid.free, bool)
    rng = np.random.default_rng(1)
    lo, hi = np.asarray(lv.world_min, float), np.asarray(lv.world_max, float)
    for p in rng.uniform(lo - 1.0, hi + 1.0, (300, 2)):
        for d in (0.2, 1.5):
            ij = grid.nearest_free(p, max_dist=d)
            flat = compiled_paths.near_cell(p[0], p[1], d, np.asarray(grid.origin, float),
                                            grid.cell, free)
            assert flat == (-1 if ij is None else ij[0] * free.shape[1] + ij[1])


def test_compiled_clearance_equals_clear_segments():
    lv = load_level(resolve_level("courtyard"))
    grid = WalkGrid.from_level(lv, cell=0.25, radius=0.3)
    pf = PathFinder(grid, compiled=True)
    _, _, _, _, lo, hi, radius, verts, solid, pmin, pmax = pf._kernel_args
    rng = np.random.default_rng(2)
    a = rng.uniform(lv.world_min, lv.world_max, (400, 2))
    b = a + rng.uniform(-4, 4, (400, 2))
    want = grid.clear_segments(a, b)
    got = np.array([compiled_paths.clear(p[0], p[1], q[0], q[1], lo, hi, radius, verts, solid,
                                         pmin, pmax) for p, q in zip(a, b)])
    assert want.any() and not want.all()
    np.testing.assert_array_equal(got, want)

"""The compiled walk-grid rasters give the numpy forms' cells and scipy's labels."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage

from umbra.game.level import load_level
from umbra.game.level.generate import generated_level, spec
from umbra.game.level.raster import label4
from umbra.game.level.walkgrid import WalkGrid, check_cell

LEVELS = sorted(p for p in (Path(__file__).resolve().parent.parent / "levels").glob("*.toml")
                if p.stem != "campaign")


def grids(level, cell: float, radius: float):
    return [WalkGrid.from_level(level, cell=cell, radius=radius, compiled=c) for c in (True, False)]


@pytest.mark.parametrize("path", LEVELS, ids=lambda p: p.stem)
def test_compiled_boxes_free_the_same_cells_on_every_bundled_level(path):
    lv = load_level(path)
    for cell, radius in ((0.25, lv.tuning.player_radius), (check_cell(lv.world_min, lv.world_max), 0.3),
                         (0.37, 0.71)):
        fast, plain = grids(lv, cell, radius)
        assert fast.free.shape == plain.free.shape
        assert np.array_equal(fast.free, plain.free), (path.stem, cell)
        assert 0 < fast.free.sum() < fast.free.size        # walls block, floor stays
        assert np.array_equal(fast.labels, ndimage.label(fast.free)[0])


def test_compiled_boxes_free_the_same_cells_on_generated_levels():
    for difficulty in ("easy", "normal", "hard"):
        for seed in range(4):
            lv = generated_level(spec(seed, difficulty=difficulty))
            for cell in (0.25, 0.05):
                fast, plain = grids(lv, cell, lv.tuning.player_radius)
                assert np.array_equal(fast.free, plain.free), (difficulty, seed, cell)


def test_label4_numbers_components_as_scipy_does():
    rng = np.random.default_rng(3)
    for p in (0.3, 0.5, 0.6, 0.8):
        free = rng.random((37, 23)) < p
        lab, n = label4(free)
        want, wn = ndimage.label(free)
        assert n == wn and lab.dtype == want.dtype and np.array_equal(lab, want)
    lab, n = label4(np.zeros((4, 5), bool))
    assert n == 0 and not lab.any()
    # A spiral corridor: one component however it winds.
    free = np.zeros((9, 9), bool)
    free[0, :] = free[:, 8] = free[8, :] = free[2:, 0] = free[2, :7] = True
    lab, n = label4(free)
    assert n == 1 and (lab[free] == 1).all()


def test_a_box_across_the_only_door_splits_the_floor_in_both_forms():
    from umbra.game.level.walkgrid import box_footprint

    wall = [box_footprint("w1", [4.9, 0, 0], [5.1, 2, 4.0]), box_footprint("w2", [4.9, 0, 5.0],
                                                                       [5.1, 2, 10.0])]
    door_shut = wall + [box_footprint("crate", [5.2, 0, 3.9], [6.0, 1, 5.1])]
    for fps, parts in ((wall, 1), (door_shut, 2)):
        for compiled in (True, False):
            g = WalkGrid.from_footprints([0, 0], [10, 10], fps, cell=0.05, radius=0.3,
                                         compiled=compiled)
            assert label4(np.ascontiguousarray(g.free))[1] == parts


def test_box_footprints_are_box_footprint_of_each_blocking_box():
    from umbra.game.level.walkgrid import blocks_walking, box_footprint, box_footprints

    for path in LEVELS:
        boxes = load_level(path).boxes
        got = box_footprints(boxes)
        want = [box_footprint(b.name, b.min, b.max) for b in boxes if blocks_walking(b.min, b.max)]
        assert [f.name for f in got] == [f.name for f in want] and len(got) > 0
        for f, w in zip(got, want):
            assert f.kind == w.kind == "box" and f.polygon.tobytes() == w.polygon.tobytes()
    assert box_footprints([]) == []


def test_labels_at_reads_the_label_of_every_cell_without_the_grid():
    rng = np.random.default_rng(5)
    lv = generated_level(spec(2, difficulty="normal"))
    grids = [WalkGrid.from_level(lv, cell=0.05)]
    grids += [WalkGrid(origin=np.zeros(2), cell=1.0, radius=0.0, free=rng.random((31, 17)) < p)
              for p in (0.2, 0.55, 0.9)]
    for g in grids:
        cells = np.argwhere(np.ones(g.shape, bool))
        got = g.labels_at(cells)                       # from the runs: no label grid yet
        assert "labels" not in g.__dict__
        want = ndimage.label(g.free)[0]
        assert got.dtype == np.int32 and np.array_equal(got, want.ravel())
        assert np.array_equal(g.labels, want) and np.array_equal(g.labels_at(cells), got)

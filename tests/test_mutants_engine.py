"""Behaviour that surviving mutants of tools/mutation.py showed to be untested (engine).

engine/broadphase.py: the grid's layout by value (its cell edge is the median footprint
edge, its origin the boxes' lower floor corner, each box bucketed in the cells its
footprint covers, the cell coarsened by 1.5 until the grid fits MAX_CELLS), its answers on
empty inputs, and its own first-entry test, where touching a box is not entering it.
"""

from __future__ import annotations

import numpy as np
import pytest

from umbra.engine.broadphase import DENSE_BELOW, MAX_CELLS, BoxGrid
from umbra.engine.occlusion import first_entry


def _row_of_boxes(n=30):
    """n boxes 2 m x 2 m on the floor, 3 m apart along x from (10, 5); heights vary."""
    i = np.arange(n, dtype=float)
    bmin = np.stack([10.0 + 3.0 * i, np.zeros(n), np.full(n, 5.0)], axis=1)
    bmax = np.stack([12.0 + 3.0 * i, 1.0 + i, np.full(n, 7.0)], axis=1)
    return bmin, bmax


def test_grid_layout_by_value():
    bmin, bmax = _row_of_boxes()
    g = BoxGrid(bmin, bmax)
    assert not g.dense
    # Every footprint edge is 2 m, the extent 89 m x 2 m: the cell is the median edge.
    assert g.cell == 2.0
    np.testing.assert_array_equal(g.origin, [10.0, 5.0])
    np.testing.assert_array_equal(g.shape, [45, 2])
    # Box i starts at x = 3 i m from the origin: cell floor(1.5 i); every box starts in
    # the first row of cells and reaches the second (z = 7 is 1 cell from z = 5).
    i = np.arange(30)
    np.testing.assert_array_equal(g.bx0, np.floor(1.5 * i).astype(int))
    np.testing.assert_array_equal(g.bz0, 0)
    # Box i covers x cells floor(1.5 i) .. floor(1.5 i + 1) (one or two), in both rows.
    want = np.zeros((2, 45), int)
    for k in i:
        want[:, int(np.floor(1.5 * k)):int(np.floor(1.5 * k + 1.0)) + 1] += 1
    np.testing.assert_array_equal(g.count.reshape(2, 45), want)
    assert g.count.sum() == len(g.boxes) == want.sum()


def _diagonal_boxes():
    # 25 boxes along the floor diagonal; the last ends at (127.5, 127.5): extent 127.5 m.
    i = np.arange(25, dtype=float)[:, None]
    bmin = np.hstack([5.0 * i, np.zeros_like(i), 5.0 * i])
    bmax = bmin + [2.5, 1.0, 2.5]
    bmax[-1] = [127.5, 1.0, 127.5]
    return bmin, bmax


def test_grid_keeps_a_given_cell_that_fits_max_cells_exactly():
    # 1 m cells over 127.5 m: floor(127.5) + 1 = 128 per axis, 128^2 = MAX_CELLS exactly.
    assert MAX_CELLS == 128 * 128
    g = BoxGrid(*_diagonal_boxes(), cell=1.0)
    assert g.cell == 1.0
    np.testing.assert_array_equal(g.shape, [128, 128])


def test_grid_coarsens_a_too_fine_cell_by_steps_of_one_and_a_half():
    # 0.5 m -> 256^2 cells, 0.75 m -> 171^2, both too many; 1.125 m -> 114^2 fits.
    g = BoxGrid(*_diagonal_boxes(), cell=0.5)
    assert g.cell == 0.5 * 1.5 * 1.5
    np.testing.assert_array_equal(g.shape, [114, 114])
    assert np.prod(g.shape) <= MAX_CELLS


@pytest.mark.parametrize("n_boxes", [0, 3, 30])
def test_grid_answers_on_empty_inputs_are_empty(n_boxes):
    bmin, bmax = _row_of_boxes(n_boxes)
    g = BoxGrid(bmin, bmax)
    none = np.zeros((0, 3))
    seg_lo, seg_hi = np.array([[9.0, 0.5, 6.0]]), np.array([[11.0, 0.5, 6.0]])
    calls = [g.pairs(none, none)] + ([g.pairs(seg_lo, seg_hi)] if n_boxes == 0 else [])
    for si, bi in calls:     # no segments, or no boxes: no pairs
        assert si.shape == bi.shape == (0,)
        assert si.dtype == bi.dtype == np.int64
    assert g.blocked(none, none).shape == (0,)
    assert g.first_entry(none, none).shape == (0,)
    if n_boxes:
        # A segment through box 0 does meet it (the empty answers are not the only ones).
        a, b = np.array([[9.0, 0.5, 6.0]]), np.array([[11.0, 0.5, 6.0]])
        assert g.blocked(a, b).tolist() == [True]
        assert g.first_entry(a, b)[0] == 0.5


@pytest.mark.parametrize("n_boxes", [1, DENSE_BELOW + 6])
def test_grid_first_entry_touching_an_edge_is_not_entering(n_boxes):
    # Box 0 is the unit cube; the others (if any) lie far away along x. The first segment
    # passes exactly through the cube's (x=1, y=1) edge at u = 0.5 (its slab intervals
    # meet in one parameter), the second goes 0.25 m lower and enters at u = 0.375.
    extra_min = np.array([[10.0 + 3.0 * k, 0.0, 0.0] for k in range(n_boxes - 1)]).reshape(-1, 3)
    bmin = np.vstack([[0.0, 0.0, 0.0], extra_min])
    bmax = np.vstack([[1.0, 1.0, 1.0], extra_min + 1.0])
    g = BoxGrid(bmin, bmax)
    assert g.dense == (n_boxes < DENSE_BELOW)
    a = np.array([[0.0, 2.0, 0.5], [0.0, 1.75, 0.5]])
    b = np.array([[2.0, 0.0, 0.5], [2.0, -0.25, 0.5]])
    got = g.first_entry(a, b)
    np.testing.assert_array_equal(got, [np.inf, 0.375])
    np.testing.assert_array_equal(got, first_entry(a, b, bmin, bmax))
    assert g.blocked(a, b).tolist() == [False, True]


# -- engine/cone.py: a ray exactly parallel to a generator -------------------------------------
# Unit directions 30 deg off the axis of a 30 deg cone for which the quadratic's leading
# coefficient A = sin^2 dz^2 - cos^2 (dx^2 + dy^2) rounds to exactly 0 (found by a search
# over azimuths and ulps of dz): the linear case of engine/cone.py's _segment_local.
_GENERATOR_PARALLEL = np.array([[-0.06200178584788676, 0.4961408857891806, 0.8660254037844387],
                                [-0.3919070015760715, -0.31049782948621885, 0.8660254037844387],
                                [-0.48133407146621154, -0.13534220201311895, 0.8660254037844387]])


@pytest.mark.parametrize("height", [1.0, 3.0])
def test_ray_parallel_to_a_generator_from_the_axis_stays_lit_to_the_range(height):
    import math

    from umbra.engine.cone import Spotlight, ray_segment, _normalise_rows

    light = Spotlight(position=[0.0, 0.0, 0.0], direction=[0.0, 0.0, 1.0],
                      outer_angle=math.radians(30), inner_angle=math.radians(20), range=10.0,
                      intensity=1.0)
    d = _GENERATOR_PARALLEL
    np.testing.assert_array_equal(_normalise_rows(d), d)          # already unit rows
    # From a point on the axis the ray runs parallel to the cone's surface, inside it,
    # until it leaves the range ball: t in [0, t_ball], |o + t d| = 10.
    o = np.array([[0.0, 0.0, height]])
    t_enter, t_exit, hit = ray_segment(light, np.repeat(o, 3, axis=0), d)
    od = height * d[:, 2]
    t_ball = -od + np.sqrt(od * od - height * height + 100.0)
    assert hit.tolist() == [True, True, True]
    np.testing.assert_array_equal(t_enter, 0.0)
    np.testing.assert_allclose(t_exit, t_ball, rtol=1e-12)

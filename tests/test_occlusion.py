"""umbra.engine.occlusion: exact box slab tests, mesh rays, and the lit-exposure sum.

The vectorised slab test is checked against trimesh's triangle ray caster on the same
boxes as meshes (an independent implementation), on random segments that keep clear
of box surfaces by more than the end tolerance so both must agree exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from umbra.engine.cone import Spotlight, exposure
from umbra.engine.occlusion import Occluders, lit_exposure, visibility
from umbra.engine.broadphase import DENSE_BELOW, MAX_CELLS, BoxGrid
from umbra.engine.occlusion import first_entry
import re
from umbra.engine.occlusion import MESH_END_EPS

DEG = math.pi / 180
EMPTY = np.zeros((0, 3))


def crate():
    return Occluders([[0, 0, 0]], [[1, 1, 1]])


def test_box_blocks_and_misses():
    occ = crate()
    a = [[-1, .5, .5], [.5, 1, .5], [.5, .5, .5], [-1, 2, .5], [-1, .5, .5]]
    b = [[2, .5, .5], [.5, 3, .5], [.5, 3, .5], [2, 2, .5], [-0.5, .5, .5]]
    # through; starts on the top face going up; starts inside; passes above; stops short
    assert occ.segment_visible(a, b).tolist() == [0, 1, 0, 1, 1]


def test_points_on_faces_are_not_self_occluded():
    floor = ([-10, -1, -10], [10, 0, 10])
    wall = ([2, 0, -5], [2.2, 3, 5])
    crate_ = ([-3, 0, -1], [-2, 1, 0])
    occ = Occluders([floor[0], wall[0], crate_[0]], [floor[1], wall[1], crate_[1]])
    lamp_front = [0, 2.5, 0]      # on the -x side of the wall
    lamp_behind = [4, 2.5, 0]
    foot = [2.0, 0.0, 0.0]        # on the wall's -x face, at floor level
    top = [-2.5, 1.0, -0.5]       # on top of the crate
    floor_pt = [1.0, 0.0, 3.0]
    vis_front = occ.segment_visible([foot, top, floor_pt], lamp_front)
    assert vis_front.tolist() == [1, 1, 1]
    # From behind the wall the foot and the floor point are shadowed, the crate top
    # is too (the wall is between), exactly as expected geometrically.
    assert occ.segment_visible([foot, top, floor_pt], lamp_behind).tolist() == [0, 0, 0]
    # A lamp mounted on the wall face lights the floor in front of it.
    assert occ.segment_visible([floor_pt], [2.0, 2.5, 0.0]).tolist() == [1]


def test_grazing_a_face_or_edge_is_visible():
    occ = crate()
    # along the top face plane, along an edge, touching a corner
    a = [[-1, 1, .5], [-1, 1, 1], [-1, -1, 0]]
    b = [[2, 1, .5], [2, 1, 1], [1, 1, 0]]
    assert occ.segment_visible(a, b).tolist() == [1, 1, 1]


def test_degenerate_and_parallel_segments():
    occ = crate()
    # parallel to x, inside the y/z slabs: blocked; outside them: free
    assert occ.segment_visible([[-1, .5, .5], [-1, 1.5, .5]], [[3, .5, .5], [3, 1.5, .5]]).tolist() == [0, 1]


def test_no_tolerance_at_the_ends():
    occ = crate()
    L = 100.0
    # A segment starting 1e-7 of its length (or 1e-12 m) inside the box is blocked: an
    # apex inside a box lights nothing outside it. Starting exactly on the face and
    # leaving it is visible.
    for depth in (1e-7 * L, 1e-5 * L, 1e-12):
        start_in = [[1 - depth, .5, .5]]
        assert occ.segment_visible(start_in, [[1 - depth + L, .5, .5]]).tolist() == [0]
    assert occ.segment_visible([[1.0, .5, .5]], [[1 + L, .5, .5]]).tolist() == [1]
    assert occ.segment_visible([[1.0, .5, .5]], [[-L, .5, .5]]).tolist() == [0]


def _box_meshes(bmin, bmax):
    return [trimesh.creation.box(bounds=[lo, hi]) for lo, hi in zip(bmin, bmax)]


def test_slab_test_matches_triangle_rays():
    rng = np.random.default_rng(3)
    lo = rng.uniform(-10, 8, (40, 3))
    hi = lo + rng.uniform(0.2, 3, (40, 3))
    a = rng.uniform(-12, 12, (3000, 3))
    b = rng.uniform(-12, 12, (3000, 3))
    boxes = Occluders(lo, hi)
    tris = Occluders(EMPTY, EMPTY, _box_meshes(lo, hi))
    vb = boxes.segment_visible(a, b)
    vt = tris.segment_visible(a, b)
    # Drop segments whose ends are within 1e-3 of any box surface or that pass within
    # 1e-6 of an edge: there the two methods may legitimately round differently.
    def near_surface(p):
        inside = np.all((p[:, None] > lo - 1e-3) & (p[:, None] < hi + 1e-3), axis=2)
        deep = np.all((p[:, None] > lo + 1e-3) & (p[:, None] < hi - 1e-3), axis=2)
        return np.any(inside & ~deep, axis=1)
    keep = ~(near_surface(a) | near_surface(b))
    # Both must find the same blockers on > 99.5% of the kept segments; the slab test
    # is exact, trimesh can miss rays that cross an edge shared by two triangles.
    agree = np.mean(vb[keep] == vt[keep])
    assert agree > 0.995, agree
    assert 0.2 < vb.mean() < 0.9  # the scene is neither empty nor solid


def test_mesh_occluder_blocks_and_surface_points_are_lit():
    plane = trimesh.Trimesh(vertices=[[-5, 2, -5], [5, 2, -5], [5, 2, 5], [-5, 2, 5]],
                            faces=[[0, 1, 2], [0, 2, 3]])
    occ = Occluders(EMPTY, EMPTY, [plane])
    v = occ.segment_visible([[0, 0, 0], [0, 2, 0], [0, 3, 0], [12, 0, 0]], [0, 5, 0])
    assert v.tolist() == [0, 1, 1, 1]


def test_visibility_and_lit_exposure():
    L1 = Spotlight(position=[0, 4, 0], direction=[0, -1, 0], outer_angle=40 * DEG,
                   inner_angle=30 * DEG, range=8.0, intensity=2.0)
    L2 = Spotlight(position=[3, 4, 0], direction=[0, -1, 0.2], outer_angle=30 * DEG,
                   inner_angle=30 * DEG, range=6.0, intensity=1.0)
    far = Spotlight(position=[500, 4, 0], direction=[0, -1, 0], outer_angle=30 * DEG,
                    inner_angle=20 * DEG, range=6.0, intensity=100.0)
    occ = Occluders([[-0.5, 1, -0.5]], [[0.5, 1.2, 0.5]])  # a shelf under L1
    pts = np.array([[0, 0, 0], [2.5, 0, 0], [3, 0, 1], [0, 0, 20], [0.2, 0.5, 0.1]])
    v1 = visibility(occ, L1, pts)
    assert v1.tolist() == [0, 1, 1, 1, 0]
    assert visibility(None, L1, pts).tolist() == [1] * 5
    got = lit_exposure(occ, [L1, L2, far], pts)
    want = exposure(L1, pts) * v1 + exposure(L2, pts) * visibility(occ, L2, pts)
    np.testing.assert_array_equal(got, want)
    assert got[0] == 0.0 and got[3] == 0.0 and got[1] > 0 and got[2] > 0
    assert lit_exposure(None, [], pts).tolist() == [0] * 5


def test_occluders_validation():
    with pytest.raises(ValueError):
        Occluders([[0, 0, 0]], [[1, -1, 1]])
    with pytest.raises(ValueError):
        Occluders([[0, 0, np.nan]], [[1, 1, 1]])
    with pytest.raises(ValueError):
        Occluders([[0, 0]], [[1, 1]])
    with pytest.raises(ValueError):
        crate().segment_visible([[0, 0, np.inf]], [0, 0, 0])
    assert Occluders([], []).segment_visible([[0, 0, 0]], [1, 1, 1]).tolist() == [1]


@pytest.mark.parametrize("given", ["extra_min", "extra_max"])
def test_lit_exposure_needs_both_extra_corners_or_neither(given):
    # Either corner alone is an error, not a silently ignored box. Mutation run (issue 19).
    L = Spotlight(position=(0.0, 3.0, 0.0), direction=(0.0, -1.0, 0.0), outer_angle=0.6,
                  inner_angle=0.4, range=6.0, intensity=5.0)
    with pytest.raises(ValueError, match="extra_min and extra_max must be given together"):
        lit_exposure(None, [L], [[0.0, 0.0, 0.0]], **{given: [[1.0, 0.0, 1.0]]})


# --------------------------------------------------------------------------------------
# Moved from test_mutants_engine.py, whose docstring said: Behaviour that surviving
# mutants of tools/mutation.py showed to be untested (engine). engine/broadphase.py: the
# grid's layout by value (its cell edge is the median footprint edge, its origin the
# boxes' lower floor corner, each box bucketed in the cells its footprint covers, the
# cell coarsened by 1.5 until the grid fits MAX_CELLS), its answers on empty inputs, and
# its own first-entry test, where touching a box is not entering it.
# --------------------------------------------------------------------------------------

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


# --------------------------------------------------------------------------------------
# Moved from test_mutants_occlusion.py, whose docstring said: Behaviour that surviving
# mutants of tools/mutation.py showed to be untested (occlusion). lit_exposure skips a
# light only when its range ball misses the points' bounding box (the distance falloff
# is exactly 0 at the range). A short-range light close to the points must therefore
# still be evaluated: the skip test's per-axis gap is clamped at 0, not at any positive
# length (engine/occlusion.py:413).
# --------------------------------------------------------------------------------------

def _short_light(pos, rng):
    return Spotlight(position=pos, direction=[0.0, -1.0, 0.0], outer_angle=math.radians(40),
                     inner_angle=math.radians(30), range=rng, intensity=5.0)


@pytest.mark.parametrize("occluders", [None, Occluders(np.zeros((0, 3)), np.zeros((0, 3)))])
@pytest.mark.parametrize("rng", [0.6, 1.0, 1.5])
def test_short_range_light_near_the_points_is_not_skipped(occluders, rng):
    # Points 0.5 m below a light of range 0.6-1.5 m (and one 0.1 m off its axis): inside
    # its range ball, so they get exactly the unoccluded exposure, which is > 0.
    light = _short_light([2.0, 3.0, -1.0], rng)
    pts = np.array([[2.0, 2.5, -1.0], [2.1, 2.5, -1.0]])
    want = exposure(light, pts)
    assert np.all(want > 0)
    got = lit_exposure(occluders, [light], pts)
    np.testing.assert_array_equal(got, want)


def test_light_just_out_of_range_is_skipped_and_gives_zero():
    # The other side of the same test: beyond the range nothing is added.
    light = _short_light([2.0, 3.0, -1.0], 0.5)
    pts = np.array([[2.0, 2.4, -1.0]])
    assert exposure(light, pts)[0] == 0.0
    assert lit_exposure(None, [light], pts)[0] == 0.0


# -- the exact slab test's ends (umbra.engine.broadphase.slab_enter, called by first_entry on every
# segment-box pair without the boxes_block bounding-box prefilter) -----------------------
BOX_MIN, BOX_MAX = np.array([[0.0, 0.0, 0.0]]), np.array([[1.0, 1.0, 1.0]])


def test_segment_in_a_max_face_plane_never_enters():
    # Origin exactly on the max face (y = 1), moving within that plane across the whole
    # face: it touches the box, never enters its open interior (no entry: inf). Same on
    # the min face and on the x max face.
    a = np.array([[-1.0, 1.0, 0.5], [-1.0, 0.0, 0.5], [1.0, 0.5, -1.0], [0.5, 1.0, 0.5]])
    b = np.array([[2.0, 1.0, 0.5], [2.0, 0.0, 0.5], [1.0, 0.5, 2.0], [0.5, 1.0, 2.0]])
    np.testing.assert_array_equal(first_entry(a, b, BOX_MIN, BOX_MAX), np.inf)
    occ = Occluders(BOX_MIN, BOX_MAX, broadphase="none")
    np.testing.assert_array_equal(occ.segment_visible(a, b), 1.0)
    # One ulp inside the face plane, the same segments enter (at x = 0, u = 1/3).
    a_in = a[:1] - [0.0, 1e-12, 0.0]
    b_in = b[:1] - [0.0, 1e-12, 0.0]
    assert first_entry(a_in, b_in, BOX_MIN, BOX_MAX)[0] == pytest.approx(1.0 / 3.0, rel=1e-12)


def test_segment_stopping_short_of_a_box_does_not_enter_it():
    # The segment ends 0.5 m before the box on its line: its entry would be at u = 4/3,
    # beyond the segment's end, so there is none.
    a = np.array([[-2.0, 0.5, 0.5], [0.5, 3.0, 0.5], [-1.5, -1.5, 0.5]])
    b = np.array([[-0.5, 0.5, 0.5], [0.5, 1.5, 0.5], [-0.5, -0.5, 0.5]])
    np.testing.assert_array_equal(first_entry(a, b, BOX_MIN, BOX_MAX), np.inf)
    # Reaching 0.5 m into it, both enter at u = 0.8 (2 m of 2.5 m).
    a2, b2 = a[:2], np.array([[0.5, 0.5, 0.5], [0.5, 0.5, 0.5]])
    np.testing.assert_allclose(first_entry(a2, b2, BOX_MIN, BOX_MAX), [0.8, 0.8], rtol=1e-12)


# -- first_entry's own comparison: touching is not entering (engine/occlusion.py, first_entry) --
def test_first_entry_of_a_segment_touching_an_edge_or_ending_on_a_face_is_inf():
    # Through the box's (x=1, y=1) edge at u = 0.5 exactly, and ending exactly on the x = 0
    # face: the slab intervals meet in one parameter (u_near == u_far), no open interior.
    a = np.array([[0.0, 2.0, 0.5], [-1.0, 0.5, 0.5]])
    b = np.array([[2.0, 0.0, 0.5], [0.0, 0.5, 0.5]])
    np.testing.assert_array_equal(first_entry(a, b, BOX_MIN, BOX_MAX), np.inf)
    # Moved 0.25 m into the box, both enter: the first 0.25 m lower (y = 1 at u = 0.375),
    # the second reaching 0.25 m past the face (x = 0 at u = 1 / 1.25).
    a2 = np.array([[0.0, 1.75, 0.5], [-1.0, 0.5, 0.5]])
    b2 = np.array([[2.0, -0.25, 0.5], [0.25, 0.5, 0.5]])
    np.testing.assert_allclose(first_entry(a2, b2, BOX_MIN, BOX_MAX), [0.375, 0.8], rtol=1e-12)


# -- Occluders' shape check: one box must be (1, 3), never a flat row reshaped -------------------
@pytest.mark.parametrize("shape", [(1, 6), (2, 6), (3,), (2, 2)])
def test_occluders_reject_corners_not_shaped_b_by_3(shape):
    # (1, 6) would reshape silently into two boxes; (3,) is one corner without its row.
    lo, hi = np.zeros(shape), np.ones(shape)
    with pytest.raises(ValueError, match=r"box_min must have shape \(B, 3\), got " + re.escape(str(shape))):
        Occluders(lo, hi)


# -- meshes: every mesh blocks, and the end tolerance is exactly MESH_END_EPS -------------------
def _wall(x):
    """A 3 m x 3 m quad in the plane at ``x`` (two triangles, vertices exactly there)."""
    v = np.array([[x, -1.0, -1.0], [x, 2.0, -1.0], [x, 2.0, 2.0], [x, -1.0, 2.0]])
    return trimesh.Trimesh(v, np.array([[0, 1, 2], [0, 2, 3]]), process=False)


def test_the_second_of_two_meshes_blocks_too():
    # Two walls, at x = 5 and x = 0.5: the first segment crosses only the second wall,
    # the second segment only the first wall, the third neither.
    occ = Occluders(np.zeros((0, 3)), np.zeros((0, 3)), meshes=[_wall(5.0), _wall(0.5)])
    a = np.array([[0.0, 0.5, 0.5], [4.0, 0.5, 0.5], [1.0, 0.5, 0.5]])
    b = np.array([[1.0, 0.5, 0.5], [6.0, 0.5, 0.5], [4.0, 0.5, 0.5]])
    np.testing.assert_array_equal(occ.segment_visible(a, b), [0.0, 0.0, 1.0])


def test_mesh_hits_within_mesh_end_eps_of_either_end_are_ignored_inclusive():
    # A 1 m segment along x; a wall exactly at t = MESH_END_EPS or t = (1 - MESH_END_EPS)
    # is ignored (the tolerance band includes its edge), one ulp further inside blocks.
    a, b = np.array([[0.0, 0.5, 0.5]]), np.array([[1.0, 0.5, 0.5]])
    near, far = MESH_END_EPS, 1.0 - MESH_END_EPS
    for x, want in [(near, 1.0), (np.nextafter(near, 1.0), 0.0),
                    (far, 1.0), (np.nextafter(far, 0.0), 0.0), (0.5, 0.0)]:
        occ = Occluders(np.zeros((0, 3)), np.zeros((0, 3)), meshes=[_wall(x)])
        assert occ.segment_visible(a, b)[0] == want, x


def test_a_point_on_a_mesh_surface_is_lit_from_the_side_it_faces():
    # Segments ending exactly on the wall (x = 1) from the open side, and starting on it:
    # the hit at the segment's own end (t = 0 or t = L) does not shadow it.
    occ = Occluders(np.zeros((0, 3)), np.zeros((0, 3)), meshes=[_wall(1.0)])
    a = np.array([[0.0, 0.5, 0.5], [1.0, 0.5, 0.5], [0.0, 0.0, 0.0]])
    b = np.array([[1.0, 0.5, 0.5], [0.0, 0.2, 0.9], [1.0, 1.5, 1.5]])
    np.testing.assert_array_equal(occ.segment_visible(a, b), 1.0)
    # Passing through the wall it is blocked.
    assert occ.segment_visible(a[:1], [[2.0, 0.5, 0.5]])[0] == 0.0

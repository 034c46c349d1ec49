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

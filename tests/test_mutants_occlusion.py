"""Behaviour that surviving mutants of tools/mutation.py showed to be untested (occlusion).

lit_exposure skips a light only when its range ball misses the points' bounding box
(the distance falloff is exactly 0 at the range). A short-range light close to the points
must therefore still be evaluated: the skip test's per-axis gap is clamped at 0, not at
any positive length (engine/occlusion.py:413).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import trimesh

from umbra.engine.cone import Spotlight, exposure
from umbra.engine.occlusion import MESH_END_EPS, Occluders, first_entry, lit_exposure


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

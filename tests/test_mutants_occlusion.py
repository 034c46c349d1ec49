"""Behaviour that surviving mutants of tools/mutation.py showed to be untested (occlusion).

lit_exposure skips a light only when its range ball misses the points' bounding box
(the distance falloff is exactly 0 at the range). A short-range light close to the points
must therefore still be evaluated: the skip test's per-axis gap is clamped at 0, not at
any positive length (engine/occlusion.py:413).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from engine.cone import Spotlight, exposure
from engine.occlusion import Occluders, first_entry, lit_exposure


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


# -- the exact slab test's ends (engine.broadphase.slab_enter, called by first_entry on every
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

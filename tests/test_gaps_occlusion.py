"""Both ends of an occlusion segment: no blind zone near either end (issue 11, point 3).

A box whose interior the open segment enters blocks it however close that is to the
start or to the end of the segment: 1e-9 m to 1e-3 m from either end, on a short lamp
ray and on a long one, through ``Occluders.segment_visible`` and through the game's
``lit_exposure`` (lamp -> point, in both directions the code may orient the segment).
The far end is checked exactly like the near one, since a tolerance there is the
mirror-image bug (a lamp mounted just behind a thin wall lighting through it).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from umbra.engine.cone import Spotlight, exposure
from umbra.engine.occlusion import Occluders, lit_exposure

GAPS = (1e-9, 1e-7, 1e-5, 1e-3)      # metres from the segment end to the box
LENGTHS = (0.5, 10.0, 300.0)         # segment lengths (m)
THICK = (1e-6, 1e-2, 0.5)            # box thickness along the segment (m): a tolerance
                                     # of any size hides the thin ones


def slab(x0, x1):
    """A box spanning x0..x1 across the x axis (the segments run along it)."""
    return Occluders([[x0, -1.0, -1.0]], [[x1, 1.0, 1.0]])


@pytest.mark.parametrize("length", LENGTHS)
@pytest.mark.parametrize("gap", GAPS)
@pytest.mark.parametrize("thick", THICK)
def test_box_next_to_either_end_blocks(length, gap, thick):
    a = np.array([[0.0, 0.0, 0.0]])
    b = np.array([[length, 0.0, 0.0]])
    near_start = slab(gap, gap + thick)
    near_end = slab(length - gap - thick, length - gap)
    for occ in (near_start, near_end):
        assert occ.segment_visible(a, b).tolist() == [False]
        assert occ.segment_visible(b, a).tolist() == [False]   # the same pair, reversed


@pytest.mark.parametrize("gap", GAPS)
def test_box_just_past_either_end_does_not_block(gap):
    """The other side of the end: a box beginning ``gap`` beyond the end is not on the path."""
    a = np.array([[0.0, 0.0, 0.0]])
    b = np.array([[10.0, 0.0, 0.0]])
    for occ in (slab(-gap - 0.5, -gap), slab(10.0 + gap, 10.5 + gap)):
        assert occ.segment_visible(a, b).tolist() == [True]
        assert occ.segment_visible(b, a).tolist() == [True]


def test_end_inside_a_box_is_blocked_at_both_ends():
    # An end 1e-9 m inside the box's interior: blocked, whichever end it is.
    occ = slab(4.0, 6.0)
    for inside in (4.0 + 1e-9, 6.0 - 1e-9, 5.0):
        for far in ([-3.0, 0.0, 0.0], [9.0, 0.0, 0.0]):
            p = [[inside, 0.0, 0.0]]
            assert occ.segment_visible(p, [far]).tolist() == [False]
            assert occ.segment_visible([far], p).tolist() == [False]


@pytest.mark.parametrize("gap", GAPS)
def test_lamp_behind_a_thin_wall_lights_nothing_past_it(gap):
    """lit_exposure, both ends: a 10 um or 1 cm wall ``gap`` from the lamp, or ``gap`` from the point."""
    lamp = Spotlight(position=[0.0, 0.0, 0.0], direction=[1.0, 0.0, 0.0],
                     outer_angle=math.radians(40), inner_angle=math.radians(30),
                     range=20.0, intensity=10.0)
    pts = np.array([[6.0, 0.0, 0.0], [6.0, 0.3, 0.2]])
    bare = exposure(lamp, pts)
    assert (bare > 0).all()
    for t in (1e-5, 0.01):
        for wall in (slab(gap, gap + t), slab(6.0 - gap - t, 6.0 - gap)):
            np.testing.assert_array_equal(lit_exposure(wall, [lamp], pts), [0.0, 0.0])
    # A wall just behind the lamp or just behind the points changes nothing.
    for wall in (slab(-gap - 0.01, -gap), slab(6.0 + gap, 6.01 + gap)):
        np.testing.assert_allclose(lit_exposure(wall, [lamp], pts), bare, rtol=1e-15)

"""Occlusion is exact at both ends of a segment, against a rational slab reference.

:func:`umbra.engine.occlusion.boxes_block` has no tolerance near either end: boxes placed
1e-9 m to 1e-3 m from an end (just short of it, just past it, containing it) get the
answer of an exact rational slab test on the very same float inputs. A point on a box
face is lit only from the side the face looks to; a lamp (apex) inside a box lights
nothing outside it. A carried lamp is pulled back so that no wall, however thin, has
the guard on one side and its lamp on the other.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from umbra.engine.cone import Spotlight
from umbra.engine.occlusion import Occluders, first_entry, lit_exposure
from umbra.game.level.model import GuardLight
from umbra.game.world.lights import guard_spotlight, held_lamp_positions
import math
from umbra.engine.cone import exposure


def exact_blocked(a, b, lo, hi) -> bool:
    """The slab test in exact rationals on the float inputs: does the open segment a -> b
    meet the open box (lo, hi)?"""
    u0, u1 = Fraction(0), Fraction(1)
    for k in range(3):
        ak, bk = Fraction(float(a[k])), Fraction(float(b[k]))
        lk, hk = Fraction(float(lo[k])), Fraction(float(hi[k]))
        d = bk - ak
        if d == 0:
            if not lk < ak < hk:
                return False
            continue
        v0, v1 = (lk - ak) / d, (hk - ak) / d
        u0, u1 = max(u0, min(v0, v1)), min(u1, max(v0, v1))
    return u0 < u1


coord = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False)
gap = st.floats(1e-9, 1e-3)
size = st.floats(1e-3, 3.0)


@st.composite
def segment_and_box_near_an_end(draw):
    a = np.array([draw(coord) for _ in range(3)])
    b = np.array([draw(coord) for _ in range(3)])
    if np.linalg.norm(b - a) < 1e-2:
        b = a + np.array([1.0, 0.5, -0.25])
    end = a if draw(st.booleans()) else b
    # Each axis: the box starts or stops `gap` from the end's coordinate (on either
    # side), or spans it; so the end is just inside, just outside, or on the far side.
    lo, hi = np.empty(3), np.empty(3)
    for k in range(3):
        g, s = draw(gap), draw(size)
        kind = draw(st.sampled_from(["above", "below", "span"]))
        if kind == "above":
            lo[k], hi[k] = end[k] + g, end[k] + g + s
        elif kind == "below":
            lo[k], hi[k] = end[k] - g - s, end[k] - g
        else:
            lo[k], hi[k] = end[k] - draw(gap), end[k] + draw(gap)
    return a, b, lo, hi


@settings(max_examples=300, deadline=None)
@given(segment_and_box_near_an_end())
def test_box_near_an_end_matches_the_exact_slab_test(case):
    a, b, lo, hi = case
    occ = Occluders(lo[None], hi[None])
    got = occ.segment_visible(a[None], b[None])[0] == 0.0
    assert got == exact_blocked(a, b, lo, hi)
    # Both directions give the same answer; so does the per-call (dynamic) box path.
    assert (occ.segment_visible(b[None], a[None])[0] == 0.0) == got
    empty = Occluders(np.zeros((0, 3)), np.zeros((0, 3)))
    assert (empty.segment_visible(a[None], b[None], lo[None], hi[None])[0] == 0.0) == got


@settings(max_examples=200, deadline=None)
@given(st.floats(1e-9, 1e-3), st.floats(0.5, 8.0), st.floats(-1.0, 1.0), st.floats(0.2, 2.5))
def test_apex_inside_a_box_lights_nothing_outside(depth, dist, side, height):
    # A lamp `depth` inside the +x face of a wall lights no point in front of that face.
    lo, hi = np.array([0.0, 0.0, -5.0]), np.array([0.3, 3.0, 5.0])
    light = Spotlight(position=(0.3 - depth, height, 0.0), direction=(1.0, 0.0, 0.0),
                      outer_angle=np.radians(80), inner_angle=np.radians(60), range=20.0,
                      intensity=10.0)
    pts = np.array([[0.3 + dist, y, side * dist] for y in (0.0, 0.9, 1.6)])
    occ = Occluders(lo[None], hi[None])
    assert lit_exposure(occ, [light], pts).tolist() == [0.0, 0.0, 0.0]
    for p in pts:
        assert exact_blocked(p, light.position, lo, hi)


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 1.0), st.floats(0.2, 2.8), st.floats(0.3, 6.0), st.floats(-4.0, 4.0),
       st.sampled_from([1e-9, 1e-6, 1e-3, 0.0]))
def test_point_on_a_face_is_lit_only_from_its_side(u, y, dist, z, off):
    lo, hi = np.array([0.0, 0.0, -5.0]), np.array([1.0, 3.0, 5.0])
    occ = Occluders(lo[None], hi[None])
    on_face = np.array([[1.0, y, np.clip(z, -4.9, 4.9)]])      # on the +x face
    front = np.array([1.0 + dist, y + u, z])                   # the side the face looks to
    back = np.array([-dist, y + u, z])                         # beyond the box
    assert occ.segment_visible(on_face, front)[0] == 1.0
    assert occ.segment_visible(on_face, back)[0] == 0.0
    # Nudged off the face by `off` into the box: blocked from the front too.
    if off:
        inside = on_face - np.array([[off, 0.0, 0.0]])
        assert occ.segment_visible(inside, front)[0] == 0.0


def test_first_entry_is_the_slab_entry():
    lo, hi = np.array([[2.0, 0.0, -1.0]]), np.array([[2.01, 3.0, 1.0]])
    u = first_entry([[0.0, 1.0, 0.0], [0.0, 1.0, 3.0], [2.005, 1.0, 0.0]],
                    [[4.0, 1.0, 0.0], [4.0, 1.0, 3.0], [4.0, 1.0, 0.0]], lo, hi)
    assert u[0] == 0.5 and np.isinf(u[1]) and u[2] == 0.0


LAMP = GuardLight(outer_angle=np.radians(22), inner_angle=np.radians(14), range=9.0,
                  intensity=18.0, color=np.ones(3), height=1.4, pitch=np.radians(25),
                  sweep_angle=0.0, sweep_period=0.0)


@settings(max_examples=300, deadline=None)
@given(thick=st.floats(0.01, 0.5), clear=st.floats(0.3, 1.2), heading=st.floats(-np.pi, np.pi),
       yaw=st.floats(-0.6, 0.6), z=st.floats(-3.0, 3.0), height=st.floats(0.5, 1.65),
       pitch=st.floats(-20.0, 60.0), behind=st.floats(0.0, 3.0), bz=st.floats(-4.0, 4.0),
       by=st.floats(0.0, 2.5))
# Found by a random-profile run: a guard HAND_REACH (0.45 m) from the wall facing it holds
# its lamp exactly on the wall's face (x = 0.0). The arm touches the face without entering
# the box, so the lamp is not pulled back; on the face it is still on the guard's side.
@example(thick=0.01, clear=0.45, heading=0.0, yaw=0.0, z=0.0, height=1.4, pitch=0.0,
         behind=0.0, bz=0.0, by=1.0)
def test_carried_lamp_never_lights_behind_a_wall(thick, clear, heading, yaw, z, height, pitch,
                                                   behind, bz, by):
    # A wall x in [0, thick] (1 cm and up), the guard `clear` m in front of it (patrols
    # keep 0.3 m from boxes), facing any way; behind the wall the light is ambient.
    lo, hi = np.array([[0.0, 0.0, -50.0]]), np.array([[thick, 3.0, 50.0]])
    light = GuardLight(**{**LAMP.__dict__, "height": height, "pitch": np.radians(pitch)})
    spot = guard_spotlight(light, (-clear, z), heading, yaw, solids=(lo, hi), eye_height=1.7)
    assert spot.position[0] <= 0.0      # the lamp stays on the guard's side (or on the face)
    p = np.array([[thick + behind, by, bz], [thick, by, bz]])   # behind it / on its far face
    assert lit_exposure(Occluders(lo, hi), [spot], p).tolist() == [0.0, 0.0]


def test_a_lamp_on_a_wall_face_lights_its_own_side_only():
    """A lamp exactly on a wall's face (the carried lamp's case above, x = 0.0) lights the
    side the face looks to and nothing behind the wall, as a point on a face is seen."""
    lo, hi = np.array([[0.0, 0.0, -50.0]]), np.array([[0.01, 3.0, 50.0]])
    occ = Occluders(lo, hi)
    for direction, lit_x, dark_x in (((-1.0, 0.0, 0.0), -1.0, 0.51), ((1.0, 0.0, 0.0), None, 0.51)):
        spot = Spotlight(position=(0.0, 1.0, 0.0), direction=direction,
                         outer_angle=math.radians(60), inner_angle=math.radians(40),
                         range=9.0, intensity=10.0)
        e = lit_exposure(occ, [spot], [[lit_x if lit_x is not None else -1.0, 1.0, 0.0],
                                       [dark_x, 1.0, 0.0], [0.01, 1.0, 0.0]])
        if lit_x is not None:               # facing away from the wall: its side is lit
            assert e[0] == pytest.approx(exposure(spot, [[-1.0, 1.0, 0.0]])[0], rel=1e-12)
            assert e[0] > 1.0
        else:                               # facing into the wall: its cone is behind it
            assert e[0] == 0.0
        assert e[1] == 0.0 and e[2] == 0.0  # behind the wall and on its far face: dark


def test_a_lamp_is_only_moved_when_its_arm_crosses_a_box():
    eyes = np.array([[0.0, 1.7, 0.0], [0.0, 1.7, 0.0]])
    lamps = np.array([[0.45, 1.4, 0.0], [-0.45, 1.4, 0.0]])
    solids = (np.array([[0.3, 0.0, -1.0]]), np.array([[0.31, 3.0, 1.0]]))
    out = held_lamp_positions(eyes, lamps, solids)
    np.testing.assert_array_equal(out[1], lamps[1])          # arm free: untouched
    hit = eyes[0] + (lamps[0] - eyes[0]) * (0.3 / 0.45)      # where the arm meets the face
    assert np.linalg.norm(hit - out[0]) == pytest.approx(0.02)   # 2 cm back along the arm
    assert out[0][0] < 0.3


# --------------------------------------------------------------------------------------
# Moved from test_gaps_occlusion.py, whose docstring said: Both ends of an occlusion
# segment: no blind zone near either end (issue 11, point 3). A box whose interior the
# open segment enters blocks it however close that is to the start or to the end of the
# segment: 1e-9 m to 1e-3 m from either end, on a short lamp ray and on a long one,
# through ``Occluders.segment_visible`` and through the game's ``lit_exposure`` (lamp ->
# point, in both directions the code may orient the segment). The far end is checked
# exactly like the near one, since a tolerance there is the mirror-image bug (a lamp
# mounted just behind a thin wall lighting through it).
# --------------------------------------------------------------------------------------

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

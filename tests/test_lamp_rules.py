"""The lamp rules (umbra.game.world.lamps): use, noticing a dark lamp, relighting."""

from __future__ import annotations

import numpy as np
import pytest
from test_game_support import SWITCH_LAMP as LAMP
from test_game_support import box_toml, guard_toml, toml_level

from umbra.game.world import Arena
from umbra.game.world.bodies import guard_bodies
from umbra.game.world.lamps import (
    BLOCKED,
    NO_LAMP,
    RELIGHT,
    WAIT,
    WALK,
    claimable,
    notice,
    relight_path_end,
    use_switches,
)
from umbra.game.world.switches import witness_points

@pytest.fixture(scope="module")
def arena(tmp_path_factory):
    # SWITCH_LAMP over the middle of the room, its switch on the west side; a guard at
    # the east end looks west along the room.
    tmp = tmp_path_factory.mktemp("lamp_rules")
    body = LAMP + guard_toml([(16.0, 5.0), (15.0, 5.0)], speed=0.01)
    return Arena.from_level(toml_level(tmp, body, start=(1.0, 1.0)))


def _use(arena, on=True, pos=(4.5, 5.0), use=True, held=False, busy=0.0, playing=True):
    level = arena.level
    return use_switches(level, np.array([[on]]), np.array([[False]]), np.array([pos], float),
                        np.array([use]), np.array([held]), np.array([busy]), 1 / 60,
                        np.array([playing]))


def test_a_press_in_reach_toggles_the_lamp_freezes_and_makes_noise(arena):
    on, abandoned, busy, switched, frozen = _use(arena)
    assert on.tolist() == [[False]] and switched.tolist() == [True] and frozen.tolist() == [True]
    assert busy.tolist() == [arena.tuning.use_seconds - 1 / 60]
    on, *_ = _use(arena, on=False)
    assert on.tolist() == [[True]]


@pytest.mark.parametrize("case", ["held", "out of reach", "busy", "not playing", "no use"])
def test_no_toggle_without_a_fresh_press_in_reach(arena, case):
    kw = {"held": dict(held=True), "out of reach": dict(pos=(6.0, 5.0)),
          "busy": dict(busy=0.2), "not playing": dict(playing=False),
          "no use": dict(use=False)}[case]
    on, _, busy, switched, frozen = _use(arena, **kw)
    assert on.tolist() == [[True]] and switched.tolist() == [False]
    assert frozen.tolist() == [case == "busy"]
    assert busy.tolist() == ([0.2 - 1 / 60] if case == "busy" else [0.0])


def test_the_player_stands_for_use_seconds(arena):
    frames = 0
    on, ab, busy, switched, frozen = _use(arena)
    while frozen[0]:     # counts the press step and every one after it the player stands
        frames += 1
        on, ab, busy, switched, frozen = use_switches(
            arena.level, on, ab, np.array([[4.5, 5.0]]), np.array([True]), np.array([True]),
            busy, 1 / 60, np.array([True]))
    assert frames == round(arena.tuning.use_seconds * 60)
    assert on.tolist() == [[False]]     # held all along: toggled once


def test_a_worked_lamp_is_no_longer_given_up_on(arena):
    _, abandoned, *_ = use_switches(arena.level, np.array([[False]]), np.array([[True]]),
                                    np.array([[4.5, 5.0]]), np.array([True]),
                                    np.array([False]), np.array([0.0]), 1 / 60,
                                    np.array([True]))
    assert abandoned.tolist() == [[False]]


def test_only_dark_unclaimed_lamps_lit_at_the_start_are_claimable(arena, tmp_path):
    lv = arena.level
    # A lamp dark from the start (on = false) is never claimable: guards relight only
    # what the level lit (a semantic mutation run found this case untested).
    dark = toml_level(tmp_path, LAMP + "on = false\n", start=(1.0, 1.0))
    assert dark.lamps_on_at_start.tolist() == [False]
    assert claimable(dark, np.array([False]), np.array([NO_LAMP]), np.array([False])).tolist() == [False]
    assert claimable(lv, np.array([False]), np.array([NO_LAMP]), np.array([False])).tolist() == [True]
    assert claimable(lv, np.array([True]), np.array([NO_LAMP]), np.array([False])).tolist() == [False]
    assert claimable(lv, np.array([False]), np.array([0]), np.array([False])).tolist() == [False]
    assert claimable(lv, np.array([False]), np.array([NO_LAMP]), np.array([True])).tolist() == [False]


def test_a_dark_lamp_without_a_switch_is_not_claimable(tmp_path):
    # Only a state made by hand has it dark (no switch works it); a guard coming for it
    # would have no switch to walk to (its target was NaN).
    plain = toml_level(tmp_path, LAMP.replace("switch = [4.0, 5.0]\n", ""), start=(1.0, 1.0))
    assert plain.lamps[0].switch is None and plain.lamps_on_at_start.tolist() == [True]
    assert claimable(plain, np.array([False]), np.array([NO_LAMP]), np.array([False])).tolist() == [False]
    # ... and one with a switch beside it is, in the same arrays of a batch.
    both = toml_level(tmp_path, LAMP + LAMP.replace("switch = [4.0, 5.0]\n", "").replace(
        'name = "lamp"', 'name = "plain"').replace("10.0, 2.9", "15.0, 2.9"), start=(1.0, 1.0))
    got = claimable(both, np.array([[False, False]]), np.array([[NO_LAMP]]),
                    np.array([[False, False]]))
    assert got.tolist() == [[True, False]]


def _notice(arena, heading, calm=True, box=None):
    pos = np.array([[16.0, 5.0]])
    eyes = np.array([[16.0, arena.tuning.guard_eye_height, 5.0]])
    apex = eyes.copy()
    axis = np.array([[np.cos(heading), -0.3, np.sin(heading)]])
    cos_view = np.array([np.cos(np.radians(22 + arena.tuning.peripheral_margin))])
    occ = arena.occluders if box is None else box
    return notice(occ, witness_points(arena.level), np.array([True]), np.array([calm]),
                  apex, axis, cos_view, eyes, guard_bodies(pos), arena.tuning.view_distance)


def test_a_guard_facing_the_dark_lamp_claims_it_and_one_facing_away_does_not(arena):
    assert _notice(arena, np.pi).tolist() == [0]
    assert _notice(arena, 0.0).tolist() == [NO_LAMP]
    assert _notice(arena, np.pi, calm=False).tolist() == [NO_LAMP]


def test_a_wall_between_the_guard_and_the_lamp_hides_it(tmp_path):
    body = LAMP + box_toml("wall", (13.0, 0.0, 2.0), (13.4, 3.0, 8.0)) + \
        guard_toml([(16.0, 5.0), (15.0, 5.0)], speed=0.01)
    a = Arena.from_level(toml_level(tmp_path, body, start=(1.0, 1.0)))
    assert _notice(a, np.pi, box=a.occluders).tolist() == [NO_LAMP]


def test_relight_path_end_waits_then_relights_at_the_switch(arena):
    assert relight_path_end(arena, 0, (4.6, 5.0), True, False) == (WAIT, None)
    assert relight_path_end(arena, 0, (4.6, 5.0), False, True) == (RELIGHT, None)
    kind, path = relight_path_end(arena, 0, (12.0, 5.0), False, False)
    assert kind == WALK and np.allclose(path[-1], [4.0, 5.0])


def test_relight_path_end_is_blocked_where_no_path_leads(tmp_path):
    # the guard's half of the room is walled off from the switch's
    body = LAMP + box_toml("wall", (8.0, 0.0, -1.0), (8.4, 3.0, 11.0)) + \
        guard_toml([(16.0, 5.0), (15.0, 5.0)], speed=0.01)
    a = Arena.from_level(toml_level(tmp_path, body, start=(1.0, 1.0),
                                    exit_=((2.0, 8.5), (3.0, 9.5))))
    assert relight_path_end(a, 0, (12.0, 5.0), False, False) == (BLOCKED, None)


def test_in_view_is_the_view_cone_and_the_view_distance_by_value():
    """A point is in a guard's view when the angle between its light's axis (any length)
    and apex -> point is within the view cone's half-angle, and the point is within
    view_distance of the guard's eye: random points against that computed directly
    (points within 1e-9 of either edge left out). A mutation run found in_view's
    distances and the axis's normalisation untested by value."""
    from umbra.game.world.lamps import in_view

    rng = np.random.default_rng(3)
    apex = np.array([[0.0, 1.4, 0.0], [5.0, 1.0, 2.0]])
    axis = np.array([[2.0, -0.5, 1.0], [-0.3, -0.2, 0.9]])     # not of unit length
    eyes = apex + [[0.1, 0.3, 0.0], [0.0, 0.4, -0.1]]
    cos_view = np.cos(np.radians([30.0, 45.0]))
    view = 6.0
    pts = rng.uniform([-4.0, 0.0, -4.0], [9.0, 3.0, 9.0], (600, 3))
    got = in_view(apex, axis, cos_view, eyes, pts, view)
    v = pts[None] - apex[:, None]
    u = axis / np.linalg.norm(axis, axis=1)[:, None]
    cos_a = np.einsum("gpk,gk->gp", v, u) / np.linalg.norm(v, axis=-1)
    d_eye = np.linalg.norm(pts[None] - eyes[:, None], axis=-1)
    want = (cos_a >= cos_view[:, None]) & (d_eye <= view)
    clear = (np.abs(cos_a - cos_view[:, None]) > 1e-9) & (np.abs(d_eye - view) > 1e-9)
    assert got.shape == (2, 600) and got.dtype == bool
    np.testing.assert_array_equal(got[clear], want[clear])
    # Not vacuous: each guard sees some points, and misses some inside the cone only by
    # distance and some near enough only by angle.
    assert want.sum(axis=1).min() > 10
    assert ((cos_a >= cos_view[:, None]) & ~(d_eye <= view)).any(axis=1).all()
    assert (~(cos_a >= cos_view[:, None]) & (d_eye <= view)).any(axis=1).all()

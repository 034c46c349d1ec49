"""The scripted planners (umbra.game.agents.planner) pinned by value: how long a decision
lasts, the shape of a plan's inputs, and the search over lamp states.

A semantic mutation run of planner.py found these untested: a plan whose moves lasted
the look-ahead's 90 steps instead of ``decide``'s 10, a capture plan whose inputs were
reshaped to five rows of T, and the lamp-state search, which no test in planner.py's
list reached, nor the plain search that gets the whole budget when no switch helps.
"""

from __future__ import annotations

import numpy as np
from test_game_support import box_toml, guard_toml, toml_level

from umbra.game.agents import planner
from umbra.game.agents.planner import DECIDE, LOOKAHEAD, plan_capture, plan_escape
from umbra.game.sim import load_arena
from umbra.game.world import new_world, step
from umbra.game.world.player import INPUT_COLUMNS, Inputs
from umbra.paths import level_dir

# One guard far in the south-east corner, nearly still: nothing is in the player's way.
QUIET = guard_toml([(18.0, 1.0), (19.0, 1.0)], speed=0.01)


def test_an_unhindered_plan_decides_every_ten_steps(tmp_path):
    """docs/gameplay.md: plan_escape(..., lookahead=90, decide=10) takes each move for
    ``decide`` steps; with nothing in the way every decision is one advance, so a plan
    of T steps made about T / 10 decisions."""
    assert (LOOKAHEAD, DECIDE) == (90, 10)
    plan = plan_escape(toml_level(tmp_path, QUIET, start=(1.0, 1.0)))
    T = len(plan.inputs)
    assert plan.won and plan.replay().status == "escaped" and T > 500
    assert T // DECIDE <= plan.expansions <= T // DECIDE + 2


def test_a_capture_plan_has_one_input_row_per_step(tmp_path):
    """plan_capture's inputs are (T, 5) rows, one per step, that replay to the capture."""
    plan = plan_capture(toml_level(tmp_path, QUIET, start=(1.0, 1.0)))
    assert plan.status == "caught"
    assert plan.inputs.shape == (plan.steps_simulated, INPUT_COLUMNS) == (plan.world.frame, 5)
    w = plan.replay()
    assert w.status == "caught" and w.frame == plan.world.frame
    np.testing.assert_array_equal(w.player_pos, plan.world.player_pos)


def test_the_planner_puts_out_the_lamp_the_plain_search_cannot_pass():
    """On decoy the plain search finds no way past the hall lamp: the plan goes to its
    switch, presses use once, puts the lamp out and escapes (a guard may relight it
    behind the player)."""
    arena = load_arena(level_dir() / "decoy.toml")
    plan = plan_escape(arena)
    assert plan.won and plan.switched == ("hall-lamp",)
    assert (plan.inputs[:, 4] > 0.5).sum() == 1
    k = [lamp.name for lamp in arena.level.lamps].index("hall-lamp")
    w, dark = new_world(arena, seed=plan.seed), 0
    for row in plan.inputs:
        w = step(w, row)
        dark += not w.lamps_on[k]
    assert w.status == "escaped" and w.frame == plan.world.frame and dark > 0
    # Without the lamp-state search the same budget finds no way out.
    assert not plan_escape(arena, switches=False, max_expansions=300).won


# A lamp in the north-west corner, off the way out, its switch watched by a guard standing
# 1.5 m from it and facing it.
WATCHED_SWITCH = """
[[lamp]]
name = "corner"
position = [3.0, 2.9, 8.5]
direction = [0.0, -1.0, 0.0]
outer_angle = 40.0
range = 4.0
intensity = 10.0
switch = [2.0, 8.0]
""" + guard_toml([(2.0, 9.5), (2.0, 9.499)], speed=0.0001, name="watch")


def test_when_no_switch_helps_the_plain_search_gets_the_whole_budget(tmp_path, monkeypatch):
    """On a level with switches the plain search first gets SWITCH_AFTER decisions (here
    1, so that it fails); when no switch leads out (this one is watched) the plain search
    runs again with the whole ``max_expansions``, and escapes without a switch."""
    level = toml_level(tmp_path, WATCHED_SWITCH + QUIET, start=(1.0, 1.0))
    plain = plan_escape(level, max_expansions=200, switches=False)
    assert plain.won and plain.expansions == 105
    monkeypatch.setattr(planner, "SWITCH_AFTER", 1)
    plan = plan_escape(level, max_expansions=200)
    assert plan.won and plan.switched == ()
    np.testing.assert_array_equal(plan.inputs, plain.inputs)
    assert plan.expansions > 1 + plain.expansions       # the quick try and the switch leg too


def test_towards_stands_closer_than_a_micrometre_and_slows_within_ten_centimetres():
    """planner.towards is no movement for a goal closer than 1e-6 m; from exactly 1e-6 m
    on, a move towards it scaled by the distance over 0.1 m, at full speed from 0.1 m.
    (An operator mutation run found the standing threshold's edge untested: ``n < 1e-6``
    could become ``n <= 1e-6``.)"""
    towards = planner.towards
    assert towards([0.0, 0.0], [0.5e-6, 0.0], sneak=True) == Inputs(sneak=True)
    at = towards([0.0, 0.0], [1e-6, 0.0])
    assert (at.move_x, at.move_z, at.sneak) == (1e-6 / 0.1, 0.0, False)
    half = towards([2.0, 3.0], [2.0, 3.05])
    assert half.move_x == 0.0 and abs(half.move_z - 0.5) < 1e-12
    far = towards([2.0, 3.0], [-1.0, 7.0])
    assert (far.move_x, far.move_z) == (-0.6, 0.8)


def test_backing_off_from_the_second_waypoint_keeps_it_until_the_first_is_reached():
    """A PathFollower heading for waypoint 1 (k = 1) and standing on it backs off towards
    waypoint 0 without giving waypoint 1 up, so the next advance walks on to waypoint 2,
    not back to 0; only once waypoint 0 is within reach does a back-off head for it
    (k = 0). (An operator mutation run found the back-off's lower bound untested: with
    ``max(k - 1, 1)`` the follower dropped waypoint 1 on reaching it.)"""
    from types import SimpleNamespace

    pf = planner.PathFollower([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], reach=0.1)
    pf.k = 1
    on_wp1 = SimpleNamespace(player_pos=np.array([1.0, 0.0]))
    back = pf.inputs(on_wp1, -1, False)
    assert (back.move_x, back.move_z, pf.k) == (-1.0, 0.0, 1)
    ahead = pf.inputs(on_wp1, +1, False)
    assert (ahead.move_x, ahead.move_z, pf.k) == (1.0, 0.0, 2)
    pf.k = 1
    near_wp0 = SimpleNamespace(player_pos=np.array([0.05, 0.0]))
    back = pf.inputs(near_wp0, -1, False)
    assert pf.k == 0 and back.move_x == -0.5 and back.move_z == 0.0


def test_a_capture_plan_walks_the_grid_path_around_a_wall(tmp_path):
    """plan_capture follows the grid path to the nearest guard: with a wall across the
    straight line from the start to a guard standing behind it, the player goes round
    the wall and is caught; walking straight at the guard would press into the wall
    (x < 9) until the plan gives up. (An operator mutation run found the path-following
    branch untested: ``not len(path)`` could become ``len(path)``, the straight walk.)"""
    body = box_toml("wall", (9.0, 0.0, 1.5), (10.0, 2.5, 8.5)) + guard_toml(
        [(16.0, 5.0), (16.5, 5.0)], speed=0.01)
    plan = plan_capture(toml_level(tmp_path, body, start=(2.0, 5.0)), max_steps=60 * 40)
    assert plan.status == "caught", plan.world.summary()
    assert plan.world.player_pos[0] > 10.0

"""Mouse gestures of the editor on the document, without a window: pick, move with grid
snap or free, resize by a corner, add a box by dragging, patrol points (append, move,
remove handle, reorder), lamp handles; every gesture one undo step."""

from __future__ import annotations

import math

import numpy as np
import pytest

from umbra.game.view.editor import scene
from umbra.game.view.editor.document import LevelDocument
from umbra.game.view.editor.tools import Pick, Tools
from umbra.paths import level_dir

TOL = 0.2


@pytest.fixture
def tools():
    return Tools(LevelDocument.open(level_dir() / "tutorial.toml"))


def _drag(t, a, b, free=False, steps=3):
    t.press(a, TOL, free)
    for s in np.linspace(0, 1, steps + 1)[1:]:
        t.motion(np.asarray(a) + s * (np.asarray(b) - np.asarray(a)), TOL, free)
    t.release(b, TOL, free)


def test_dragging_a_box_moves_it_by_a_grid_snapped_step_as_one_undo_step(tools):
    d = tools.doc
    _drag(tools, (3.7, 4.7), (4.83, 5.12))           # crate-a, by (1.13, 0.42) -> (1.25, 0.5)
    assert tools.selection == Pick("box", 5)
    assert d.get("box", 5, "min") == [4.25, 0.0, 4.5] and d.get("box", 5, "max") == [5.75, 1.2, 6.0]
    assert len(d.undo_stack) == 1 and d.undo_stack[0][0] == "move box[5]"
    d.undo()
    assert d.get("box", 5, "min") == [3.0, 0.0, 4.0]


def test_free_placement_does_not_snap(tools):
    _drag(tools, (3.7, 4.7), (4.83, 5.12), free=True)
    assert tools.doc.get("box", 5, "min") == [4.13, 0.0, 4.42]


def test_the_picked_box_is_the_smallest_under_the_mouse_and_a_corner_resizes_it(tools):
    d = tools.doc
    tools.press((3.2, 4.2), TOL)
    tools.release((3.2, 4.2), TOL)
    assert tools.selection == Pick("box", 5)
    _drag(tools, (4.5, 5.5), (5.1, 6.4))               # the max corner
    assert d.get("box", 5, "min") == [3.0, 0.0, 4.0] and d.get("box", 5, "max") == [5.0, 1.2, 6.5]
    _drag(tools, (3.0, 4.0), (6.0, 7.0))               # min corner dragged past max: flips
    assert d.get("box", 5, "min") == [5.0, 0.0, 6.5] and d.get("box", 5, "max") == [6.0, 1.2, 7.0]


def test_dragging_on_empty_floor_adds_a_box_and_a_click_deselects(tools):
    d = tools.doc
    n = d.count("box")
    _drag(tools, (5.1, 1.1), (6.4, 2.6))
    assert d.count("box") == n + 1 and tools.selection == Pick("box", n)
    assert d.get("box", n, "min") == [5.0, 0.0, 1.0] and d.get("box", n, "max") == [6.5, 1.2, 2.5]
    assert d.validation.ok
    tools.press((6.0, 8.5), TOL)
    tools.release((6.0, 8.5), TOL)
    assert tools.selection is None and d.count("box") == n + 1


def test_start_and_exit_move(tools):
    d = tools.doc
    _drag(tools, (1.5, 2.0), (2.0, 3.0))
    assert d.get("player", "start") == [2.0, 3.0]
    _drag(tools, (14.8, 8.5), (13.8, 8.0))
    assert d.get("exit", "min") == [13.0, 7.0] and d.get("exit", "max") == [14.6, 9.1]


def test_clicking_with_a_guard_selected_appends_points_the_handle_removes_one(tools):
    d = tools.doc
    tools.press((13.0, 6.1), TOL)                      # the guard's first point
    tools.release((13.0, 6.1), TOL)
    assert tools.selection == Pick("guard", 0, "point", 0)
    tools.press((13.0, 8.9), TOL)                      # click on empty floor: insert after 0
    tools.release((13.0, 8.9), TOL)
    assert d.patrol(0) == [[13.0, 6.1], [13.0, 9.0], [9.2, 6.1]]
    assert tools.selection == Pick("guard", 0, "point", 1)
    _drag(tools, (13.0, 9.0), (12.0, 9.0))             # drag the new point
    assert d.patrol(0)[1] == [12.0, 9.0]
    tools.reorder(+1)
    assert d.patrol(0) == [[13.0, 6.1], [9.2, 6.1], [12.0, 9.0]]
    remove = np.array([9.2, 6.1]) + tools.remove_offset
    tools.press(remove, TOL)
    tools.release(remove, TOL)
    assert d.patrol(0) == [[13.0, 6.1], [12.0, 9.0]]
    for _ in range(4):
        d.undo()
    assert d.patrol(0) == [[13.0, 6.1], [9.2, 6.1]]


def test_a_patrol_keeps_two_points_and_a_new_guard_is_valid(tools):
    d = tools.doc
    tools.selection = Pick("guard", 0, "point", 0)
    tools.delete_selection()
    assert len(d.patrol(0)) == 2 and "two points" in tools.message
    tools.add_guard((2.0, 8.0))
    assert d.count("guard") == 2 and d.get("guard", 1, "name") == "guard-1"
    assert d.validation.ok, d.validation.errors


def test_lamp_handles_aim_widen_and_reach(tools):
    d = tools.doc
    tools.press((8.0, 7.6), TOL)                       # the door lamp
    tools.release((8.0, 7.6), TOL)
    assert tools.selection == Pick("lamp", 0)
    lamp = scene.lamps(d)[0]
    h = lamp.handles()
    assert np.allclose(h["aim"], (8.6, 7.6))          # beside a lamp aimed straight down
    _drag(tools, h["aim"], (9.65, 7.55))               # moves the aim by (1.0, 0.0) snapped
    v = np.array(d.get("lamp", 0, "direction"))
    assert v[1] < 0 and v[0] > 0 and abs(v[2]) < 1e-9 and abs(np.linalg.norm(v) - 1) < 2e-3
    lamp = scene.lamps(d)[0]
    aim = lamp.floor_aim()
    assert np.allclose(aim, (9.0, 7.6), atol=0.02)
    reach = np.linalg.norm(lamp.position - [aim[0], 0, aim[1]])
    across = aim + lamp.side() * reach * math.tan(math.radians(40.0))
    _drag(tools, lamp.handles()["outer"], across, free=True)
    assert d.get("lamp", 0, "outer_angle") == pytest.approx(40.0, abs=0.1)
    _drag(tools, lamp.handles()["range"], lamp.position[[0, 2]] - lamp.ahead() * 6.0)
    assert d.get("lamp", 0, "range") == 6.0
    assert len(d.undo_stack) == 3 and d.validation.ok


def test_a_lamp_switch_has_a_handle_that_moves_it_on_the_grid():
    t = Tools(LevelDocument.open(level_dir() / "gallery.toml"))
    d = t.doc
    t.selection = Pick("lamp", 0)
    lamp = scene.lamps(d)[0]
    np.testing.assert_array_equal(lamp.handles()["switch"], [6.4, 4.4])
    _drag(t, lamp.handles()["switch"], (6.2, 5.05))          # snapped to the 0.25 m grid
    assert d.get("lamp", 0, "switch") == [6.25, 5.0]
    assert d.get("lamp", 0, "position") == [11.0, 2.9, 6.0]   # the lamp itself stays
    assert len(d.undo_stack) == 1 and d.validation.ok
    d.undo()
    assert d.get("lamp", 0, "switch") == [6.4, 4.4]
    assert "switch" not in scene.lamps(Tools(LevelDocument.open(level_dir() / "tutorial.toml")).doc)[0].handles()


def test_narrowing_the_outer_angle_below_the_inner_pulls_the_inner_down(tools):
    d = tools.doc
    tools.selection = Pick("lamp", 0)
    lamp = scene.lamps(d)[0]
    aim = lamp.floor_aim()
    across = aim + lamp.side() * 2.9 * math.tan(math.radians(15.0))
    _drag(tools, lamp.handles()["outer"], across, free=True)
    assert d.get("lamp", 0, "outer_angle") == pytest.approx(15.0, abs=0.1)
    assert d.get("lamp", 0, "inner_angle") == d.get("lamp", 0, "outer_angle")
    assert d.validation.ok


def test_delete_removes_the_selected_box_and_cancel_drops_a_drag(tools):
    d = tools.doc
    n = d.count("box")
    tools.press((3.7, 4.7), TOL)
    tools.motion((6.0, 6.0), TOL)
    tools.cancel()
    assert d.get("box", 5, "min") == [3.0, 0.0, 4.0] and d.undo_stack == []
    tools.delete_selection()
    assert d.count("box") == n - 1 and "crate-a" not in d.text


def test_grid_step_cycles():
    t = Tools(LevelDocument.open(level_dir() / "tutorial.toml"))
    assert [t.cycle_grid() for _ in range(4)] == [0.5, 1.0, 0.1, 0.25]


def test_shift_dragging_a_patrol_point_moves_the_whole_patrol(tools):
    d = tools.doc
    tools.press((9.2, 6.1), TOL, whole=True)
    tools.motion((9.7, 6.6), TOL)
    tools.release((10.2, 6.6), TOL)
    assert d.patrol(0) == [[14.0, 6.5], [10.2, 6.5]]       # the first point snapped, the rest by as much
    assert d.undo_stack[-1][0] == "move guard[0]" and len(d.undo_stack) == 1

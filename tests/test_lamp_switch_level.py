"""Lamp switches in the level format: `switch` and `on` load, and their errors have places."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from umbra.game.level import LevelError, load_level, load_level_text

BAD = Path(__file__).parent / "levels" / "bad"

BASE = (BAD / "lamp_inside_box.toml").read_text("utf-8").replace(
    "position = [13.0, 1.0, 7.0]", "position = [10.0, 2.9, 6.0]")


def _with_lamp_keys(extra: str, tail: str = "") -> str:
    return BASE.replace("intensity = 10.0\n", "intensity = 10.0\n" + extra, 1) + tail


def test_switch_and_start_state_load_into_the_level():
    level = load_level_text(_with_lamp_keys("switch = [9.0, 2.0]\non = false\n"), "x.toml")
    lamp = level.lamps[0]
    assert lamp.switch.tolist() == [9.0, 2.0] and lamp.on is False
    assert level.lamps_on_at_start.tolist() == [False]
    assert level.switch_lamps.tolist() == [0]
    assert level.switch_points.tolist() == [[9.0, 2.0]]


def test_a_lamp_without_switch_is_on_and_has_no_switch():
    level = load_level_text(BASE, "x.toml")
    assert level.lamps[0].switch is None and level.lamps[0].on is True
    assert level.lamps_on_at_start.dtype == bool and level.lamps_on_at_start.tolist() == [True]
    assert level.switch_lamps.shape == (0,) and level.switch_points.shape == (0, 2)


def test_switch_next_to_a_wall_is_reachable_within_the_use_radius():
    # 0.1 m in front of crate-2's west face: the player's centre cannot stand there
    # (radius 0.3 m) but can stand within 1 m of it.
    level = load_level_text(_with_lamp_keys("switch = [11.9, 7.0]\n"), "x.toml")
    assert level.switch_points.tolist() == [[11.9, 7.0]]


def test_use_radius_decides_whether_a_switch_is_in_reach():
    # A switch 0.25 m into a 0.5 m wide gap between two boxes: its nearest standing
    # point is 0.55 m away (gap centre 0.25 m + the player's 0.3 m radius).
    extra = "switch = [6.0, 9.0]\n"
    tail = ('\n[[box]]\nname = "pillar"\nmin = [4.0, 0.0, 8.75]\nmax = [5.75, 2.0, 9.25]\n'
            '\n[[box]]\nname = "pillar-2"\nmin = [6.25, 0.0, 8.75]\nmax = [7.75, 2.0, 9.25]\n')
    load_level_text(_with_lamp_keys(extra, tail + "\n[tuning]\nuse_radius = 1.0\n"), "x.toml")
    with pytest.raises(LevelError) as info:
        load_level_text(_with_lamp_keys(extra, tail + "\n[tuning]\nuse_radius = 0.2\n"),
                        "x.toml")
    assert "lamp[0].switch: switch (6.0, 9.0) has no floor within the use radius 0.2 m" \
        in str(info.value)


@pytest.mark.parametrize("name, place", [
    ("switch_in_box", ("point", (13.0, 7.0))),
    ("switch_outside_world", ("point", (25.0, 3.0))),
    ("switch_unreachable", ("point", (18.0, 2.0))),
    ("switch_shared", ("point", (9.0, 2.0))),
])
def test_switch_errors_are_placed_at_the_switch(name, place):
    err = pytest.raises(LevelError, load_level, BAD / f"{name}.toml").value
    assert len(err.errors) == 1
    assert err.places[0] == place


def test_bad_switch_leaves_the_rest_of_the_level_for_the_map():
    err = pytest.raises(LevelError, load_level, BAD / "switch_in_box.toml").value
    assert err.partial is not None and len(err.partial.boxes) == 2
    assert np.allclose(err.partial.player_start, [2.0, 2.0])

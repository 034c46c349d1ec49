"""Where the error map marks an error: LevelError.places, by value, for the element kinds
whose marks the mutation run found untested (boxes below the floor or outside the world,
a guard's bad value at its first patrol point)."""

from __future__ import annotations

import pytest

from umbra.game.level import LevelError, load_level_text

HEAD = """
[level]
name = "places"
[world]
min = [0.0, 0.0]
max = [20.0, 10.0]
[player]
start = [1.0, 1.0]
[exit]
min = [18.0, 8.0]
max = [19.5, 9.5]
"""


def _places(tmp_path, body: str) -> list:
    with pytest.raises(LevelError) as info:
        load_level_text(HEAD + body, tmp_path / "places.toml")
    return list(zip(info.value.errors, info.value.places))


def test_a_box_below_the_floor_is_marked_at_its_floor_rectangle(tmp_path):
    body = '[[box]]\nname = "sunk"\nmin = [3.0, -2.0, 4.0]\nmax = [5.0, -1.0, 7.0]\n'
    (msg, place), = _places(tmp_path, body)
    assert "below the floor" in msg
    assert place == ("rect", ((3.0, 4.0), (5.0, 7.0)))


def test_a_box_outside_the_world_is_marked_at_its_floor_rectangle(tmp_path):
    body = '[[box]]\nname = "far"\nmin = [30.0, 0.0, 2.0]\nmax = [32.0, 1.0, 3.5]\n'
    (msg, place), = _places(tmp_path, body)
    assert "outside the world" in msg
    assert place == ("rect", ((30.0, 2.0), (32.0, 3.5)))


def test_a_guards_bad_value_is_marked_at_its_first_patrol_point(tmp_path):
    body = ('[[guard]]\nname = "g"\npatrol = [[6.0, 3.0], [9.0, 3.0]]\nspeed = -1.0\n')
    (msg, place), = _places(tmp_path, body)
    assert "guard[0].speed" in msg
    assert place == ("point", (6.0, 3.0))

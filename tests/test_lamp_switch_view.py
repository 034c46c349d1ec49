"""Switches in the view: the HUD's use prompt and the level map's plates and links."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pygame
import pytest
from test_levelmap import SHADOW, pixel

from umbra.game.level import load_level_text
from umbra.game.view.hud import use_prompt
from umbra.game.view.levelmap import LAMP_COLOR, LAMP_OFF_COLOR, SWITCH_LINK_COLOR, save_map
from umbra.game.world import new_world

SWITCHED = SHADOW.replace("intensity = 60.0\n", "intensity = 60.0\nswitch = [2.0, 8.0]\n")


def _level(tmp_path, text, name="sw"):
    return load_level_text(text, tmp_path / f"{name}.toml")


def test_use_prompt_shows_only_with_a_switch_in_reach(tmp_path):
    w = new_world(_level(tmp_path, SWITCHED))
    assert np.linalg.norm(w.player_pos - [2.0, 8.0]) > 1.0
    assert use_prompt(w) is None
    near = replace(w, player_pos=np.array([2.0, 8.8]))
    assert use_prompt(near) == "E: switch off lamp"
    assert use_prompt(replace(near, status="caught")) is None


def test_use_prompt_offers_to_switch_on_a_lamp_that_is_off(tmp_path):
    w = new_world(_level(tmp_path, SWITCHED.replace("switch = [2.0, 8.0]\n",
                                                    "switch = [2.0, 8.0]\non = false\n")))
    assert use_prompt(replace(w, player_pos=np.array([2.0, 8.8]))) == "E: switch on lamp"


@pytest.mark.parametrize("on", [True, False])
def test_map_draws_the_switch_its_link_to_the_lamp_and_the_lamp_state(tmp_path, on):
    text = SWITCHED if on else SWITCHED.replace("switch = [2.0, 8.0]\n",
                                                "switch = [2.0, 8.0]\non = false\n")
    level = _level(tmp_path, text)
    out = tmp_path / "map.png"
    save_map(level, out, scale=20)
    img = pygame.image.load(str(out))
    colour = LAMP_COLOR if on else LAMP_OFF_COLOR
    np.testing.assert_array_equal(pixel(img, level, 20.0, (2.0, 8.0)), colour)   # the plate
    # the link: a thin line from the switch (2, 8) to the lamp (4, 5), drawn at its middle
    mid = [pixel(img, level, 20.0, (3.0 + dx, 6.5)) for dx in (-0.05, 0.0, 0.05)]
    assert any((m == SWITCH_LINK_COLOR).all() for m in mid)
    lit = pixel(img, level, 20.0, (6.5, 5.0)).sum()   # the lamp's lit floor, or dark
    dark = pixel(img, level, 20.0, (3.0, 1.0)).sum()
    assert (lit > dark + 60) == on


def test_heatmap_plan_marks_each_switch_linked_to_its_lamp(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from umbra.game.sim.heatmap import SWITCH_OFF, SWITCH_ON, draw_switches

    for on in (True, False):
        text = SWITCHED if on else SWITCHED.replace("switch = [2.0, 8.0]\n",
                                                    "switch = [2.0, 8.0]\non = false\n")
        fig, ax = plt.subplots()
        draw_switches(ax, _level(tmp_path, text))
        link, plate = ax.get_lines()
        assert link.get_xydata().tolist() == [[2.0, 8.0], [4.0, 5.0]]   # switch -> lamp
        assert plate.get_marker() == "s" and plate.get_xydata().tolist() == [[2.0, 8.0]]
        assert plate.get_markerfacecolor() == (SWITCH_ON if on else SWITCH_OFF)
        plt.close(fig)


def test_witness_points_are_the_switch_and_the_lit_spot(tmp_path):
    from umbra.game.world.switches import WITNESS_HEIGHT, lamp_spot, witness_points

    level = _level(tmp_path, SWITCHED)
    # the lamp at (4, 3, 5) aims at (11, 0, 5): its axis meets the floor there
    np.testing.assert_allclose(lamp_spot(level.lamps[0].light), [11.0, 0.0, 5.0], atol=1e-12)
    np.testing.assert_allclose(witness_points(level)[0],
                               [[2.0, WITNESS_HEIGHT, 8.0], [11.0, WITNESS_HEIGHT, 5.0]],
                               atol=1e-12)


def test_dark_path_goes_under_a_lamp_only_when_it_is_off(tmp_path):
    from umbra.game.agents.darkpath import dark_path

    # A lamp over the straight way from the start (1, 9) to the exit (18, 8.75); the
    # dark way round goes north of the block.
    text = SHADOW.replace('target = [11.0, 0.0, 5.0]', 'direction = [0.0, -1.0, 0.0]') \
        .replace('position = [4.0, 3.0, 5.0]', 'position = [9.0, 3.0, 8.6]') \
        .replace("intensity = 60.0\n", "intensity = 60.0\nswitch = [2.0, 5.0]\n")
    level = _level(tmp_path, text, "dark")
    goal = (level.exit_min + level.exit_max) / 2
    lit_way = dark_path(level, goal)
    dark_way = dark_path(level, goal, lamps_on=np.array([False]))
    under = lambda p: (np.hypot(p[:, 0] - 9.0, p[:, 1] - 8.6) < 1.0).any()   # noqa: E731
    assert not under(lit_way) and under(dark_way)
    length = lambda p: np.hypot(*np.diff(p, axis=0).T).sum()   # noqa: E731
    assert length(dark_way) < length(lit_way)
    started = dark_path(level, goal, start=np.array([2.0, 5.5]))
    assert np.hypot(*(started[0] - [2.0, 5.5])) < 0.3

"""Every shipped level can be won and lost, shown with the headless simulation.

Winning uses the stop-and-go planner of :mod:`umbra.game.agents.planner` (follow a dark grid path to
the exit; before each short move fork the pure world and look 1.5 s ahead; advance if
no guard would perceive the player, otherwise wait, otherwise back off). Losing walks
straight at the nearest guard. Each level's arena and plan are made once per module.
"""

from __future__ import annotations

import numpy as np
import pytest

from umbra.game.agents import plan_capture, plan_escape
from umbra.game.level import load_level
from umbra.game.world import Arena, new_world, rollout
from umbra.paths import bundled_levels, level_dir

LEVELS = bundled_levels()


@pytest.fixture(scope="module")
def arenas():
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = Arena.from_level(load_level(level_dir() / f"{name}.toml"))
        return cache[name]

    return get


@pytest.mark.slow
@pytest.mark.parametrize("name", LEVELS)
def test_level_can_be_won(name, arenas):
    arena = arenas(name)
    plan = plan_escape(arena)
    assert plan.status == "escaped", (name, plan.world.summary())
    assert plan.inputs.shape == (plan.world.frame, 5)
    # Replaying the planner's inputs in a fresh world (own arena too: nothing cached
    # in the arena may matter) reproduces the win: the sim is deterministic.
    w = new_world(Arena.from_level(arena.level), seed=0)
    end = rollout(w, plan.inputs)[-1]
    assert end.status == "escaped" and end.frame == plan.world.frame
    assert np.array_equal(end.player_pos, plan.world.player_pos)


@pytest.mark.slow
@pytest.mark.parametrize("name", LEVELS)
def test_level_can_be_lost(name, arenas):
    plan = plan_capture(arenas(name))
    assert plan.status == "caught", (name, plan.world.summary())
    # The capture replays too.
    assert plan.replay().status == "caught"

"""Lamps in play: the switcher policy, saved inputs with use, reload, the window's keys."""

from __future__ import annotations

import numpy as np
from test_game_support import SWITCH_LAMP as LAMP
from test_game_support import guard_toml, toml_level

from umbra.game.agents.scripted import make_policy
from umbra.game.sim import replay_inputs, run_episode
from umbra.game.view.keys import inputs_from_keys
from umbra.game.view.reload import reload_level
from umbra.game.world import Arena, new_world, step



def _level(tmp_path):
    # The guard far in the south-east corner, facing away from everything.
    return toml_level(tmp_path, LAMP + guard_toml([(18.0, 1.0), (19.0, 1.0)], speed=0.01),
                      start=(1.0, 1.0), name="play")


def test_the_switcher_works_the_switch_then_walks_to_the_exit(tmp_path):
    A = Arena.from_level(_level(tmp_path))
    act, w = make_policy("switcher", A, 0), new_world(A, 0)
    switched_at = None
    while w.status == "playing" and w.frame < 60 * 40:
        w = step(w, act(w))
        if w.player_switched:
            assert switched_at is None          # one press: one toggle
            switched_at = (w.frame, w.player_pos.copy(), bool(w.lamps_on[0]))
    assert switched_at is not None and switched_at[2] is False
    assert np.hypot(*(switched_at[1] - [4.0, 5.0])) <= A.tuning.use_radius
    assert w.status == "escaped" and not w.lamps_on[0]


def test_saved_inputs_with_use_replay_to_the_same_lamp_states(tmp_path):
    level = _level(tmp_path)
    r = run_episode(level.path, "switcher", seed=2, max_seconds=40, record_inputs=True)
    assert r.switches == 1 and r.inputs.shape[1] == 5 and (r.inputs[:, 4] > 0.5).sum() == 1
    w = replay_inputs(level.path, r.inputs, seed=2)
    assert w.status == r.status and not w.lamps_on[0]
    # the same rows without the use column: the lamp stays lit
    assert replay_inputs(level.path, r.inputs[:, :4], seed=2).lamps_on[0]


def test_reload_brings_back_the_levels_lamp_states(tmp_path):
    level = _level(tmp_path)
    w = new_world(level)
    w = step(step(w, [0, 0, 0, 0, 0]), [0, 0, 0, 0, 0])
    from dataclasses import replace
    w = step(replace(w, player_pos=np.array([4.5, 5.0])), [0, 0, 0, 0, 1])
    assert not w.lamps_on[0]
    _, fresh, err = reload_level(level.path)
    assert err is None and fresh.lamps_on.tolist() == [True] and fresh.frame == 0


def test_the_e_key_is_use_and_z_x_are_free_of_it():
    assert inputs_from_keys({"e"}, 0.0).use is True
    assert inputs_from_keys({"w", "x"}, 0.0).use is False
    assert inputs_from_keys({"w"}, 0.0).to_array().shape == (5,)

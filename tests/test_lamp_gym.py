"""Umbra-v0 with lamp switches: the use action, lamp states in the observation, and a
light channel that follows the lamp states."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402
from test_game_support import guard_toml, toml_level  # noqa: E402

from umbra.game.rl import UmbraEnv  # noqa: E402

# The switch under the lamp's pool; the player starts in reach of it, in the light.
LEVEL = """
[[lamp]]
name = "lamp"
position = [4.0, 2.9, 4.0]
direction = [0.0, -1.0, 0.0]
outer_angle = 40.0
range = 6.0
intensity = 10.0
switch = [3.0, 4.0]

[[lamp]]
name = "fixed"
position = [15.0, 2.9, 2.0]
direction = [0.0, -1.0, 0.0]
outer_angle = 30.0
range = 5.0
intensity = 6.0
"""


@pytest.fixture
def env(tmp_path):
    level = toml_level(tmp_path, LEVEL + guard_toml([(18.0, 8.0), (18.5, 8.0)], speed=0.01),
                       start=(3.5, 4.0))
    e = UmbraEnv(level=str(level.path), max_seconds=5.0)
    yield e
    e.close()


def _act(use=0):
    return {"move": np.zeros(2, np.float32), "stance": 0, "use": use}


def test_spaces_hold_the_lamps_and_the_use_action(env):
    assert env.action_space["use"] == gym.spaces.Discrete(2)
    assert env.observation_space["lamps"].shape == (2, 3)
    check_env(env, skip_render_check=True)


def test_use_puts_the_lamp_out_in_the_observation_and_its_light_channel(env):
    obs, _ = env.reset(seed=0)
    np.testing.assert_allclose(obs["lamps"], [[1.0, -0.5, 0.0], [1.0, 0.0, 0.0]], atol=1e-6)
    before = obs["patch"][1].copy()
    assert before.max() > 0.5                     # the lamp's pool around the player
    obs, *_ = env.step(_act(use=1))
    assert obs["lamps"][:, 0].tolist() == [0.0, 1.0]
    after = obs["patch"][1]
    assert after.max() < 1e-6                     # only that lamp lit this patch
    assert obs["exposure"][0] == pytest.approx(0.05)
    obs, *_ = env.step(_act(use=1))               # held: no second toggle
    assert obs["lamps"][0, 0] == 0.0


def test_a_new_press_after_the_work_lights_it_again(env):
    first, _ = env.reset(seed=0)
    env.step(_act(use=1))
    for _ in range(30):                           # the 0.4 s of work, released
        env.step(_act(use=0))
    obs, *_ = env.step(_act(use=1))
    assert obs["lamps"][0, 0] == 1.0
    np.testing.assert_allclose(obs["patch"][1], first["patch"][1], atol=1e-5)   # as at first


def test_an_action_without_use_still_steps(env):
    env.reset(seed=0)
    obs, *_ = env.step({"move": np.zeros(2, np.float32), "stance": 1})
    assert obs["lamps"][0, 0] == 1.0

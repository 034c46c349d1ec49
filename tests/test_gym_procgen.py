"""Umbra-Procgen-v0: a generated level every reset, seeded, pooled, vectorised, cached."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import umbra.game.rl  # noqa: E402,F401  (registers the environments)
from gymnasium.utils.env_checker import check_env  # noqa: E402

from umbra.game.rl import UmbraProcgenEnv  # noqa: E402
from test_game_support import lockstep  # noqa: E402
from umbra.game.rl.levels import generated_arena, level_text  # noqa: E402


def test_check_env_passes_for_procgen():
    env = gym.make("Umbra-Procgen-v0", difficulty="easy", num_levels=3, max_seconds=2.0)
    check_env(env.unwrapped, skip_render_check=True)


def test_seeded_resets_draw_the_same_level_and_world():
    env = UmbraProcgenEnv(difficulty="easy")
    a, ia = env.reset(seed=3)
    b, ib = env.reset(seed=3)
    assert ia["level_seed"] == ib["level_seed"] and ia["world_seed"] == ib["world_seed"]
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    lv = env.arena.level
    centre = (lv.exit_min + lv.exit_max) / 2
    np.testing.assert_allclose(b["exit"], centre - env.world.player_pos, rtol=1e-6)
    _, ic = env.reset(seed=4)
    assert ic["level_seed"] != ia["level_seed"]


def test_a_pool_of_levels_stays_in_its_range():
    env = UmbraProcgenEnv(difficulty="easy", num_levels=2, start_level=10)
    seen = {env.reset(seed=s)[1]["level_seed"] for s in range(8)}
    assert seen == {10, 11}


def test_levels_are_built_once_per_seed():
    assert generated_arena("easy", 7) is generated_arena("easy", 7)
    assert generated_arena("easy", 7) is not generated_arena("easy", 8)


def test_fair_levels_come_from_the_disk_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("UMBRA_CACHE_DIR", str(tmp_path))
    from umbra.game.rl.levels import cache_dir

    path = cache_dir() / "easy-5.toml"
    path.parent.mkdir(parents=True)
    path.write_text(level_text("easy", 6))   # stands in for a fair level made before
    assert level_text("easy", 5, fair=True) == level_text("easy", 6)


def test_vector_procgen_equals_single_procgen_envs():
    N = 4
    kw = dict(difficulty="easy", num_levels=3, max_seconds=1.0)
    vec = gym.make_vec("Umbra-Procgen-v0", num_envs=N, vectorization_mode="vector_entry_point", **kw)
    ref = gym.make_vec("Umbra-Procgen-v0", num_envs=N, vectorization_mode="sync", **kw)
    assert type(vec).__name__ == "UmbraProcgenVectorEnv"
    oa, ia = vec.reset(seed=5)
    ob, ib = ref.reset(seed=5)
    np.testing.assert_array_equal(ia["level_seed"], ib["level_seed"])

    def same_levels(t, a, b):
        np.testing.assert_array_equal(a[4]["level_seed"], b[4]["level_seed"])

    ends = lockstep(vec, ref, N, 130, np.random.default_rng(1), each=same_levels)
    assert ends >= N


@pytest.mark.parametrize("make", ["Umbra-v0", "Umbra-Procgen-v0"])
def test_actions_of_the_wrong_shape_name_the_key(make):
    env = gym.make(make, max_seconds=1.0).unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action 'move' must have shape \\(2,\\), got \\(4,\\)"):
        env.step({"move": np.zeros(4, np.float32), "stance": 0})
    with pytest.raises(ValueError, match="action 'stance' must have shape"):
        env.step({"move": np.zeros(2, np.float32), "stance": [0, 1]})
    with pytest.raises(ValueError, match="keys 'move', 'stance' and 'use'"):
        env.step({"move": np.zeros(2, np.float32)})
    vec = gym.make_vec(make, num_envs=3, vectorization_mode="vector_entry_point", max_seconds=1.0)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="action 'stance' must have shape \\(3,\\), got \\(2,\\)"):
        vec.step({"move": np.zeros((3, 2), np.float32), "stance": np.zeros(2, np.int64)})


def test_bad_pool_arguments_are_value_errors():
    with pytest.raises(ValueError, match="difficulty must be one of"):
        UmbraProcgenEnv(difficulty="brutal")
    with pytest.raises(ValueError, match="num_levels must be >= 0"):
        UmbraProcgenEnv(num_levels=-1)

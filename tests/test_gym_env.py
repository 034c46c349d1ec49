"""Umbra as Gymnasium environments: Umbra-v0, its vector form, spaces, rewards, episodes."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import umbra.game.rl  # noqa: E402,F401  (registers Umbra-v0)
from gymnasium.utils.env_checker import check_env  # noqa: E402
from gymnasium.vector import AutoresetMode  # noqa: E402

from umbra.game.agents.planner import plan_capture, plan_escape  # noqa: E402
from umbra.game.rl import Reward, UmbraEnv  # noqa: E402


def _act(row):
    """Planner input row [mx, mz, sprint, sneak, use] -> the env's action."""
    stance = 1 if row[3] > 0.5 else (2 if row[2] > 0.5 else 0)
    return {"move": np.asarray(row[:2], np.float32), "stance": stance,
            "use": int(len(row) > 4 and row[4] > 0.5)}


def test_check_env_passes():
    env = gym.make("Umbra-v0", level="tutorial", max_seconds=2.0)
    check_env(env.unwrapped, skip_render_check=True)


def test_reset_is_seeded_and_observation_is_in_its_space():
    env = UmbraEnv("warehouse")
    a, info = env.reset(seed=4)
    b, _ = env.reset(seed=4)
    assert info["world_seed"] == 4 and info["frame"] == 0
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    assert env.observation_space.contains(a)
    G = env.arena.n_guards
    assert a["guards"].shape == (G, 6) and a["patch"].shape == (2, 9, 9)
    w = env.world
    np.testing.assert_allclose(a["guards"][:, :2], w.guard_pos - w.player_pos, rtol=1e-6)
    np.testing.assert_allclose(a["player"][:2], w.player_pos, rtol=1e-6)
    assert a["exposure"][0] == pytest.approx(w.exposure, rel=1e-6)


def test_escape_terminates_with_the_escape_reward():
    env = UmbraEnv("tutorial", reward={"escape": 5.0, "time": 0.0, "exposure": 0.0})
    plan = plan_escape(env.arena, seed=0)
    assert plan.won
    env.reset(seed=0)
    for i, row in enumerate(plan.inputs):
        _, r, term, trunc, info = env.step(_act(row))
        if i < len(plan.inputs) - 1:
            assert not term and not trunc and r == 0.0
    assert term and not trunc and info["status"] == "escaped" and r == 5.0


def test_capture_terminates_and_time_limit_truncates():
    env = UmbraEnv("warehouse", reward={"caught": -3.0, "time": -1.0, "exposure": 0.0})
    plan = plan_capture(env.arena, seed=0)
    env.reset(seed=0)
    for row in plan.inputs:
        _, r, term, trunc, info = env.step(_act(row))
    assert term and info["status"] == "caught" and r == pytest.approx(-3.0 - 1.0 / 60)
    idle = UmbraEnv("tutorial", max_seconds=0.5)
    idle.reset(seed=0)
    for t in range(30):
        _, r, term, trunc, _ = idle.step({"move": np.zeros(2, np.float32), "stance": 0})
        assert not term and trunc == (t == 29)


def test_bad_arguments_are_value_errors():
    with pytest.raises(ValueError, match="unknown reward terms"):
        UmbraEnv("tutorial", reward={"escpae": 1.0})
    with pytest.raises(ValueError, match="render_mode"):
        UmbraEnv("tutorial", render_mode="human")
    env = UmbraEnv("tutorial")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="stance"):
        env.step({"move": np.zeros(2, np.float32), "stance": 5})
    assert Reward.of(None) == Reward()


def test_no_render_mode_imports_no_gl():
    code = ("import sys, numpy as np, gymnasium as gym, umbra.game.rl; e = gym.make('Umbra-v0', level='tutorial'); "
            "e.reset(seed=0); e.step(e.action_space.sample()); "
            "bad = [m for m in ('moderngl', 'pygame', 'umbra.engine.gl') if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr


@pytest.mark.gl
def test_rgb_array_renders_the_world():
    env = gym.make("Umbra-v0", level="warehouse", render_mode="rgb_array", width=160, height=90)
    env.reset(seed=0)
    img = env.render()
    env.close()
    assert img.shape == (90, 160, 3) and img.dtype == np.uint8
    assert img.std() > 5            # a lit, textured frame, not a blank one


@pytest.mark.parametrize("level", ["tutorial", "warehouse"])
def test_vector_env_equals_single_envs(level):
    N = 3
    vec = gym.make_vec("Umbra-v0", num_envs=N, vectorization_mode="vector_entry_point",
                       level=level, max_seconds=1.5)
    ref = gym.make_vec("Umbra-v0", num_envs=N, vectorization_mode="sync", level=level,
                       max_seconds=1.5)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert type(vec).__name__ == "UmbraVectorEnv"
    oa, _ = vec.reset(seed=11)
    ob, _ = ref.reset(seed=11)
    rng = np.random.default_rng(0)
    ends = 0
    for t in range(200):
        act = {"move": rng.uniform(-1, 1, (N, 2)).astype(np.float32), "stance": rng.integers(0, 3, N),
               "use": rng.integers(0, 2, N)}
        a, b = vec.step(act), ref.step(act)
        for k in a[0]:
            np.testing.assert_array_equal(a[0][k], b[0][k], err_msg=f"{k} at step {t}")
        for x, y in zip(a[1:4], b[1:4]):
            np.testing.assert_array_equal(x, y)
        ends += int(a[2].sum() + a[3].sum())
    assert ends >= N                 # autoresets happened and matched


def test_compiled_step_outcome_equals_the_readable_rewards():
    from umbra.game.rl.observe import rewards, step_outcome
    from dataclasses import replace

    from umbra.game.world.batch import CAUGHT, ESCAPED, PLAYING
    from umbra.game.world.update import new_batch, step_batch

    env = UmbraEnv("warehouse")
    before = new_batch(env.arena, range(64))
    rng = np.random.default_rng(2)
    cfg = Reward(escape=3.0, caught=-7.5, time=-0.3, exposure=-1.7)
    for _ in range(3):
        rows = np.column_stack([rng.uniform(-1, 1, (64, 2)), rng.random((64, 2)) < 0.3])
        after = step_batch(before, rows)
        # Every status and frame the rules read, in both states.
        after = replace(after, status=rng.choice([PLAYING, CAUGHT, ESCAPED], 64).astype(after.status.dtype),
                        frame=rng.integers(0, 10, 64).astype(after.frame.dtype))
        stepped = rng.random(64) < 0.7
        r, term, trunc = step_outcome(before, after, cfg, 1 / 60, stepped, 5)
        assert r.tobytes() == rewards(before, after, cfg, 1 / 60, stepped).tobytes()
        np.testing.assert_array_equal(term, stepped & (after.status != PLAYING))
        np.testing.assert_array_equal(trunc, stepped & ~term & (after.frame >= 5))
        before = after

"""A learning baseline: PPO (stable-baselines3) on Umbra-v0 (tutorial) and Umbra-Procgen-v0 (easy).

Trains a small PPO agent for a bounded wall time per task on this machine's cores and
plots the training episodes' escape rate (a rolling window) against environment steps,
beside the random and planner policies' rates on the same levels. Needs the optional
extra ``umbra[learn]`` (stable-baselines3, torch); not part of the tests.

The agent acts at 10 Hz: each action (one of 8 directions walking or sneaking, or
standing still) is held for 6 ticks of the 60 Hz world (:class:`Discrete`), so a 60 s
episode is 600 decisions. Observations are the environments' own dict (SB3's
``MultiInputPolicy`` flattens it).

    python bench/learn.py --minutes 4 --plot docs/img/learn_curve.png --json learn.json
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

REPEAT = 6
"""World ticks per agent decision."""

TASKS = {
    "Umbra-v0 tutorial": ("Umbra-v0", {"level": "tutorial"}),
    "Umbra-Procgen-v0 easy": ("Umbra-Procgen-v0", {"difficulty": "easy"}),
}


def _moves():
    out = [(0.0, 0.0, 0)]
    for k in range(8):
        a = k * math.pi / 4
        for stance in (0, 1):
            out.append((math.cos(a), math.sin(a), stance))
    return out


MOVES = _moves()


def make_env(env_id: str, kwargs: dict):
    """The task's env with discrete 10 Hz actions (for SB3, which takes no dict actions)."""
    import gymnasium as gym

    import umbra.game.rl  # noqa: F401

    class Discrete(gym.Wrapper):
        def __init__(self, env):
            super().__init__(env)
            self.action_space = gym.spaces.Discrete(len(MOVES))

        def step(self, a):
            mx, mz, stance = MOVES[int(a)]
            act = {"move": np.array([mx, mz], np.float32), "stance": stance}
            total = 0.0
            for _ in range(REPEAT):
                obs, r, term, trunc, info = self.env.step(act)
                total += r
                if term or trunc:
                    break
            return obs, total, term, trunc, info

    return Discrete(gym.make(env_id, **kwargs).unwrapped)


def random_rate(env_id, kwargs, episodes: int, seed: int = 0) -> float:
    """Escape rate of uniformly random discrete actions."""
    env = make_env(env_id, kwargs)
    rng = np.random.default_rng(seed)
    won = 0
    for e in range(episodes):
        env.reset(seed=seed + e)
        while True:
            _, _, term, trunc, info = env.step(int(rng.integers(len(MOVES))))
            if term or trunc:
                won += info["status"] == "escaped"
                break
    return won / episodes


def planner_rate(env_id, kwargs, episodes: int) -> float:
    """Escape rate of the stop-and-go planner on the task's levels (one episode each)."""
    from umbra.game.agents.planner import plan_escape

    env = make_env(env_id, kwargs).unwrapped
    won = 0
    for e in range(episodes):
        _, info = env.reset(seed=e)
        won += bool(plan_escape(env.arena, seed=int(info["world_seed"])).won)
    return won / episodes


def train(env_id, kwargs, minutes: float, n_envs: int, seed: int = 0) -> dict:
    """PPO for ``minutes`` of wall time; the training episodes' outcomes by env step."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv

    torch.set_num_threads(1)
    venv = DummyVecEnv([lambda: make_env(env_id, kwargs) for _ in range(n_envs)])
    venv.seed(seed)
    log = {"steps": [], "escaped": []}
    stop_at = time.perf_counter() + minutes * 60

    class Track(BaseCallback):
        def _on_step(self) -> bool:
            for done, info in zip(self.locals["dones"], self.locals["infos"]):
                if done:
                    log["steps"].append(int(self.num_timesteps))
                    log["escaped"].append(info.get("status") == "escaped")
            return time.perf_counter() < stop_at

    model = PPO("MultiInputPolicy", venv, n_steps=256, batch_size=256, n_epochs=4,
                learning_rate=3e-4, gamma=0.99, ent_coef=0.01, seed=seed, verbose=0, device="cpu")
    t0 = time.perf_counter()
    model.learn(total_timesteps=10**9, callback=Track())
    log["seconds"] = time.perf_counter() - t0
    log["total_steps"] = int(model.num_timesteps)
    return log


def rolling(escaped, window: int = 50) -> np.ndarray:
    x = np.asarray(escaped, float)
    if not len(x):
        return x
    c = np.cumsum(np.concatenate([[0.0], x]))
    k = np.arange(1, len(x) + 1)
    lo = np.maximum(k - window, 0)
    return (c[k] - c[lo]) / (k - lo)


def plot(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(results), figsize=(5.5 * len(results), 4), dpi=110)
    for ax, (name, r) in zip(np.atleast_1d(axes), results.items()):
        ax.plot(r["steps"], rolling(r["escaped"]), label="PPO (training episodes, last 50)")
        top = max(r["total_steps"], 1)
        ax.hlines(r["random"], 0, top, colors="gray", linestyles=":", label="random")
        ax.hlines(r["planner"], 0, top, colors="green", linestyles="--", label="planner")
        ax.set_title(f"{name} ({r['seconds'] / 60:.1f} min)")
        ax.set_xlabel(f"agent steps (x{REPEAT} world ticks)")
        ax.set_ylabel("escape rate")
        ax.set_ylim(-0.02, 1.02)
        ax.legend(loc="center right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=4.0, help="training wall time per task")
    ap.add_argument("--envs", type=int, default=8, help="environments per PPO run")
    ap.add_argument("--baseline-episodes", type=int, default=20)
    ap.add_argument("--planner-episodes", type=int, default=4)
    ap.add_argument("--plot", type=Path, default=None)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    results = {}
    for name, (env_id, kw) in TASKS.items():
        r = train(env_id, kw, args.minutes, args.envs)
        r["random"] = random_rate(env_id, kw, args.baseline_episodes)
        r["planner"] = planner_rate(env_id, kw, args.planner_episodes)
        tail = r["escaped"][-50:]
        print(f"{name}: {r['total_steps']} agent steps in {r['seconds']:.0f} s, "
              f"{len(r['escaped'])} episodes, escape rate of the last {len(tail)}: "
              f"{np.mean(tail) if tail else 0:.2f}; random {r['random']:.2f}, "
              f"planner {r['planner']:.2f}", flush=True)
        results[name] = r
    if args.plot:
        plot(results, args.plot)
        print(f"plot: {args.plot}")
    if args.json:
        args.json.write_text(json.dumps(results, default=float))


if __name__ == "__main__":
    main()

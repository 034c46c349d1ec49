"""What a run of worlds costs a mixed batch's step and observation, beside their work.

Three batches of 256 worlds, stepped and observed (``step_batch_lights`` and
``MixedObserver.step``, the calls ``Umbra-Procgen-v0``'s vector env makes) the same
step again and again, rounds interleaved, milliseconds a call:

* "256 levels": the worlds of ``Umbra-Procgen-v0`` (easy, a new level every reset,
  staggered clocks) after 100 random steps: each world on its own level, 256 runs of
  one world, 256 levels' tables;
* "1 level, 256 runs": 256 fresh worlds of one of those levels, each in its own slot of
  a stack whose every slot holds that level: 256 runs of one world;
* "1 level, 256 runs, 2 slots": the same worlds alternating between slots 0 and 1 (256
  runs of one world on two slots' tables, which stay in the caches);
* "1 level, 1 run": the same worlds all in slot 0: one run of 256 worlds.

The second minus the third is what 256 runs cost beyond one (a driver's per-run glue:
reading the run's tables, calling the kernel); the first minus the second, mostly
256 levels' tables against one level's in the caches (and the worlds' other states).
``UMBRA_THREADS=1`` for one thread (the default: the env's).

    python bench/mixed_runs.py [--rounds 3] [--reps 30]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--reps", type=int, default=30, help="calls a batch per round")
    args = ap.parse_args(argv)

    from sim import GymEnv
    from umbra.game.rl.observe import MixedObserver
    from umbra.game.world.compiled.stack import LevelStack
    from umbra.game.world.compiled.step import step_batch_lights
    from umbra.game.world.state import DT
    from umbra.game.world.update import new_mixed_batch

    got = os.environ.get("UMBRA_THREADS")   # GymEnv sets it for the env it builds
    row = GymEnv("Umbra-Procgen-v0", 256, stagger=True,
                 threads=None if got is None else int(got))
    for _ in range(100):
        row.tick()
    env = row.env.unwrapped
    real = env.batch
    arena = env.levels.stack.arenas[int(real.arena.lv[0])]
    one = LevelStack(arena, 256)
    for k in range(256):
        one.put(k, arena)
    obs_one = MixedObserver(one)
    batches = {"256 levels": (real, env.observer),
               "1 level, 256 runs": (new_mixed_batch(one, np.arange(256), np.arange(256)),
                                     obs_one),
               "1 level, 256 runs, 2 slots": (
                   new_mixed_batch(one, np.arange(256) % 2, np.arange(256)), obs_one),
               "1 level, 1 run": (new_mixed_batch(one, np.zeros(256, int), np.arange(256)),
                                  obs_one)}
    rng = np.random.default_rng(0)
    rows = np.column_stack([rng.uniform(-1, 1, (256, 2)), np.zeros((256, 3))])
    stepped = np.ones(256, bool)
    times = {k: [] for k in batches}
    load0 = os.getloadavg()[0]
    for _ in range(args.rounds):
        for name, (b, ob) in batches.items():
            for _ in range(args.reps):
                t0 = time.perf_counter()
                after, lamps = step_batch_lights(b, rows)
                t1 = time.perf_counter()
                ob.step(b, after, env.reward_terms, DT, stepped, env.max_steps, lamps)
                times[name].append((t1 - t0, time.perf_counter() - t1))
    print(f"threads {one.threads}, load average {load0:.2f} at the start, "
          f"{os.getloadavg()[0]:.2f} at the end; ms a call, median (min)")
    print(f"{'batch':<28} {'step':>14} {'observation':>14}")
    for name, t in times.items():
        a = np.array(t) * 1e3
        md, mn = np.median(a, 0), np.min(a, 0)
        print(f"{name:<28} {md[0]:>7.2f} ({mn[0]:.2f}) {md[1]:>7.2f} ({mn[1]:.2f})")


if __name__ == "__main__":
    main()

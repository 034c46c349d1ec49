"""How long the escape planner takes per shipped level, against the steps it plans.

    python bench/planner.py [--levels tutorial,warehouse,courtyard,stress] [--repeats 3]

For each level ``umbra.game.agents.planner.plan_escape(arena, seed=0)`` runs ``--repeats``
times (the arena built once beforehand, as the headless runner does); the table has the
median wall time, the planned steps and the outcome, and the cost of the same number of
plain game steps (``umbra.game.world.step`` over the plan's inputs, median of the same
repeats), so "about one game step per planned step" is a ratio measured in one run.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def measure(level: str, repeats: int):
    from umbra.game.agents.planner import plan_escape
    from umbra.game.sim.episodes import load_arena
    from umbra.game.world import new_world, step
    from umbra.paths import resolve_level

    arena = load_arena(resolve_level(level))
    plan_t, step_t = [], []
    for _ in range(repeats):        # interleaved: one plan, then its replay, per round
        t = time.perf_counter()
        plan = plan_escape(arena, seed=0)
        plan_t.append(time.perf_counter() - t)
        world = new_world(arena, seed=0)
        t = time.perf_counter()
        for row in plan.inputs:
            world = step(world, row)
        step_t.append(time.perf_counter() - t)
    return (float(np.median(plan_t)), float(np.median(step_t)), len(plan.inputs),
            plan.status)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", default="tutorial,warehouse,courtyard,stress")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    rows = [(lv, *measure(lv, args.repeats)) for lv in args.levels.split(",")]
    print(f"plan_escape(seed=0), median of {args.repeats}; load average {os.getloadavg()[0]:.1f}")
    print("\n| level | plan s | planned steps | outcome | stepping the plan s | plan / steps |")
    print("|---|---:|---:|---|---:|---:|")
    for lv, tp, ts, n, status in rows:
        print(f"| {lv} | {tp:.2f} | {n} | {status} | {ts:.2f} | {tp / ts:.1f}x |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

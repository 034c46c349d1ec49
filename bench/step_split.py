"""Where a batched step's time goes: each kernel of ``step_batch`` timed on its own.

Wraps every kernel that :mod:`umbra.game.world.compiled.step` calls (the modules'
attributes, so the step itself is unchanged) with a timer, steps B worlds of a level
for many ticks (finished worlds reset in place, random held moves holding use one draw
in five, as ``bench/sim.py --switches``), and prints each kernel's median and minimum
time per call and per world-tick; "glue" is the rest of ``step_batch`` (allocations,
``arctan2``, the dataclasses, ``WorldBatch.of`` and ``select``). The kernels run in the
order the step calls them, every tick, so a load that comes and goes slows each alike.

``--cull off`` builds the level's kernel tables without the light culling
(:data:`umbra.game.world.compiled.tables.CULL`); ``--both`` prints both splits from one
run, alternating ticks between the two.

    python bench/step_split.py                      # switches30, B = 256
    python bench/step_split.py --level warehouse --batch 1 --ticks 3000
    python bench/step_split.py --both
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

KERNELS = {"move_kernels": ("advance", "walk"),
           "sight_kernels": ("light", "light_culled", "place_rest", "expose", "look", "sense", "decide"),
           "lamp_kernels": ("use_switches", "darken", "heard_switch", "release", "notice")}
GLUE = ("path_ends", "lamp_path_ends", "new_paths", "paths_back")
"""Python parts of the step timed too (path searches and random draws, when they run)."""


# CPU time of this thread: on a machine shared with other work, wall time counts the
# slices other processes ran in; the thread's CPU time does not (numba kernels run in it).
CLOCK = time.thread_time


class Timers:
    """Per-kernel call times of the current variant (``self.into`` picks the table)."""

    def __init__(self):
        self.into = None

    def wrap(self, name, fn):
        def timed(*a, **k):
            t0 = CLOCK()
            r = fn(*a, **k)
            self.into[name].append(CLOCK() - t0)
            return r
        return timed


def install(timers: Timers):
    """Wrap the kernels step.py calls; returns a function that puts them back."""
    from umbra.game.world.compiled import step

    saved = []
    for mod_name, names in KERNELS.items():
        mod = getattr(step, mod_name)
        for n in names:
            fn = getattr(mod, n)
            saved.append((mod, n, fn))
            setattr(mod, n, timers.wrap(n, fn))
    for n in GLUE:
        fn = getattr(step, n)
        saved.append((step, n, fn))
        setattr(step, n, timers.wrap(n + " (py)", fn))

    def undo():
        for mod, n, fn in saved:
            setattr(mod, n, fn)
    return undo


def arena_of(level_name: str, cull: bool):
    """The arena of a bundled level or of one of ``sim.py --switches``' levels, its
    kernel tables built with or without the light culling."""
    from sim import switch_levels, unculled_arena
    from umbra.game.world.arena import Arena

    levels = switch_levels()
    if level_name in levels:
        level = levels[level_name]
    else:
        from umbra.game.level import load_level
        from umbra.paths import resolve_level
        level = load_level(resolve_level(level_name))
    return Arena.from_level(level) if cull else unculled_arena(level)


def report(t: dict, title: str, ticks: int, B: int) -> None:
    """Print one variant's split: per call (median, min) and per world-tick (mean)."""
    total = float(np.sum(t["step (all)"])) / ticks
    print(f"\n{title} (thread CPU time)")
    print(f"{'part':<22} {'calls/tick':>10} {'median us':>10} {'min us':>9} "
          f"{'us/world-tick':>14} {'share':>6}")
    rows = sorted(((k, v) for k, v in t.items() if k != "step (all)"), key=lambda kv: -sum(kv[1]))
    parts = 0.0
    for k, v in rows:
        per_tick = float(np.sum(v)) / ticks
        parts += per_tick
        print(f"{k:<22} {len(v) / ticks:>10.2f} {1e6 * np.median(v):>10.1f} "
              f"{1e6 * np.min(v):>9.1f} {1e6 * per_tick / B:>14.2f} {100 * per_tick / total:>5.1f}%")
    glue = total - parts
    print(f"{'rest (glue, resets)':<22} {'':>10} {'':>10} {'':>9} {1e6 * glue / B:>14.2f} "
          f"{100 * glue / total:>5.1f}%")
    st = t["step (all)"]
    print(f"{'tick (all)':<22} {1.0:>10.2f} {1e6 * np.median(st):>10.1f} {1e6 * np.min(st):>9.1f} "
          f"{1e6 * total / B:>14.2f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--level", default="switches30")
    ap.add_argument("--batch", type=int, default=256)
    ap.add_argument("--ticks", type=int, default=400)
    ap.add_argument("--cull", choices=("on", "off"), default="on")
    ap.add_argument("--both", action="store_true", help="culling on and off, alternating ticks")
    args = ap.parse_args(argv)
    from sim import Batched
    from umbra.game.world.compiled import step as compiled

    culls = (True, False) if args.both else (args.cull == "on",)
    runs = {c: Batched(arena_of(args.level, c), args.batch, use=0.2) for c in culls}
    timers = Timers()
    tables = {c: defaultdict(list) for c in culls}
    undo = install(timers)
    try:
        for c, v in runs.items():          # compile / warm
            timers.into = tables[c]
            for _ in range(5):
                v.tick()
            tables[c].clear()
        for _ in range(args.ticks):
            for c, v in runs.items():
                timers.into = tables[c]
                t0 = CLOCK()
                v.tick()
                tables[c]["step (all)"].append(CLOCK() - t0)
    finally:
        undo()
    del compiled
    B = args.batch
    for c in culls:
        report(tables[c], f"{args.level}, B={B}, {args.ticks} ticks, culling "
               f"{'on' if c else 'off'}", args.ticks, B)
    return 0


if __name__ == "__main__":
    sys.exit(main())

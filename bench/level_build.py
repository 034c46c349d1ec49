"""What a new generated level costs, part by part: the old way against the new, interleaved.

For each of ``--seeds`` new level seeds (never seen before in the process) of
``--difficulty``, builds the level both ways in alternating order and times each part:

old way
    ``draw_level`` (the TOML text), ``load_level_text`` (tomllib and the loader's
    checks), ``Arena.from_level`` with its path finder built at once as it was (the
    walk grid box by box in numpy, and the graph), ``new_batch`` of one world, the
    :class:`Observer` built cell by cell (``shared=False``) and its first observation.
new way
    ``generated_level`` (the draw's level built directly, the geometric checks run),
    ``Arena.from_level`` (the path finder built on first use: not here), ``new_batch``,
    the observer on the shared raster grid and its first observation.

The path finder (``paths``: walk grid and graph) is also shown on its own: inside
``arena`` in the old way, and what a world's first path request adds in the new way
(not in its total: a reset that never asks for a path no longer pays it). Prints the median
(and minimum) per part in ms (``--clock cpu``, the default: the process's CPU time;
``wall``: elapsed) and the old / new ratio of the medians.

Usage: ``python bench/level_build.py [--seeds 50] [--difficulty easy]``
"""

from __future__ import annotations

import argparse
import gc
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from umbra.game.level.generate import draw_level, generated_level, spec  # noqa: E402
from umbra.game.level.loader import load_level_text  # noqa: E402
from umbra.game.level.walkgrid import WalkGrid  # noqa: E402
from umbra.game.rl.observe import Observer  # noqa: E402
from umbra.game.world.arena import Arena  # noqa: E402
from umbra.game.world.pathing import PathFinder  # noqa: E402
from umbra.game.world.update import new_batch  # noqa: E402

PARTS = ("level", "arena", "new_batch", "observer", "observe", "paths")
TOTAL = PARTS[:-1]


CLOCKS = {"cpu": time.process_time, "wall": time.perf_counter}
_now = CLOCKS["cpu"]


def _clock(out: dict, name: str, t0: float) -> float:
    t = _now()
    out[name] = (t - t0) * 1e3
    return t


def old_way(difficulty: str, seed: int) -> dict:
    out, s = {}, spec(seed, difficulty=difficulty)
    path = Path(f"generated/{difficulty}-{seed}.toml")
    t = _now()
    level = load_level_text(draw_level(s, 0), path)
    t = _clock(out, "level", t)
    arena = Arena.from_level(level)
    t0, t = t, _now()
    # The path finder, as Arena.from_level built it then (not kept: the same one).
    grid = WalkGrid.from_level(level, cell=0.25, radius=level.tuning.player_radius,
                               compiled=False)
    PathFinder(grid).precompute_along([g.patrol for g in level.guards])
    t = _clock(out, "paths", t)
    out["arena"] = (t - t0) * 1e3
    batch = new_batch(arena, [1])
    t = _clock(out, "new_batch", t)
    obs = Observer(arena, shared=False)
    t = _clock(out, "observer", t)
    obs.observe(batch)
    _clock(out, "observe", t)
    return out


def new_way(difficulty: str, seed: int) -> dict:
    out, s = {}, spec(seed, difficulty=difficulty)
    path = Path(f"generated/{difficulty}-{seed}.toml")
    t = _now()
    level = generated_level(s, 0, path)
    t = _clock(out, "level", t)
    arena = Arena.from_level(level, patrol_trees=False)
    t = _clock(out, "arena", t)
    batch = new_batch(arena, [1])
    t = _clock(out, "new_batch", t)
    obs = Observer(arena)
    t = _clock(out, "observer", t)
    obs.observe(batch)
    t = _clock(out, "observe", t)
    arena.paths                      # what a world's first path request adds
    _clock(out, "paths", t)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--difficulty", default="easy", choices=("easy", "normal", "hard"))
    ap.add_argument("--clock", default="cpu", choices=tuple(CLOCKS),
                    help="cpu: this process's CPU time (default: on a shared machine a "
                         "part's wall time also counts the slices the scheduler gave "
                         "others); wall: elapsed time")
    args = ap.parse_args(argv)
    global _now
    _now = CLOCKS[args.clock]
    for k in range(5):   # compile and import everything first (seeds not measured)
        old_way(args.difficulty, 10**6 + k)
        new_way(args.difficulty, 10**6 + k)
    runs = {"old": [], "new": []}
    for k in range(args.seeds):
        ways = (("old", old_way), ("new", new_way)) if k % 2 == 0 else \
            (("new", new_way), ("old", old_way))
        for name, way in ways:   # a new seed for each way, so no cache helps either
            gc.collect()         # no collection of the other way's garbage inside a part
            runs[name].append(way(args.difficulty, 2 * k + (name == "new")))
    print(f"{args.difficulty}, {args.seeds} new seeds a way, load average "
          f"{os.getloadavg()[0]:.2f}; ms of {args.clock} time, median (min)")
    print("| part | old | new | old / new |\n|---|---:|---:|---:|")
    for part in PARTS + ("total",):
        med = {}
        for name, rows in runs.items():
            vals = [sum(r[p] for p in TOTAL) if part == "total" else r[part] for r in rows]
            med[name] = (statistics.median(vals), min(vals))
        ratio = med["old"][0] / med["new"][0] if med["new"][0] > 0 else float("inf")
        print(f"| {part} | {med['old'][0]:.2f} ({med['old'][1]:.2f}) | "
              f"{med['new'][0]:.2f} ({med['new'][1]:.2f}) | {ratio:.1f} |")
    print("total: level + arena + new_batch + observer + observe (old: paths inside arena; "
          "new: paths at a world's first path request, not in the total)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

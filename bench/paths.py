"""Guards' path requests: compiled (game/world/compiled/paths.py) against the plain form.

Random (start, goal) pairs on a bundled level are answered by two path finders on the
same walk grid, ``PathFinder(grid, compiled=True)`` and ``compiled=False`` (what
``UMBRA_PATHS=python`` selects), after their trees and kernels are ready; the memo is
bypassed, so each request snaps, walks its tree and string-pulls. Interleaved,
``--rounds`` rounds; prints min / median microseconds a request and the plain /
compiled ratio. Both must answer the same paths (checked).

Usage: ``python bench/paths.py [--level warehouse] [--rounds 5] [--pairs 300]``
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from umbra.game.level import load_level  # noqa: E402
from umbra.game.level.walkgrid import WalkGrid  # noqa: E402
from umbra.game.world.pathing import PathFinder  # noqa: E402
from umbra.paths import resolve_level  # noqa: E402


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--level", default="warehouse")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--pairs", type=int, default=300)
    args = ap.parse_args(argv)
    lv = load_level(resolve_level(args.level))
    grid = WalkGrid.from_level(lv, cell=0.25, radius=0.3)
    rng = np.random.default_rng(0)
    a = rng.uniform(lv.world_min, lv.world_max, (args.pairs, 2))
    b = rng.uniform(lv.world_min, lv.world_max, (args.pairs, 2))
    finders = {"compiled": PathFinder(grid, compiled=True), "plain": PathFinder(grid, compiled=False)}
    answers = {k: [pf.path(p, q) for p, q in zip(a, b)] for k, pf in finders.items()}  # trees, jit
    for x, y in zip(*answers.values()):
        assert (x is None) == (y is None) and (x is None or x.tobytes() == y.tobytes())
    times = {k: [] for k in finders}
    for _ in range(args.rounds):
        for k, pf in finders.items():
            t = time.perf_counter()
            for p, q in zip(a, b):
                pf.path(p, q, memo=False)   # past the memo: the request's own cost
            times[k].append((time.perf_counter() - t) / args.pairs * 1e6)
    for k, v in times.items():
        print(f"{k:<9} min {min(v):8.1f} us   median {statistics.median(v):8.1f} us a request")
    print(f"plain / compiled: {min(times['plain']) / min(times['compiled']):.1f}x (min)")


if __name__ == "__main__":
    main()

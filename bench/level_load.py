"""Level loading time with long patrols: vectorised geometric checks against the per-pair loop.

Two levels from the editing-loop report: the bundled stress level plus one guard with a
300-point patrol, and 100 boxes with a 1,500-point serpentine patrol between them. Each
is loaded with ``check_geometry(method="vectorised")`` (the default) and
``method="loop"`` (the former per-segment, per-footprint Python loop), interleaved,
``--rounds`` rounds; prints min / median wall time and the loop / vectorised ratio.
Both methods must report the same errors (none here).

Usage: ``python bench/level_load.py [--rounds 3]``
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import umbra.game.level.sections as sections  # noqa: E402
from umbra.game.level import load_level_text  # noqa: E402
from umbra.game.level.geometry import check_geometry  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def serpentine(n_points: int, lanes: int = 9) -> np.ndarray:
    """A patrol up and down the lanes x = 10, 20, ..., 90 of a 100 m world."""
    t = np.linspace(0, 1, n_points)
    lane = np.minimum((t * lanes).astype(int), lanes - 1)
    f = t * lanes - lane
    return np.column_stack([10.0 * (lane + 1), np.where(lane % 2 == 0, 2 + 96 * f, 98 - 96 * f)])


def patrol_toml(name: str, pts) -> str:
    body = ", ".join(f"[{x:.4f}, {z:.4f}]" for x, z in pts)
    return f'\n[[guard]]\nname = "{name}"\nmode = "pingpong"\npatrol = [{body}]\n'


def boxes_level(n_points: int = 1500) -> str:
    """100 boxes (2 m, on a 10 m grid) in a 100 m world, one patrol between them."""
    out = ['[level]\nname = "boxes"\n[world]\nmin = [0.0, 0.0]\nmax = [100.0, 100.0]\n'
           '[player]\nstart = [1.0, 1.0]\n[exit]\nmin = [98.0, 98.0]\nmax = [99.5, 99.5]\n']
    for i in range(10):
        for j in range(10):
            x, z = 10 * i + 5, 10 * j + 5
            out.append(f'[[box]]\nname = "b{i}-{j}"\nmin = [{x - 1}.0, 0.0, {z - 1}.0]\n'
                       f'max = [{x + 1}.0, 2.0, {z + 1}.0]\n')
    out.append(patrol_toml("long", serpentine(n_points)))
    return "".join(out)


def stress_level(n_points: int = 300) -> str:
    """The bundled stress level plus one guard walking a circle of ``n_points`` points
    in free floor (found by loading the level and sampling its walk grid)."""
    from umbra.game.level import load_level
    from umbra.game.level.walkgrid import WalkGrid

    text = (ROOT / "levels" / "stress.toml").read_text()
    lv = load_level(ROOT / "levels" / "stress.toml")
    grid = WalkGrid.from_level(lv, cell=0.25, radius=0.35)
    # A patrol along free cells: walk the free cells of the largest component in order.
    lab = grid.labels
    big = np.bincount(lab.ravel())[1:].argmax() + 1
    cells = np.argwhere(lab == big)
    pts = grid.to_world(cells[:: max(1, len(cells) // n_points)][:n_points])
    # Keep only consecutive points whose segment is clear of everything (a valid route).
    keep = [pts[0]]
    for q in pts[1:]:
        if grid.clear_segments([keep[-1]], [q])[0]:
            keep.append(q)
    return text + patrol_toml("bench-patrol", np.array(keep))


def load_with(text: str, method: str) -> float:
    orig = sections.check_geometry
    sections.check_geometry = lambda *a, **k: check_geometry(*a, method=method, **k)
    try:
        t = time.perf_counter()
        load_level_text(text, ROOT / "levels" / "bench.toml")
        return time.perf_counter() - t
    finally:
        sections.check_geometry = orig


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args(argv)
    cases = {"stress + 300-point patrol": stress_level(300),
             "100 boxes + 1,500-point patrol": boxes_level(1500)}
    for name, text in cases.items():
        times = {"vectorised": [], "loop": []}
        for _ in range(args.rounds):
            for method in times:            # interleaved
                times[method].append(load_with(text, method))
        v, lp = times["vectorised"], times["loop"]
        print(f"{name}: vectorised min {min(v) * 1e3:.0f} ms / median "
              f"{statistics.median(v) * 1e3:.0f} ms; loop min {min(lp) * 1e3:.0f} ms / median "
              f"{statistics.median(lp) * 1e3:.0f} ms; loop / vectorised {min(lp) / min(v):.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())

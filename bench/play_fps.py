"""Window frame rate of ``umbra play`` along the planner's route, and the game step's cost.

    python bench/play_fps.py [--levels warehouse] [--presets low,medium,high] [--frames 150]

Everything it needs comes from the repository: for each level the planner's escape is
played headless once (``umbra.game.sim.run_episode(..., record_inputs=True)``, seed 0) and its
input rows saved to a temporary ``.npy``; then ``umbra play LEVEL --replay ROWS
--steps-per-frame 1 --frames N --fps 0 --quality Q --size WxH --log LOG`` runs under
``xvfb-run`` (one 60 Hz game step per drawn frame, at the full window size: ``--fps 0``
turns the adaptive resolution off) and the log's ``fps`` is read: the mean frame rate
over frames 10..N, the number ``umbra play`` prints. The game step is timed headless on
the whole escape's rows (``umbra.game.world.step``, median over 3 passes of the mean per-step
time).

Prints one table; frame rates depend on the machine and its load, so the load average
is printed with it. Not a test: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

SIZES = {"baseline": "960x540", "low": "640x360", "medium": "960x540", "high": "1280x720"}
UMBRA = [sys.executable, "-c", "import sys; from umbra.cli import main; sys.exit(main(sys.argv[1:]))"]


def planner_rows(level: str, out: Path) -> tuple[np.ndarray, str]:
    from umbra.game.sim import run_episode
    from umbra.paths import resolve_level

    r = run_episode(resolve_level(level), "planner", seed=0, record_inputs=True)
    np.save(out, np.asarray(r.inputs))
    return np.asarray(r.inputs), f"{r.status} {r.time:.2f} s"


def step_ms(level: str, rows: np.ndarray, passes: int = 3) -> float:
    from umbra.game.sim.episodes import load_arena
    from umbra.game.world import new_world, step
    from umbra.paths import resolve_level

    arena = load_arena(resolve_level(level))
    per_pass = []
    for _ in range(passes):
        world = new_world(arena, seed=0)
        n = 0
        t = time.perf_counter()
        for row in rows:
            if world.status != "playing":
                break
            world = step(world, row)
            n += 1
        per_pass.append((time.perf_counter() - t) / max(n, 1) * 1e3)
    return float(np.median(per_pass))


def window_fps(level: str, rows_path: Path, preset: str, size: str, frames: int, log: Path) -> float:
    cmd = ["xvfb-run", "-a", "-s", "-screen 0 1280x720x24", *UMBRA, "play", level,
           "--replay", str(rows_path), "--steps-per-frame", "1", "--frames", str(frames),
           "--fps", "0", "--quality", preset, "--size", size, "--log", str(log)]
    env = {k: v for k, v in os.environ.items() if k != "SDL_VIDEODRIVER"}
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=env, timeout=900)
    if p.returncode != 0:
        raise SystemExit(f"umbra play failed ({p.returncode}): {p.stderr.strip()[-400:]}")
    return float(json.loads(log.read_text())["fps"])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", default="warehouse", help="comma-separated level names")
    ap.add_argument("--presets", default="low,medium,high", help="comma-separated presets")
    ap.add_argument("--frames", type=int, default=150)
    args = ap.parse_args(argv)
    if shutil.which("xvfb-run") is None:
        print("bench/play_fps.py: needs xvfb-run (apt-get install xvfb)", file=sys.stderr)
        return 2
    rows_out = []
    with tempfile.TemporaryDirectory() as tmp:
        for level in args.levels.split(","):
            rows_path = Path(tmp) / f"{level}.npy"
            rows, outcome = planner_rows(level, rows_path)
            ms = step_ms(level, rows)
            for preset in args.presets.split(","):
                fps = window_fps(level, rows_path, preset, SIZES[preset], args.frames,
                                 Path(tmp) / f"{level}-{preset}.json")
                rows_out.append((level, preset, SIZES[preset], fps, ms, outcome))
    load = os.getloadavg()[0]
    print(f"umbra play --replay (planner, seed 0) --steps-per-frame 1 --frames {args.frames} "
          f"--fps 0, under xvfb-run; load average {load:.1f}")
    print("\n| level | preset | size | fps | game step ms | planner |")
    print("|---|---|---|---:|---:|---|")
    for level, preset, size, fps, ms, outcome in rows_out:
        print(f"| {level} | {preset} | {size} | {fps:.1f} | {ms:.2f} | {outcome} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

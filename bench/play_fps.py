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

Comparisons and the loop's parts (issue 22):

    python bench/play_fps.py --levels warehouse --presets medium --rounds 3 \
        --variant now:. --variant start:/tmp/umbra-start --variant sync:.:UMBRA_PLAY_PARTS=sync
    python bench/play_fps.py --defaults --levels tutorial --frames 300 --rounds 2 --parts

``--variant LABEL:ROOT[:KEY=VALUE,...]`` runs ``umbra play`` from another checkout
(``ROOT`` on ``PYTHONPATH``; ``git archive REV | tar -x -C DIR`` makes one) and/or with
environment variables set; the variants alternate, round after round (each round
starting one variant later), so each round's load is shared. ``--defaults`` plays ``umbra play LEVEL --frames N`` as a player starts
it (no replay, ``--fps 30``: the adaptive resolution on, no ``--size``) and adds the
settled view's size (the median of the last third of the frames' ``render_size``).
``--parts`` adds a table of the play loop's parts per frame (``parts_ms`` of the log,
:mod:`umbra.game.view.frame_parts`): the median over frames 10..N of each part's wall ms
(and main-thread CPU ms where the variant sets ``UMBRA_PLAY_PARTS=cpu`` or ``sync``).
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


def parse_variant(text: str) -> tuple[str, Path, dict]:
    """``LABEL:ROOT[:KEY=VALUE,...]`` -> (label, root, environment additions)."""
    parts = text.split(":", 2)
    if len(parts) < 2 or not parts[0]:
        raise SystemExit(f"bench/play_fps.py: --variant {text!r}: want LABEL:ROOT[:KEY=VALUE,...]")
    root = (ROOT / parts[1]).resolve() if parts[1] else ROOT
    env = dict(kv.split("=", 1) for kv in parts[2].split(",") if kv) if len(parts) > 2 else {}
    return parts[0], root, env


def play(level: str, rows_path: Path | None, preset: str, size: str, frames: int, log: Path,
         root: Path = ROOT, env_add: dict | None = None) -> dict:
    """One ``umbra play`` under xvfb-run from ``root``; returns its log.

    ``rows_path`` None: the defaults as a player starts them (adaptive resolution on)."""
    if rows_path is None:
        args = ["--frames", str(frames), "--quality", preset]
        screen = "-screen 0 1280x800x24"
    else:
        args = ["--replay", str(rows_path), "--steps-per-frame", "1", "--frames", str(frames),
                "--fps", "0", "--quality", preset, "--size", size]
        screen = "-screen 0 1280x720x24"
    cmd = ["xvfb-run", "-a", "-s", screen, *UMBRA, "play", level, *args, "--log", str(log)]
    env = {k: v for k, v in os.environ.items() if k != "SDL_VIDEODRIVER"}
    env.update({"PYTHONPATH": str(root), **(env_add or {})})
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=root, env=env, timeout=900)
    if p.returncode != 0:
        raise SystemExit(f"umbra play failed ({p.returncode}): {p.stderr.strip()[-400:]}")
    return json.loads(log.read_text())


def window_fps(level: str, rows_path: Path, preset: str, size: str, frames: int, log: Path) -> float:
    """The replay's mean frame rate at the full window size (``--fps 0``)."""
    return float(play(level, rows_path, preset, size, frames, log)["fps"])


def settled_size(log: dict) -> str:
    """The median ``render_size`` of the last third of the frames, ``WxH``."""
    sizes = [f["render_size"] for f in log["frames"]][-max(1, len(log["frames"]) // 3):]
    w, h = sorted(sizes, key=lambda s: s[0] * s[1])[len(sizes) // 2]
    return f"{w}x{h}"


def part_medians(log: dict, clock: str = "wall", skip: int = 10) -> dict:
    """The median ms of each part of the loop over frames ``skip``.. (empty if not logged)."""
    frames = [f["parts_ms"][clock] for f in log["frames"][skip:]
              if clock in f.get("parts_ms", {})]
    if not frames:
        return {}
    names = list(dict.fromkeys(k for f in frames for k in f))
    out = {k: float(np.median([f.get(k, 0.0) for f in frames])) for k in names}
    out["frame"] = float(np.median([f["frame_ms"] for f in log["frames"][skip:]]))
    return out


def print_parts(runs: list) -> None:
    """One row per (level, variant, round, clock): each part's median ms."""
    rows = [(r, clock, part_medians(r["log"], clock)) for r in runs for clock in ("wall", "cpu")]
    rows = [(r, c, m) for r, c, m in rows if m]
    if not rows:
        return
    names = list(dict.fromkeys(k for _, _, m in rows for k in m))
    print("\nper frame, median over frames 10..N, ms (frame: the loop's frame_ms, wall):")
    print("\n| level | variant | round | clock | " + " | ".join(names) + " |")
    print("|---|---|---:|---|" + "---:|" * len(names))
    for r, clock, m in rows:
        cells = " | ".join(f"{m[k]:.2f}" if k in m else "" for k in names)
        print(f"| {r['level']} | {r['label']} | {r['round']} | {clock} | {cells} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", default="warehouse", help="comma-separated level names")
    ap.add_argument("--presets", default="low,medium,high", help="comma-separated presets")
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--rounds", type=int, default=1, help="rounds of all variants, interleaved")
    ap.add_argument("--variant", action="append", default=None, metavar="LABEL:ROOT[:K=V,...]",
                    help="a checkout and/or environment to compare (repeat; default: this one)")
    ap.add_argument("--defaults", action="store_true",
                    help="umbra play LEVEL --frames N as a player starts it (adaptive on)")
    ap.add_argument("--parts", action="store_true", help="also the loop's parts per frame")
    args = ap.parse_args(argv)
    if shutil.which("xvfb-run") is None:
        print("bench/play_fps.py: needs xvfb-run (apt-get install xvfb)", file=sys.stderr)
        return 2
    variants = [parse_variant(v) for v in (args.variant or ["now:."])]
    runs, loads = [], [os.getloadavg()[0]]
    with tempfile.TemporaryDirectory() as tmp:
        for level in args.levels.split(","):
            rows_path = Path(tmp) / f"{level}.npy"
            rows, outcome = planner_rows(level, rows_path)
            ms = step_ms(level, rows)
            for preset in args.presets.split(","):
                for rnd in range(1, args.rounds + 1):
                    k = (rnd - 1) % len(variants)     # each round starts one variant later
                    for label, root, env in variants[k:] + variants[:k]:
                        log = play(level, None if args.defaults else rows_path, preset,
                                   SIZES[preset], args.frames,
                                   Path(tmp) / f"{level}-{preset}-{label}.json", root, env)
                        runs.append({"level": level, "preset": preset, "label": label,
                                     "round": rnd, "log": log, "ms": ms, "outcome": outcome,
                                     "load": os.getloadavg()[0]})
    loads.append(os.getloadavg()[0])
    what = ("--frames {0} (defaults: adaptive resolution at 30 fps)" if args.defaults else
            "--replay (planner, seed 0) --steps-per-frame 1 --frames {0} --fps 0")
    print(f"umbra play {what.format(args.frames)}, under xvfb-run; load average "
          f"{loads[0]:.1f} at start, {loads[1]:.1f} at end")
    print("\n| level | preset | variant | round | load | size | view | fps | game step ms | planner |")
    print("|---|---|---|---:|---:|---|---|---:|---:|---|")
    for r in runs:
        log = r["log"]
        print(f"| {r['level']} | {r['preset']} | {r['label']} | {r['round']} | {r['load']:.1f} | "
              f"{'x'.join(map(str, log['size']))} | {settled_size(log)} | {log['fps']:.1f} | "
              f"{r['ms']:.2f} | {r['outcome']} |")
    if args.parts:
        print_parts(runs)
    return 0


if __name__ == "__main__":
    sys.exit(main())

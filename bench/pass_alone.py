"""Single passes of a frame timed alone, presets interleaved: a finer view than ``frame.py``.

    python bench/pass_alone.py [--presets medium_s6 medium] [--passes gbuffer resolve]
                               [--rounds 15] [--size 960x540] [--level warehouse]
                               [--no-shadow-cache]

For each preset (``bench/frame.py``'s ``SETTINGS``: the presets and its variants), one
renderer draws the level's default view (static camera, four frames: shadow cache and
temporal history warm); then, ``--rounds`` times, each named pass of each renderer runs
once more by itself (``Pass.execute`` on that frame's view, the GL finished before and
after), the presets in rotating order, and the process CPU time (llvmpipe's threads
included) and the wall time of each run are kept. The first round is a warm-up. Prints
min / median per pass and preset, and the load average at the start and the end.
``--no-shadow-cache``: every preset with ``shadow_cache`` off, so the shadow pass draws
every visible light's map each time (as for lights that move) instead of reusing them.

One execution per finish on purpose: llvmpipe drops the earlier of two opaque
full-screen draws into a framebuffer without a depth buffer when nothing reads between
them (it resets the tiles' command bins), so timing several draws of one pass per
finish would count only the last.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from frame import SETTINGS  # noqa: E402

from umbra.engine.gl.context import create_headless  # noqa: E402
from umbra.engine.gl.renderer import standard_renderer  # noqa: E402
from umbra.game.level import load_level  # noqa: E402
from umbra.game.view.scene import build_frame, default_camera  # noqa: E402
from umbra.paths import resolve_level  # noqa: E402


def run_once(ctx, p, frame, view) -> tuple[float, float]:
    """(CPU ms, wall ms) of one execution of pass ``p``, the GL finished around it."""
    ctx.finish()
    c0, w0 = time.process_time(), time.perf_counter()
    p.execute(frame, view)
    ctx.finish()
    return (time.process_time() - c0) * 1e3, (time.perf_counter() - w0) * 1e3


def measure(ctx, names, passes, size, rounds: int, level_name: str, shadow_cache: bool = True) -> dict:
    """{(preset, pass): [(cpu ms, wall ms), ...]} over the rounds after the first."""
    level = load_level(resolve_level(level_name))
    frame = build_frame(level, default_camera(level, side="north"), 0.0)
    rs = {n: standard_renderer(ctx, SETTINGS[n].with_(width=size[0], height=size[1],
                                                      **({} if shadow_cache else {"shadow_cache": False})))
          for n in names}
    views = {}
    for n, r in rs.items():
        for _ in range(4):
            views[n] = r.render(frame)
    out = {(n, p): [] for n in names for p in passes}
    for k in range(rounds):
        order = names[k % len(names):] + names[:k % len(names)]
        for n in order:
            for p in passes:
                t = run_once(ctx, rs[n].get(p), frame, views[n])
                if k:
                    out[(n, p)].append(t)
    for r in rs.values():
        r.release()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--presets", nargs="+", default=["medium_s6", "medium"], choices=sorted(SETTINGS))
    ap.add_argument("--passes", nargs="+", default=["gbuffer", "resolve"])
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--size", default="960x540")
    ap.add_argument("--level", default="warehouse")
    ap.add_argument("--no-shadow-cache", action="store_true",
                    help="shadow_cache off: the shadow pass redraws every map")
    args = ap.parse_args(argv)
    size = tuple(int(v) for v in args.size.lower().split("x"))
    ctx = create_headless()
    print(f"{ctx.info['GL_RENDERER']}, {args.size}, {args.level}, {args.rounds - 1} rounds, "
          f"{'shadow cache off, ' if args.no_shadow_cache else ''}"
          f"load average {os.getloadavg()[0]:.2f} at start", file=sys.stderr)
    res = measure(ctx, list(args.presets), list(args.passes), size, args.rounds, args.level,
                  shadow_cache=not args.no_shadow_cache)
    print("| pass | preset | CPU ms, min / median | wall ms, min / median |")
    print("|---|---|---:|---:|")
    for p in args.passes:
        for n in args.presets:
            cpu, wall = zip(*res[(n, p)])
            print(f"| {p} | {n} | {min(cpu):.2f} / {statistics.median(cpu):.2f} | "
                  f"{min(wall):.2f} / {statistics.median(wall):.2f} |")
    print(f"load average {os.getloadavg()[0]:.2f} at end", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

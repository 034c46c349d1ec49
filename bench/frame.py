"""Frame time per pass at 960x540, with and without the shadow-map cache.

    python bench/frame.py [--runs 7] [--size 960x540] [--levels warehouse courtyard stress]
                          [--clock wall|gpu]

One full frame of the standard pipeline (with the volumetric pass) from each level's
default camera, default ``RenderSettings``; wall clock per pass around ``ctx.finish()``
(``Renderer.render(timed=True)``), median of ``--runs`` after one warm-up frame
(shader compilation, uploads). Four rows per level:

- ``no cache``: ``shadow_cache=False``, the same frame again (every visible map drawn,
  the behaviour before the cache);
- ``cache, first``: the cache emptied (``ShadowPass.invalidate``) before each frame,
  i.e. the first frame after a level load or a cut;
- ``cache, static``: the same frame again, cache warm (nothing moved: no map drawn);
- ``cache, moving``: consecutive frames 1/30 s apart with the guards walking their
  patrols (``build_frame(level, camera, t)``): guards' lamps re-render, and so does a
  static lamp whose frustum a walking guard's body is in.

``maps`` is the median number of shadow maps drawn per frame.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from engine.gl.context import create_headless  # noqa: E402
from engine.gl.renderer import standard_renderer  # noqa: E402
from engine.gl.settings import RenderSettings  # noqa: E402
from game.level import load_level  # noqa: E402
from game.scene import build_frame, default_camera  # noqa: E402
from umbra.paths import resolve_level  # noqa: E402

PASSES = ("shadow", "gbuffer", "ao", "blur", "spotlights", "volumetric", "resolve")
MODES = ("no cache", "cache, first", "cache, static", "cache, moving")


def measure(ctx, name: str, size, runs: int, mode: str, t0: float = 0.0, clock: str = "wall") -> dict:
    level = load_level(resolve_level(name))
    cam = default_camera(level)
    settings = RenderSettings(width=size[0], height=size[1], shadow_cache=mode != "no cache")
    r = standard_renderer(ctx, settings)
    shadow = r.get("shadow")
    frames = [build_frame(level, cam, t0 + k / 30.0) for k in range(runs + 1)] \
        if mode == "cache, moving" else [build_frame(level, cam, t0)] * (runs + 1)
    r.render(frames[0])   # warm-up
    per: dict[str, list] = {}
    totals, maps = [], []
    for fr in frames[1:]:
        if mode == "cache, first":
            shadow.invalidate()
        ctx.finish()
        t = time.perf_counter()
        r.render(fr, timed=clock)
        totals.append(time.perf_counter() - t)
        maps.append(shadow.last_renders)
        for k, v in r.pass_times.items():
            per.setdefault(k, []).append(v)
    out = {k: statistics.median(v) for k, v in per.items()}
    out["total"] = statistics.median(totals)
    out["lights"] = len(r.last_view.lights)
    out["maps"] = statistics.median(maps)
    r.release()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--size", default="960x540")
    ap.add_argument("--levels", nargs="+", default=["warehouse", "courtyard", "stress"])
    ap.add_argument("--clock", choices=("wall", "gpu"), default="wall",
                    help="per-pass clock: wall (around ctx.finish(); llvmpipe) or gpu "
                         "(GL timer queries; only meaningful on a real GPU)")
    args = ap.parse_args(argv)
    size = tuple(int(x) for x in args.size.lower().split("x"))
    ctx = create_headless()
    load = os.getloadavg()[0]
    print(f"{ctx.info['GL_RENDERER']}, {args.size}, median of {args.runs}, {args.clock} clock, "
          f"load average {load:.2f} at start", file=sys.stderr)
    cols = [p for p in PASSES]
    print("| level | frame | lights | maps | " + " | ".join(cols) + " | total |")
    print("|---|---|---:|---:|" + "---:|" * len(cols) + "---:|")
    for name in args.levels:
        for mode in MODES:
            m = measure(ctx, name, size, args.runs, mode, clock=args.clock)
            cells = [f"{m[c] * 1e3:.1f}" if c in m else "-" for c in cols]
            print(f"| {name} | {mode} | {m['lights']} | {m['maps']:g} | " + " | ".join(cells)
                  + f" | {m['total'] * 1e3:.1f} |", flush=True)
    print(f"load average {os.getloadavg()[0]:.2f} at end", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

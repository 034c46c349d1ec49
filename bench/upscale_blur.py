"""The AO blur while upscaled, alone: the separable pair (radius 2) against one 2D draw.

    python bench/upscale_blur.py [--rounds 9] [--sizes 336x192,624x352,672x384]

For each 3D view size, two ``medium`` renderers of the warehouse's default view (output
960x540, so the blur runs): ``ao_upscale_blur=2, ao_upscale_blur_2d=False`` (before) and
the preset (one draw at radius 1). Each round renders a frame with each, then times the
blur pass alone, 10 executions between ``ctx.finish()`` calls, on the process CPU clock
(all of llvmpipe's threads), the two interleaved. Prints min / median ms and the ratio
of the medians, with the load average. Not a test: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from umbra.engine.gl.context import create_headless  # noqa: E402
from umbra.engine.gl.renderer import standard_renderer  # noqa: E402
from umbra.engine.gl.settings import PRESETS  # noqa: E402
from umbra.game.level import load_level  # noqa: E402
from umbra.game.view.scene import build_frame, default_camera  # noqa: E402
from umbra.paths import resolve_level  # noqa: E402

REPEATS = 10


def blur_times(ctx, frame, size, rounds: int) -> dict:
    """CPU ms of one blur execution per round, for the separable pair and the 2D draw."""
    m = PRESETS["medium"].with_(width=size[0], height=size[1])
    configs = {"separable r 2": m.with_(ao_upscale_blur=2, ao_upscale_blur_2d=False),
               "2D r 1": m}
    renderers = {}
    for name, s in configs.items():
        r = standard_renderer(ctx, s)
        r.output_size = (960, 540)
        for _ in range(3):
            r.render(frame)
        renderers[name] = r
    times = {name: [] for name in renderers}
    try:
        for _ in range(rounds):
            for name, r in renderers.items():
                r.render(frame)
                blur = r.get("blur")
                ctx.finish()
                t = time.process_time()
                for _ in range(REPEATS):
                    blur.execute(frame, r.last_view)
                ctx.finish()
                times[name].append((time.process_time() - t) / REPEATS * 1e3)
    finally:
        for r in renderers.values():
            r.release()
    return times


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--sizes", default="336x192,624x352,672x384")
    args = ap.parse_args(argv)
    ctx = create_headless()
    level = load_level(resolve_level("warehouse"))
    frame = build_frame(level, default_camera(level, side="north"), 0.0)
    print(f"load average {os.getloadavg()[0]:.1f} at start; CPU ms, min / median of {args.rounds}")
    print("| view | separable, r 2 | one 2D draw, r 1 | median ratio |\n|---|---:|---:|---:|")
    for text in args.sizes.split(","):
        size = tuple(int(v) for v in text.split("x"))
        t = blur_times(ctx, frame, size, args.rounds)
        a, b = t["separable r 2"], t["2D r 1"]
        print(f"| {text} | {min(a):.2f} / {np.median(a):.2f} | {min(b):.2f} / {np.median(b):.2f} | "
              f"{np.median(b) / np.median(a):.2f} |")
    print(f"load average {os.getloadavg()[0]:.1f} at end")
    return 0


if __name__ == "__main__":
    sys.exit(main())

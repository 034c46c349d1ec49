"""The play loop's variants alternating in one window, a block of frames each.

    xvfb-run -a -s "-screen 0 1280x800x24" python bench/play_loop.py [--level tutorial]
        [--view 640x368] [--window 960x540] [--blocks 12] [--block 24] [--variants now,...]

One :class:`umbra.game.view.session.Session` (``medium``, the planner's escape replayed
one step per frame, so the camera follows a moving player and the guards walk) draws the
3D view at ``--view`` into a ``--window``-sized window, as ``umbra play`` does at that
adaptive scale. The variants take turns every ``--block`` frames (the first 3 frames of
each block are not counted: they pay for the switch), ``--blocks`` blocks each, so the
machine's load, which moves by more than these changes on a shared 2-core machine, is
the same for all of them. Printed per variant: the median wall ms of a frame (start to
start), its ratio to the first variant's, and the median of each part of the loop
(``parts_ms``, :mod:`umbra.game.view.frame_parts`).

Variants (each is "now" with one thing put back as it was):

- ``now``: as the game plays;
- ``no overlap``: each frame prepared at its start (``Session.overlap`` False), not
  between its flush and its flip;
- ``sharp always``: the window pass sharp at every upscale (``upscale_sharp_from`` 1);
- ``copy``: a view at window size drawn into ``final`` and copied to the window
  (``Session.present`` False; only differs with ``--view`` equal to ``--window``);
- ``no albedo_in_depth``, ``no shadow_cull``: the 3D view drawn by a second renderer
  whose settings have that ``RenderSettings`` field off (issue 22, session 8); each of
  these renderers keeps its own shadow cache and history, so the first frames of its
  blocks (not counted) redraw what changed while it waited.

Not a test: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

VARIANTS = ("now", "no overlap", "sharp always", "copy", "no albedo_in_depth", "no shadow_cull")
#: The variants drawn by a renderer of their own: the ``RenderSettings`` field put back.
SETTING_VARIANTS = {"no albedo_in_depth": "albedo_in_depth", "no shadow_cull": "shadow_cull"}


def apply(session, variant: str, sharp_from: float, renderers: dict) -> None:
    """Put ``session`` in ``variant``'s state (``renderers``: each variant's renderer,
    made when first needed at the size of ``now``'s)."""
    if variant not in renderers:
        from umbra.engine.gl.renderer import standard_renderer

        now = renderers["now"]
        field = SETTING_VARIANTS[variant]
        r = standard_renderer(session.ctx, now.settings.with_(**{field: False}))
        r.resize(*now.size)
        renderers[variant] = r
    session.renderer = renderers[variant]
    session.renderer.output_size = renderers["now"].output_size
    session.overlap = variant != "no overlap"
    session.present = variant != "copy"
    session.renderer.upscaler.sharp_from = 1.0 if variant == "sharp always" else sharp_from


def open_session(level: str, view, window, rows):
    from umbra.engine.gl.adaptive import AdaptiveScale
    from umbra.engine.gl.settings import PRESETS
    from umbra.game.level import load_level
    from umbra.game.view.level_hooks import solo_hooks
    from umbra.game.view.session import PlayOptions, Session
    from umbra.game.view.window import open_window
    from umbra.game.world import Arena
    from umbra.paths import resolve_level

    path = resolve_level(level)
    opts = PlayOptions(level_path=path, quality="medium", size=window, replay=rows,
                       steps_per_frame=1, fps=0.0)
    win = open_window(window, "play loop")
    settings = PRESETS["medium"].with_(width=window[0], height=window[1])
    session = Session(opts, win, settings, Arena.from_level(load_level(path)), solo_hooks(path))
    scale = view[0] / window[0]
    session.adaptive = AdaptiveScale(0.0, start=scale)        # a fixed scale: no adaptation
    session.renderer.resize(*view)
    return session


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--level", default="tutorial")
    ap.add_argument("--view", default="640x368")
    ap.add_argument("--window", default="960x540")
    ap.add_argument("--blocks", type=int, default=12, help="blocks of frames per variant")
    ap.add_argument("--block", type=int, default=24, help="frames per block")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    args = ap.parse_args(argv)
    view = tuple(int(v) for v in args.view.split("x"))
    window = tuple(int(v) for v in args.window.split("x"))
    variants = args.variants.split(",")
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown:
        raise SystemExit(f"bench/play_loop.py: unknown variants {unknown}; known: {VARIANTS}")
    from umbra.game.sim import run_episode
    from umbra.game.world import warm_up
    from umbra.paths import resolve_level

    warm_up()
    rows = np.asarray(run_episode(resolve_level(args.level), "planner", seed=0,
                                  record_inputs=True).inputs)
    session = open_session(args.level, view, window, rows)
    sharp_from = session.renderer.upscaler.sharp_from
    renderers = {"now": session.renderer}
    load0 = os.getloadavg()[0]
    frames = {v: [] for v in variants}
    try:
        for v in variants:                      # warm-up: programs, shadow maps, history
            apply(session, v, sharp_from, renderers)
            for _ in range(6):
                session.frame()
        for b in range(args.blocks * len(variants)):
            v = variants[b % len(variants)]
            apply(session, v, sharp_from, renderers)
            for k in range(args.block):
                session.frame()
                if k >= 3:
                    frames[v].append(session.frames_log[-1])
    finally:
        session.renderer = renderers["now"]
        for v, r in renderers.items():
            if v != "now":
                r.release()
        session.close()
    print(f"play loop, {args.level} replayed (planner), 3D view {view[0]}x{view[1]} in a "
          f"{window[0]}x{window[1]} window, medium; {args.blocks} blocks of {args.block} frames "
          f"per variant, alternating; load average {load0:.1f} at start, "
          f"{os.getloadavg()[0]:.1f} at end\n")
    names = list(dict.fromkeys(k for v in variants for f in frames[v] for k in f["parts_ms"]["wall"]))
    base = statistics.median(f["frame_ms"] for f in frames[variants[0]])
    print("| variant | frame ms | x first | " + " | ".join(names) + " |")
    print("|---|---:|---:|" + "---:|" * len(names))
    for v in variants:
        fr = frames[v]
        ms = statistics.median(f["frame_ms"] for f in fr)
        cells = " | ".join(f"{statistics.median(f['parts_ms']['wall'].get(n, 0.0) for f in fr):.2f}"
                           for n in names)
        print(f"| {v} | {ms:.2f} | {ms / base:.3f} | {cells} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

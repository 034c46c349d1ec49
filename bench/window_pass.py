"""The window pass alone: the upscale's variants and the flip, interleaved.

    python bench/window_pass.py [--view 336x192] [--size 960x540] [--rounds 12]
    xvfb-run -a -s "-screen 0 1280x800x24" python bench/window_pass.py --window

Draws a 3D view (the warehouse's default view, ``medium``, rendered once at ``--view``)
into a window-sized framebuffer with each :class:`umbra.engine.gl.upscale.Upscaler`
variant: ``sharp`` and ``stretch``, each with the source position from an interpolated
varying (``UPSCALE_VARYING``, the default) and from ``gl_FragCoord`` (the way before);
10 draws a round, the variants in rotating order, ``--rounds`` rounds (the first two
are warm-up), process CPU ms per draw around ``ctx.finish()`` (all of llvmpipe's
threads), min / median. ``--window``: into a pygame OpenGL window instead (run under
Xvfb), and the flip timed after a finished frame: this process's wall and CPU time
and, when the display is an Xvfb found in ``/proc``, the X server's CPU time per flip.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

VARIANTS = (("sharp", True), ("sharp", False), ("stretch", True), ("stretch", False))


def open_context(window: bool, size):
    """(ctx, target framebuffer, flip or None)."""
    if not window:
        from umbra.engine.gl.context import create_headless

        ctx = create_headless()
        return ctx, ctx.simple_framebuffer(size), None
    import pygame

    from umbra.game.view.window import open_window

    win = open_window(size, "window pass")
    return win.ctx, win.ctx.screen, pygame.display.flip


def view_texture(ctx, view):
    """The warehouse's default view at ``view`` (the renderer, kept alive, and its final)."""
    from umbra.engine.gl.renderer import standard_renderer
    from umbra.engine.gl.settings import PRESETS
    from umbra.game.level import load_level
    from umbra.game.view.scene import build_frame, default_camera
    from umbra.paths import resolve_level

    level = load_level(resolve_level("warehouse"))
    cam = default_camera(level, side="north")
    r = standard_renderer(ctx, PRESETS["medium"].with_(width=view[0], height=view[1]))
    for k in range(4):
        r.render(build_frame(level, cam, k / 30.0))
    return r, r.targets.get("final")


def xvfb_cpu():
    """A function giving the CPU seconds of the display's Xvfb so far, or None."""
    disp = os.environ.get("DISPLAY", "").encode()
    for p in os.listdir("/proc"):
        if not p.isdigit():
            continue
        try:
            cmd = Path(f"/proc/{p}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if disp and cmd and cmd[0].endswith(b"Xvfb") and disp in cmd:
            def cpu(pid=p):
                f = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
                return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")
            return cpu
    return None


def time_flip(ctx, fbo, flip, n=200) -> dict:
    """Per frame: a clear and a finish, then the flip (this process's wall and CPU, Xvfb's CPU)."""
    xcpu = xvfb_cpu()
    out = {}
    for label, do_flip in (("no flip", False), ("flip", True)) * 2:
        x0 = xcpu() if xcpu else 0.0
        c0, w0 = time.process_time(), time.perf_counter()
        for k in range(n):
            fbo.use()
            fbo.clear(0.2, 0.3, k / n, 1.0)
            ctx.finish()
            if do_flip:
                flip()
        ctx.finish()
        out[label] = ((time.perf_counter() - w0) / n * 1e3, (time.process_time() - c0) / n * 1e3,
                      ((xcpu() - x0) / n * 1e3) if xcpu else float("nan"))
    return out


def main(argv=None) -> int:
    from umbra.engine.gl.upscale import Upscaler

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--view", default="336x192")
    ap.add_argument("--size", default="960x540")
    ap.add_argument("--rounds", type=int, default=12)
    ap.add_argument("--window", action="store_true", help="a pygame window (under Xvfb), and the flip")
    args = ap.parse_args(argv)
    view = tuple(int(v) for v in args.view.lower().split("x"))
    size = tuple(int(v) for v in args.size.lower().split("x"))
    ctx, fbo, flip = open_context(args.window, size)
    r, src = view_texture(ctx, view)
    ups = {v: Upscaler(ctx, v[0], varying=v[1]) for v in VARIANTS}
    times = {v: [] for v in VARIANTS}
    keys = list(VARIANTS)
    print(f"{ctx.info['GL_RENDERER']}, view {args.view} into {args.size}, load average "
          f"{os.getloadavg()[0]:.2f} at start", file=sys.stderr)
    for k in range(args.rounds):
        for v in keys[k % len(keys):] + keys[:k % len(keys)]:
            ctx.finish()
            c0 = time.process_time()
            for _ in range(10):
                ups[v].draw(fbo, src)
            ctx.finish()
            if k >= 2:
                times[v].append((time.process_time() - c0) / 10 * 1e3)
    print("| upscale | source position | CPU ms per draw, min / median |")
    print("|---|---|---:|")
    for (setting, varying), ts in times.items():
        print(f"| {setting} | {'varying' if varying else 'gl_FragCoord'} | {min(ts):.2f} / {statistics.median(ts):.2f} |")
    if flip is not None:
        res = time_flip(ctx, fbo, flip)
        print("\n| frame | wall ms | this process CPU ms | Xvfb CPU ms |")
        print("|---|---:|---:|---:|")
        for label, (w, c, x) in res.items():
            print(f"| clear + finish, {label} | {w:.2f} | {c:.2f} | {x:.2f} |")
    print(f"load average {os.getloadavg()[0]:.2f} at end", file=sys.stderr)
    for u in ups.values():
        u.release()
    r.release()
    return 0


if __name__ == "__main__":
    sys.exit(main())

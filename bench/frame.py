"""Frame time and error of the render presets against ``baseline``, interleaved in one run.

    python bench/frame.py [presets] [--presets baseline low medium high] [--levels warehouse]
                          [--runs 7] [--size 960x540] [--moving 60] [--clock wall|cpu|gpu]
    python bench/frame.py cache [--runs 7] [--levels warehouse courtyard stress]
    python bench/frame.py split [--runs 5]
    python bench/frame.py fixed [--runs 9] [--size 960x540] [--presets medium] [--clock cpu]
    python bench/frame.py picture --views 672x384 --out docs/img/settled-before-after.png
    python bench/frame.py threads [--runs 60] [--presets medium]

``presets`` (default): for each level, one renderer per preset (``PRESETS``, and the
settings of :data:`VARIANTS`, at
``--size``), all alive at once, and

1. **time**: ``--runs`` rounds; in each round every preset renders the level's default
   view once more (static camera, shadow cache and temporal history warm), in a rotating
   order, timed per pass (wall clock around ``ctx.finish()``, ``Renderer.render(timed=True)``)
   and in total; the table gives medians, and the ratio of each preset's median total
   to ``baseline``'s from the same rounds;
2. **static error**: a fresh history (``Renderer.reset_history``), then the same frame
   16 times; mean absolute error of ``final`` over pixels and channels (0-255) after 1,
   4, 8 and 16 frames against a converged reference;
3. **moving error**: ``--moving`` frames 1/30 s apart with the camera panning along
   its right axis (5 cm per frame, towards its target, a slow turn) and the guards
   walking their patrols; mean over the frames of the MAE against the reference of
   each frame, and the median frame time over the sequence (shadow maps re-render);
4. **NaN/Inf** in every target after each static frame and each moving frame.

The reference of a preset is the same preset with every approximation converged:
full resolution (``effects_scale=1``), AO s = 512 unblurred, volumetric 512 steps at
full resolution with no cross filter, no temporal accumulation, no FXAA, the exact sRGB
curve; its shading
model (``ambient_hemi``) is the preset's own, so presets that change the model are
measured against their own model.

``cache``: the shadow-map cache table (no cache / first / static / moving frames).

``fixed``: the frame of ``umbra play`` at the adaptive resolution's smallest scale, part
by part: each render pass, the upscale into a window-sized framebuffer, painting the HUD
Surface and bringing it to the window (wall clock around ``ctx.finish()`` for each). The
game world steps with no input (guards walk, so their lamps move and re-render), seen
from the level's default camera, one step per frame. Each preset runs four times
(:func:`fixed_configs`), in rotating order within each round: ``before`` (``shadow_fit``
0, the HUD uploaded and blended whole, the bilinear stretch), ``stretch`` (the tiled HUD
blended after the bilinear stretch, no AO blur: the state before the sharp upscale),
``start 5`` (the state at the fifth session's start, :data:`SESSION5_START`: the sharp
upscale's position from gl_FragCoord, the HUD Surface copied each frame) and as itself
(the sharp upscale writing every pixel, so no clear; the AO blurred while upscaled; the
HUD Surface read in place); ``before`` and ``stretch`` have :data:`SESSION5_START` too;
each is timed at the
smallest scale and at twice its side (with the smallest scale's upscale mode: at twice
the side ``upscale_sharp_from`` would stretch), and the *fixed* cost of a part is the
intercept of its time against pixel count (``(4 t_small - t_large) / 3``): what does not
shrink with the view.

``picture``: the warehouse's default view at ``--presets``' first preset, the guards
walking for 12 frames, rendered at each of ``--views`` before (``upscale`` "stretch",
``ao_upscale_blur`` 0: the bilinear stretch of issue 22's start) and after (the preset:
the sharp upscale from ``upscale_sharp_from`` on, the stretch below it, the AO blurred
while upscaled), each brought to the window ``--size``
as the game shows it (``Renderer.blit``), side by side in one PNG (``--out``);
``--reference`` adds the view rendered at the window's size.

``threads``: the play frame at the smallest scale as the game draws it (no finish
between passes; the HUD read in place), ``--runs`` frames after a warm-up: per frame the
wall time, the process's CPU time (llvmpipe's threads included) and the main thread's
(``time.thread_time``: Python and the driver's work on the calling thread), and the
main thread's CPU per part (each pass's ``execute``, the rest of ``Renderer.render``, the
window pass, painting the HUD, bringing it to the window, the world step).

``split``: where ``baseline``'s volumetric and AO time goes: the march and the cross
filter timed apart, at ``vl_steps`` 12 and 2 and with ``vl_filter`` 0, and the AO and
blur passes (median of ``--runs``, after a warm-up frame).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from umbra.engine.frame import Camera  # noqa: E402
from umbra.engine.gl.context import create_headless  # noqa: E402
from umbra.engine.gl.renderer import standard_renderer  # noqa: E402
from umbra.engine.gl.settings import PRESETS, RenderSettings  # noqa: E402
from umbra.game.level import load_level  # noqa: E402
from umbra.game.view.scene import build_frame, default_camera  # noqa: E402
from umbra.paths import resolve_level  # noqa: E402

#: Settings that are not presets, measured beside them: ``medium_before`` is ``medium``
#: with the statistics targets, the exact sRGB curve and the upsample's plane fit
#: (issue 22, before ``stats``, ``fast_srgb`` and ``upsample_normals`` changed in the
#: presets); ``medium_stats`` is ``medium`` with the statistics targets alone;
#: ``medium_s4`` is ``medium`` as it was at the end of issue 22's session 4 (no
#: ``ao_fresh_frames``, ``hemi_in_albedo``, ``vl_skip_unlit``, ``temporal_same_view`` or
#: ``temporal_frames_moving``); ``medium_s5`` is ``medium`` as it was at the end of
#: session 5 (no ``shadow_gather``, ``direct_scale`` 1, no ``gbuffer_flat``,
#: ``vl_unlit_from_ao`` or ``ao_straight``); ``medium_s6`` is ``medium`` as it was at the
#: end of session 6 (no ``upsample_nearest_depth``, ``gbuffer_one_clear``,
#: ``ao_spiral_step`` or ``gbuffer_cull``), which the earlier ones lack too; ``medium_s7``
#: is ``medium`` as it was at the end of session 7 (no ``albedo_in_depth`` or ``shadow_cull``).
S6 = dict(upsample_nearest_depth=False, gbuffer_one_clear=False, ao_spiral_step=False,
          gbuffer_cull=False)
S7 = dict(albedo_in_depth=False, shadow_cull=False)
VARIANTS = {
    "medium_s7": PRESETS["medium"].with_(**S7),
    "medium_s6": PRESETS["medium"].with_(**S6, **S7),
    "medium_s5": PRESETS["medium"].with_(shadow_gather=False, direct_scale=1, gbuffer_flat=False,
                                         vl_unlit_from_ao=False, ao_straight=False, **S6, **S7),
    "medium_s4": PRESETS["medium"].with_(ao_fresh_frames=1, hemi_in_albedo=False, vl_skip_unlit=False,
                                         temporal_same_view=False, temporal_frames_moving=0,
                                         shadow_gather=False, direct_scale=1, gbuffer_flat=False,
                                         vl_unlit_from_ao=False, ao_straight=False, **S6, **S7),
    "medium_before": PRESETS["medium"].with_(stats=True, fast_srgb=False, upsample_normals=True),
    "medium_stats": PRESETS["medium"].with_(stats=True),
}
SETTINGS = {**PRESETS, **VARIANTS}

PASSES = ("shadow", "gbuffer", "ao", "blur", "spotlights", "volumetric", "resolve", "fxaa")
MODES = ("no cache", "cache, first", "cache, static", "cache, moving")
STATIC_FRAMES = (1, 4, 8, 16)
PAN = 0.05   # metres per frame of the moving sequence


def reference_settings(s: RenderSettings) -> RenderSettings:
    """``s`` with every approximation converged (see the module docstring)."""
    return s.with_(effects_scale=1, temporal=False, fxaa=False, ao_samples=512, ao_blur=False,
                   vl_steps=512, vl_half_res=False, vl_filter=0.0, fast_srgb=False)


def moving_cameras(cam: Camera, n: int) -> list[Camera]:
    """The moving sequence's cameras: a pan along the camera's right axis, turning slowly."""
    eye, target = np.asarray(cam.eye, float), np.asarray(cam.target, float)
    fwd = target - eye
    right = np.cross(fwd, np.asarray(cam.up, float))
    right /= np.linalg.norm(right)
    out = []
    for k in range(n):
        off = right * PAN * k
        out.append(Camera(eye=tuple(eye + off), target=tuple(target + 0.5 * off), up=cam.up,
                          fov_y=cam.fov_y, near=cam.near, far=cam.far))
    return out


def mae(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a[..., :3] - b[..., :3]).mean() * 255.0)


def bad_targets(r) -> list[str]:
    """Names of float targets holding a NaN or an infinity."""
    bad = []
    for name in r.targets.names():
        spec = r.targets.spec(name)
        if spec.dtype in ("f2", "f4") and not np.isfinite(r.targets.read(name)).all():
            bad.append(name)
    return bad


def measure_moving(ctx, level, cam, rs: dict, settings: dict, n_moving: int, out: dict):
    """Step 3 of :func:`measure_presets`: ``n_moving`` frames of a panning camera, each
    preset's renderer (``rs``, fresh histories) against its reference of every frame.
    Returns each preset's per-frame errors and times; adds bad targets to ``out``."""
    names = list(rs)
    frames = [build_frame(level, c, 1.0 + k / 30.0) for k, c in enumerate(moving_cameras(cam, n_moving))]
    ref_settings = {n: reference_settings(settings[n]) for n in names}
    moving_err = {n: [] for n in names}
    moving_time = {n: [] for n in names}
    for n in names:
        rs[n].reset_history()
    ref_r = {}
    for s in set(ref_settings.values()):
        ref_r[s] = standard_renderer(ctx, s)
    for fr in frames:
        ref_img = {}
        for s, rr in ref_r.items():
            rr.render(fr)
            ref_img[s] = rr.read("final")
        for n in names:
            r = rs[n]
            ctx.finish()
            t0 = time.perf_counter()
            r.render(fr)
            ctx.finish()
            moving_time[n].append(time.perf_counter() - t0)
            out[n]["bad"].update(bad_targets(r))
            moving_err[n].append(mae(r.read("final"), ref_img[ref_settings[n]]))
    for rr in ref_r.values():
        rr.release()
    return moving_err, moving_time


def measure_presets(ctx, level_name: str, names, size, runs: int, n_moving: int, clock: str) -> dict:
    level = load_level(resolve_level(level_name))
    cam = default_camera(level, side="north")
    static = build_frame(level, cam, 0.0)
    settings = {n: SETTINGS[n].with_(width=size[0], height=size[1]) for n in names}
    rs = {n: standard_renderer(ctx, s) for n, s in settings.items()}
    out = {n: {"per": {}, "totals": [], "bad": set()} for n in names}
    # -- 1. time, interleaved -----------------------------------------------------------
    for r in rs.values():
        for _ in range(3):            # warm-up: compile, shadow cache, temporal history
            r.render(static)
    for k in range(runs):
        order = list(names[k % len(names):]) + list(names[:k % len(names)])
        for n in order:
            r = rs[n]
            ctx.finish()
            t0 = time.perf_counter()
            r.render(static, timed=clock)
            out[n]["totals"].append(time.perf_counter() - t0)
            for p, v in r.pass_times.items():
                out[n]["per"].setdefault(p, []).append(v)
    # -- 2. static error ---------------------------------------------------------------
    refs: dict = {}

    def reference(s, frame):
        key = (reference_settings(s), id(frame))
        if key not in refs:
            rr = standard_renderer(ctx, reference_settings(s))
            rr.render(frame)
            refs[key] = rr.read("final")
            rr.release()
        return refs[key]

    for n in names:
        r = rs[n]
        r.reset_history()
        ref = reference(settings[n], static)
        errs = {}
        for k in range(1, max(STATIC_FRAMES) + 1):
            r.render(static)
            out[n]["bad"].update(bad_targets(r))
            if k in STATIC_FRAMES:
                errs[k] = mae(r.read("final"), ref)
        out[n]["static"] = errs
    # -- 3. moving sequence ------------------------------------------------------------
    moving_err, moving_time = measure_moving(ctx, level, cam, rs, settings, n_moving, out)
    for n in names:
        o = out[n]
        o["pass_ms"] = {p: statistics.median(v) * 1e3 for p, v in o["per"].items()}
        o["total_ms"] = statistics.median(o["totals"]) * 1e3
        o["moving_err"] = float(np.mean(moving_err[n]))
        o["moving_ms"] = statistics.median(moving_time[n]) * 1e3
        o["lights"] = len(rs[n].last_view.lights)
        rs[n].release()
    base = out.get("baseline")
    if base:
        for n in names:
            # ratio of medians over the same interleaved rounds
            o = out[n]
            o["speedup"] = base["total_ms"] / o["total_ms"]
            o["moving_speedup"] = base["moving_ms"] / o["moving_ms"]
    return out


def run_presets(args, ctx, size) -> None:
    names = args.presets
    for level in args.levels:
        res = measure_presets(ctx, level, names, size, args.runs, args.moving, args.clock)
        print(f"\n### {level}, {args.size}\n")
        cols = [p for p in PASSES if any(p in res[n]["pass_ms"] for n in names)]
        print("| preset | " + " | ".join(cols) + " | total ms | x baseline |")
        print("|---|" + "---:|" * (len(cols) + 2))
        for n in names:
            o = res[n]
            cells = [f"{o['pass_ms'][c]:.1f}" if c in o["pass_ms"] else "-" for c in cols]
            print(f"| {n} | " + " | ".join(cells) + f" | {o['total_ms']:.1f} | {o.get('speedup', 1):.2f} |")
        print()
        print("| preset | MAE 1 frame | 4 frames | 8 frames | 16 frames | moving MAE | moving / baseline"
              " | moving ms | x baseline | NaN/Inf |")
        print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|")
        b = res.get("baseline")
        for n in names:
            o = res[n]
            st = o["static"]
            rel = o["moving_err"] / b["moving_err"] if b else float("nan")
            bad = ", ".join(sorted(o["bad"])) or "none"
            print(f"| {n} | " + " | ".join(f"{st[k]:.3f}" for k in STATIC_FRAMES)
                  + f" | {o['moving_err']:.3f} | {rel:.2f} | {o['moving_ms']:.1f} | "
                  f"{o.get('moving_speedup', 1):.2f} | {bad} |", flush=True)


# -- the shadow-cache table -------------------------------------------------------------
def measure_cache(ctx, name: str, size, runs: int, mode: str, t0: float = 0.0, clock: str = "wall") -> dict:
    level = load_level(resolve_level(name))
    cam = default_camera(level, side="north")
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


def run_cache(args, ctx, size) -> None:
    cols = [p for p in PASSES if p != "fxaa"]
    print("| level | frame | lights | maps | " + " | ".join(cols) + " | total |")
    print("|---|---|---:|---:|" + "---:|" * len(cols) + "---:|")
    for name in args.levels:
        for mode in MODES:
            m = measure_cache(ctx, name, size, args.runs, mode, clock=args.clock)
            cells = [f"{m[c] * 1e3:.1f}" if c in m else "-" for c in cols]
            print(f"| {name} | {mode} | {m['lights']} | {m['maps']:g} | " + " | ".join(cells)
                  + f" | {m['total'] * 1e3:.1f} |", flush=True)


def run_split(args, ctx, size) -> None:
    base = PRESETS["baseline"].with_(width=size[0], height=size[1])
    print("| level | settings | sub-step | ms |")
    print("|---|---|---|---:|")
    for name in args.levels:
        level = load_level(resolve_level(name))
        fr = build_frame(level, default_camera(level, side="north"), 0.0)
        for label, st in (("vl_steps 12", base), ("vl_steps 2", base.with_(vl_steps=2)),
                          ("vl_filter 0", base.with_(vl_filter=0.0))):
            r = standard_renderer(ctx, st)
            view = r.render(fr)
            vl = r.get("volumetric")

            def timed(fn):
                fn()
                ctx.finish()
                ts = []
                for _ in range(args.runs):
                    t0 = time.perf_counter()
                    fn()
                    ctx.finish()
                    ts.append(time.perf_counter() - t0)
                return statistics.median(ts) * 1e3

            rows = [("march", timed(lambda: vl.march(fr, view))),
                    ("cross filter + upsample", timed(lambda: vl.filter.apply(view, "volumetric_raw",
                                                                               "volumetric", vl.scale)))]
            if label == "vl_steps 12":
                rows += [("AO pass", timed(lambda: r.get("ao").execute(fr, view))),
                         ("blur pass", timed(lambda: r.get("blur").execute(fr, view)))]
            for sub, ms in rows:
                print(f"| {name} | {label} | {sub} | {ms:.1f} |", flush=True)
            r.release()


# -- the fixed cost of a frame at the smallest scale --------------------------------------
FIXED_PARTS = ("upscale", "hud paint", "hud to screen")


class PlayFrame:
    """One configuration of the play loop's drawing, headless: renderer, HUD, window fbo."""

    def __init__(self, ctx, settings, window, render_size, hud: str):
        from umbra.game.view.hud import HudLayer

        self.ctx, self.window = ctx, window
        self.r = standard_renderer(ctx, settings.with_(width=render_size[0], height=render_size[1]))
        self.r.output_size = tuple(window)
        # "whole" (uploaded and blended whole), "tiled" (tiles, the Surface copied) or
        # "direct" (tiles, the Surface read in place: the game)
        self.hud = HudLayer(ctx, window, tiled=hud != "whole", direct=hud == "direct")
        self.screen = ctx.simple_framebuffer(window)

    def draw(self, world, camera, clock: str = "wall") -> dict:
        """Draw one frame as ``Session.draw`` does; seconds per part (the passes by
        ``clock``: wall, CPU time, or GL timer queries on a GPU; the other parts by the
        wall clock or, with ``"cpu"``, CPU time)."""
        from umbra.game.view.hud import draw_hud
        from umbra.game.view.scene import frame_of

        ctx = self.ctx
        now = time.process_time if clock == "cpu" else time.perf_counter
        self.r.render(frame_of(world, camera), timed=clock)
        out = dict(self.r.pass_times)
        t0 = now()
        self.screen.use()
        if self.r.settings.upscale == "stretch":     # the path before cleared the window
            self.screen.clear(0.0, 0.0, 0.0, 1.0)
        self.r.blit(self.screen)
        ctx.finish()
        t1 = now()
        draw_hud(self.hud.surface, self.hud.fonts, world, camera, self.window, view="final",
                 message=None, error=None, paused=False, fps=30.0,
                 extra=f"3D view {self.r.size[0]}x{self.r.size[1]}")
        t2 = now()
        self.hud.draw(self.screen)
        ctx.finish()
        out.update({"upscale": t1 - t0, "hud paint": t2 - t1, "hud to screen": now() - t2})
        return out

    def release(self) -> None:
        self.r.release()
        self.screen.release()


#: The settings of the fifth session's start on issue 22 (``fixed``'s ``... start 5``):
#: the upscale's source position from gl_FragCoord.
SESSION5_START = dict(upscale_varying=False)


def fixed_configs(name: str) -> list:
    """``fixed``'s configurations of preset ``name``: (label, settings, HUD path)."""
    s = SETTINGS[name]
    old = s.with_(**SESSION5_START)
    return [(f"{name} before", old.with_(shadow_fit=0.0, upscale="stretch", ao_upscale_blur=0), "whole"),
            (f"{name} stretch", old.with_(upscale="stretch", ao_upscale_blur=0), "tiled"),
            (f"{name} start 5", old, "tiled"),
            (name, s, "direct")]


def measure_fixed(ctx, level_name: str, names, window, runs: int, clock: str = "wall") -> dict:
    import os as _os

    _os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    import pygame

    from umbra.engine.gl.adaptive import AdaptiveScale
    from umbra.game.world import Arena, new_world, step

    pygame.font.init()
    level = load_level(resolve_level(level_name))
    cam = default_camera(level, side="north")
    small = AdaptiveScale(30.0, start=0.0).internal_size(window)     # the smallest scale
    large = (2 * small[0], 2 * small[1])
    configs = {}
    for n in names:
        for label, s, hud in fixed_configs(n):
            for size in (small, large):
                # the window pass is window-sized: the larger view keeps the smaller's mode
                # (upscale_sharp_from would stretch it), so the intercept is the same pass's
                at = s if size == small else s.with_(upscale_sharp_from=1.0)
                configs[(label, size)] = PlayFrame(ctx, at, window, size, hud)
    world = new_world(Arena.from_level(level), seed=0)
    keys = list(configs)
    times = {k: [] for k in keys}
    for k in range(runs + 3):
        world = step(world, None)
        order = keys[k % len(keys):] + keys[:k % len(keys)]
        for key in order:
            t = configs[key].draw(world, cam, clock)
            if k >= 3:                      # warm-up: compile, caches, history
                times[key].append(t)
    out = {}
    for (label, size), ts in times.items():
        parts = sorted({p for t in ts for p in t}, key=lambda p: (p in FIXED_PARTS, PASSES.index(p)
                                                                   if p in PASSES else 0))
        med = {p: statistics.median(t.get(p, 0.0) for t in ts) * 1e3 for p in parts}
        med["total"] = statistics.median(sum(t.values()) for t in ts) * 1e3
        out.setdefault(label, {})["small" if size == small else "large"] = med
        configs[(label, size)].release()
    for label, o in out.items():
        o["fixed"] = {p: (4 * o["small"][p] - o["large"].get(p, 0.0)) / 3 for p in o["small"]}
    return {"sizes": (small, large), "rows": out}


def run_fixed(args, ctx, size) -> None:
    for level in args.levels:
        res = measure_fixed(ctx, level, args.presets, size, args.runs, args.clock)
        small, large = res["sizes"]
        print(f"\n### {level}: window {size[0]}x{size[1]}, 3D view {small[0]}x{small[1]} "
              f"(smallest scale) and {large[0]}x{large[1]}\n")
        rows = res["rows"]
        parts = [p for p in (*PASSES, *FIXED_PARTS) if any(p in o["small"] for o in rows.values())]
        print("| configuration | ms | " + " | ".join(parts) + " | total |")
        print("|---|---|" + "---:|" * (len(parts) + 1))
        for label, o in rows.items():
            for what in ("small", "fixed"):
                cells = [f"{o[what][p]:.1f}" if p in o[what] else "-" for p in parts]
                print(f"| {label} | {'at ' + str(small[0]) + 'x' + str(small[1]) if what == 'small' else 'fixed'} | "
                      + " | ".join(cells) + f" | {o[what]['total']:.1f} |", flush=True)


def run_threads(args, ctx, size) -> None:
    import os as _os

    _os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    import pygame

    from umbra.engine.gl.adaptive import AdaptiveScale
    from umbra.game.view.hud import draw_hud
    from umbra.game.view.scene import frame_of
    from umbra.game.world import Arena, new_world, step

    pygame.font.init()
    level = load_level(resolve_level(args.levels[0]))
    cam = default_camera(level, side="north")
    small = AdaptiveScale(30.0, start=0.0).internal_size(size)
    pf = PlayFrame(ctx, SETTINGS[args.presets[0]], size, small, "direct")
    acc: dict = {}

    def timed(name, fn):
        def run(*a, **k):
            t0 = time.thread_time()
            try:
                return fn(*a, **k)
            finally:
                acc[name] = acc.get(name, 0.0) + time.thread_time() - t0
        return run

    for p in pf.r.passes:
        p.execute = timed(p.name, p.execute)
    render, blit = timed("render, all", pf.r.render), timed("window pass", pf.r.blit)
    paint, to_screen = timed("hud paint", draw_hud), timed("hud to screen", pf.hud.draw)
    world_step = timed("world step", step)
    world = new_world(Arena.from_level(level), seed=0)

    def frame(world):
        world = world_step(world, None)
        render(frame_of(world, cam))
        pf.screen.use()
        blit(pf.screen)
        paint(pf.hud.surface, pf.hud.fonts, world, cam, size, view="final", message=None, error=None,
              paused=False, fps=30.0, extra=f"3D view {small[0]}x{small[1]}")
        to_screen(pf.screen)
        ctx.finish()
        return world

    for _ in range(8):
        world = frame(world)
    acc.clear()
    n = args.runs
    t0, c0, w0 = time.thread_time(), time.process_time(), time.perf_counter()
    for _ in range(n):
        world = frame(world)
    main_ms = (time.thread_time() - t0) / n * 1e3
    print(f"\n### {args.levels[0]}: 3D view {small[0]}x{small[1]} in {size[0]}x{size[1]}, {n} frames\n")
    print(f"per frame: wall {(time.perf_counter() - w0) / n * 1e3:.1f} ms, process CPU "
          f"{(time.process_time() - c0) / n * 1e3:.1f} ms, main thread CPU {main_ms:.1f} ms\n")
    print("| part | main-thread CPU ms per frame |")
    print("|---|---:|")
    passes = sum(acc.get(p.name, 0.0) for p in pf.r.passes)
    acc["render, rest"] = acc.pop("render, all") - passes
    for name, v in acc.items():
        print(f"| {name} | {v / n * 1e3:.2f} |")
    pf.release()


def run_picture(args, ctx, size) -> None:
    from PIL import Image

    level = load_level(resolve_level(args.levels[0]))
    cam = default_camera(level, side="north")
    frames = [build_frame(level, cam, k / 30.0) for k in range(12)]   # the guards walk
    screen = ctx.simple_framebuffer(size)
    panels = []
    preset = SETTINGS[args.presets[0]]
    shots = [(text, s) for text in args.views
             for s in (preset.with_(upscale="stretch", ao_upscale_blur=0), preset)]   # before, after
    if args.reference:
        shots.append((f"{size[0]}x{size[1]}", preset))                              # at window size
    for text, s in shots:
        w, h = (int(x) for x in text.lower().split("x"))
        r = standard_renderer(ctx, s.with_(width=w, height=h))
        r.output_size = size
        for fr in frames:
            r.render(fr)
        r.blit(screen)
        img = np.frombuffer(screen.read(components=3), np.uint8).reshape(size[1], size[0], 3)
        panels.append(img[::-1])
        r.release()
    Image.fromarray(np.concatenate(panels, axis=1)).save(args.out, optimize=True)
    print(f"wrote {args.out}: at {', '.join(args.views)}, before (stretch, no AO blur) | after "
          f"(the preset's upscale, AO blurred while upscaled), in a {size[0]}x{size[1]} window"
          + (", then the view rendered at window size" if args.reference else "")
          + f"; frame {len(frames)} of a walk")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", nargs="?", choices=("presets", "cache", "split", "fixed", "picture", "threads"),
                    default="presets")
    ap.add_argument("--views", nargs="+", default=["336x192"], help="picture: 3D view sizes")
    ap.add_argument("--out", default="settled.png", help="picture: the PNG to write")
    ap.add_argument("--reference", action="store_true",
                    help="picture: add the view rendered at the window's size")
    ap.add_argument("--presets", nargs="+", default=None,
                    choices=sorted(SETTINGS))
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--size", default="960x540")
    ap.add_argument("--moving", type=int, default=60, help="frames of the moving sequence")
    ap.add_argument("--levels", nargs="+", default=None,
                    help="default: warehouse (presets), warehouse courtyard stress (cache)")
    ap.add_argument("--clock", choices=("wall", "cpu", "gpu"), default="wall",
                    help="per-pass clock: wall (around ctx.finish(); llvmpipe), cpu (the "
                         "process's CPU time around ctx.finish(): llvmpipe's work, less "
                         "inflated by a loaded machine) or gpu (GL timer queries; only "
                         "meaningful on a real GPU)")
    args = ap.parse_args(argv)
    if args.presets is None:
        args.presets = ["medium"] if args.what in ("fixed", "picture", "threads") else ["baseline", "low", "medium", "high"]
    if args.levels is None:
        args.levels = ["warehouse", "courtyard", "stress"] if args.what == "cache" else ["warehouse"]
    size = tuple(int(x) for x in args.size.lower().split("x"))
    ctx = create_headless()
    print(f"{ctx.info['GL_RENDERER']}, {args.size}, median of {args.runs}, {args.clock} clock, "
          f"load average {os.getloadavg()[0]:.2f} at start", file=sys.stderr)
    {"presets": run_presets, "cache": run_cache, "split": run_split,
     "fixed": run_fixed, "picture": run_picture, "threads": run_threads}[args.what](args, ctx, size)
    print(f"load average {os.getloadavg()[0]:.2f} at end", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

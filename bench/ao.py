"""Alchemy AO: speed against error.

For both sample patterns (``ao_pattern``: the seed's independent samples and the
stratified spiral), AO samples s in {4, 6, 8, 12, 16, 24, 32, 64}, raw and with the
bilateral blur at radius 2 and 4, on two shipped levels, prints the mean absolute
error against

(a) the same estimator converged (s = 1024, unblurred, stratified pattern: the seed
    pattern is not converged at s = 1024, its chained float32 ``fract(sin)`` sequence
    leaves a per-pixel error; the run prints how far it is), over every geometry
    pixel, and
(b) ray-traced ambient obscurance of the same radius, computed on the CPU from the
    G-buffer's world positions and normals: 1 - fraction of cosine-weighted rays of
    length r that hit a box or mesh (``umbra.engine.occlusion.Occluders.segment_visible``:
    vectorised slab tests, trimesh rays for meshes), on every ``--stride``-th pixel,

and the wall-clock time of the AO and blur passes (``ctx.finish()`` around each,
median of ``--runs``; GL timer queries report submission on llvmpipe; the blur does
not depend on s or the pattern, so it is timed once per radius and level). Then the
seed -> stratified comparison: the error reduction at equal s and the speedup at
equal error (the seed's time and samples to reach the stratified pattern's crease
error, log-log interpolation along the seed's curve), and the per-pass times of a full
frame (standard pipeline, default settings) at the same size. Prints the load average
before and after (the machine is shared). Writes a plot.

Note (b) is a different quantity: Alchemy's sigma and 1/(v.v) weighting are not the
cosine-weighted visibility, so its error floor is the estimator's bias, not noise.

Usage: ``python bench/ao.py [--size 960x540] [--levels warehouse courtyard] [--plot docs/ao_bench.png]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from umbra.engine.frame import Camera  # noqa: E402
from umbra.engine.gl.context import create_headless  # noqa: E402
from umbra.engine.gl.passes.ao import AOPass  # noqa: E402
from umbra.engine.gl.passes.blur import BlurPass  # noqa: E402
from umbra.engine.gl.renderer import Renderer, standard_renderer  # noqa: E402
from umbra.engine.gl.settings import RenderSettings  # noqa: E402
from umbra.engine.occlusion import Occluders  # noqa: E402
from umbra.game.level import load_level  # noqa: E402
from umbra.game.view.scene import build_frame, default_camera  # noqa: E402
from umbra.paths import resolve_level  # noqa: E402

SAMPLES = (4, 6, 8, 12, 16, 24, 32, 64)
PATTERNS = ("seed", "stratified")
BLUR_RADII = (2, 4)
CONVERGED = 1024
REF_PATTERN = "stratified"


def bench_camera(level) -> Camera:
    """The default camera moved halfway to its target, so AO creases span many pixels."""
    c = default_camera(level, side="north")
    eye, tgt = np.asarray(c.eye), np.asarray(c.target)
    return Camera(eye=tuple(tgt + 0.5 * (eye - tgt)), target=c.target, fov_y=c.fov_y,
                  near=c.near, far=c.far)


def world_gbuffer(r: Renderer, view):
    """World positions, world normals and geometry mask of every pixel (float64)."""
    w, h = view.size
    depth = r.read("depth")[..., 0].astype(float)
    normal = r.read("normal")[..., :3].astype(float)
    xs = (np.arange(w) + 0.5) / w * 2 - 1
    ys = 1 - (np.arange(h) + 0.5) / h * 2
    ndc = np.stack(np.broadcast_arrays(xs[None, :], ys[:, None], 1.0, 1.0), axis=-1)
    ray = ndc @ np.linalg.inv(view.proj.astype(float)).T
    ray = ray[..., :3] / ray[..., 3:]
    ray = ray / -ray[..., 2:3]
    inv_view = np.linalg.inv(view.view.astype(float))
    pw = (ray * depth[..., None]) @ inv_view[:3, :3].T + inv_view[:3, 3]
    nw = normal @ inv_view[:3, :3].T
    return pw, nw, depth < 0.999 * view.far


def raytraced_ao(occ: Occluders, p: np.ndarray, n: np.ndarray, radius: float, rays: int,
                 seed: int = 0) -> np.ndarray:
    """1 - fraction of cosine-weighted rays of length ``radius`` from p (N, 3) that are blocked."""
    rng = np.random.default_rng(seed)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    h = np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    t = np.cross(n, h)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    b = np.cross(n, t)
    start = p + 1e-3 * n      # off the surface, so a ray does not start inside its own box
    free = np.zeros(len(p))
    # stratified cosine-weighted directions (Malley), the same strata for every point
    k = int(np.sqrt(rays))
    for i in range(rays):
        u1 = (i // k + rng.random(len(p))) / k if k * k == rays else rng.random(len(p))
        u2 = (i % k + rng.random(len(p))) / k if k * k == rays else rng.random(len(p))
        rr, phi = np.sqrt(u1), 2 * np.pi * u2
        d = (rr * np.cos(phi))[:, None] * t + (rr * np.sin(phi))[:, None] * b \
            + np.sqrt(np.maximum(0, 1 - u1))[:, None] * n
        free += occ.segment_visible(start, start + radius * d)
    return free / rays


def timed(ctx, fn, runs: int) -> float:
    fn()   # warm-up: llvmpipe compiles a program's shaders at its first draw
    out = []
    for _ in range(runs):
        ctx.finish()
        t0 = time.perf_counter()
        fn()
        ctx.finish()
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


def level_occluders(frame) -> Occluders:
    import trimesh

    fmin, fmax = frame.floor_min, frame.floor_max
    bmin = np.vstack([frame.box_min, [[fmin[0], -0.1, fmin[1]]]])
    bmax = np.vstack([frame.box_max, [[fmax[0], 0.0, fmax[1]]]])
    meshes = [trimesh.Trimesh(m.vertices, m.faces, process=False) for m in frame.meshes]
    return Occluders(bmin, bmax, meshes)


def bench_level(ctx, name: str, size, runs: int, rays: int, stride: int):
    level = load_level(resolve_level(name))
    frame = build_frame(level, bench_camera(level), 0.0)
    base = RenderSettings(width=size[0], height=size[1])
    r = Renderer(ctx, base)
    view = r.render(frame)
    pw, nw, mask = world_gbuffer(r, view)
    i_ao = [p.name for p in r.passes].index("ao")

    def ao_with(s, pattern):
        p = AOPass(ctx, r.targets, base.with_(ao_samples=s, ao_pattern=pattern))
        p.resize(*size)
        return p

    def raw_ao(s, pattern):
        p = ao_with(s, pattern)
        p.execute(frame, view)
        out = r.read("ao_raw")[..., 0].astype(float)
        p.release()
        return out

    converged = raw_ao(CONVERGED, REF_PATTERN)
    crease = mask & (converged < 0.9)   # where there is obscurance to get right
    seed_conv = raw_ao(CONVERGED, "seed")
    ref_check = dict(
        seed_1024_vs_ref=float(np.abs(seed_conv - converged)[crease].mean()),
        ref_4096_vs_ref=float(np.abs(raw_ao(4 * CONVERGED, REF_PATTERN) - converged)[crease].mean()))

    sub = np.zeros_like(mask)
    sub[::stride, ::stride] = True
    sub &= mask
    occ = level_occluders(frame)
    t0 = time.perf_counter()
    rt = raytraced_ao(occ, pw[sub], nw[sub], base.ao_radius, rays)
    rt_time = time.perf_counter() - t0

    blurs = {}
    for br in BLUR_RADII:
        b = BlurPass(ctx, r.targets, base.with_(ao_blur_radius=br))
        b.resize(*size)
        blurs[br] = b
    t_blurs = {br: timed(ctx, lambda: b.execute(frame, view), 2 * runs) for br, b in blurs.items()}
    rows = []
    for pattern in PATTERNS:
        for s in SAMPLES:
            ao = ao_with(s, pattern)
            r.passes[i_ao] = ao
            t_ao = timed(ctx, lambda: ao.execute(frame, view), runs)
            imgs = [("raw", 0, r.read("ao_raw")[..., 0].astype(float), 0.0)]
            for br, b in blurs.items():
                b.execute(frame, view)
                imgs.append((f"r{br}", br, r.read("ao")[..., 0].astype(float), t_blurs[br]))
            for label, br, img, t_blur in imgs:
                rows.append(dict(level=name, pattern=pattern, s=s, blur=label, blur_radius=br,
                                 mae_conv=float(np.abs(img[mask] - converged[mask]).mean()),
                                 mae_crease=float(np.abs(img[crease] - converged[crease]).mean()),
                                 mae_rt=float(np.abs(img[sub] - rt).mean()),
                                 t_ao=t_ao, t_blur=t_blur, t=t_ao + t_blur))
            ao.release()
    for b in blurs.values():
        b.release()
    base_rt = float(np.abs(converged[sub] - rt).mean())
    r.release()
    return rows, dict(level=name, converged_vs_rt=base_rt, rt_points=int(sub.sum()),
                      rt_rays=rays, rt_time=rt_time, pixels=int(mask.sum()),
                      creases=int(crease.sum()), **ref_check)


def _interp_loglog(x, xs, ys):
    """y at x on the piecewise log-log line through (xs, ys), xs decreasing; None outside."""
    lx, lxs, lys = np.log(x), np.log(xs), np.log(ys)
    for i in range(len(xs) - 1):
        a, b = lxs[i], lxs[i + 1]
        if min(a, b) <= lx <= max(a, b):
            f = 0.0 if a == b else (lx - a) / (b - a)
            return float(np.exp(lys[i] + f * (lys[i + 1] - lys[i])))
    return None


def compare_patterns(rows):
    """Seed -> stratified at each (level, blur, s): error reduction at equal s and the
    seed's samples and time needed for the stratified crease error (None: beyond s=64)."""
    out = []
    for level in dict.fromkeys(r["level"] for r in rows):
        for blur in dict.fromkeys(r["blur"] for r in rows):
            sel = {p: [r for r in rows if r["level"] == level and r["blur"] == blur
                       and r["pattern"] == p] for p in PATTERNS}
            seed = sel["seed"]
            errs = [r["mae_crease"] for r in seed]
            for a, b in zip(seed, sel["stratified"]):
                s_eq = _interp_loglog(b["mae_crease"], errs, [r["s"] for r in seed])
                t_eq = _interp_loglog(b["mae_crease"], errs, [r["t"] for r in seed])
                out.append(dict(level=level, blur=blur, s=a["s"],
                                red_conv=1 - b["mae_conv"] / a["mae_conv"],
                                red_crease=1 - b["mae_crease"] / a["mae_crease"],
                                red_rt=1 - b["mae_rt"] / a["mae_rt"],
                                s_eq=s_eq, speedup=None if t_eq is None else t_eq / b["t"]))
    return out


def frame_times(ctx, name: str, size, runs: int) -> dict:
    level = load_level(resolve_level(name))
    frame = build_frame(level, default_camera(level, side="north"), 0.0)
    r = standard_renderer(ctx, RenderSettings(width=size[0], height=size[1]))
    r.render(frame)   # warm-up: shader compilation, uploads
    per: dict[str, list] = {}
    totals = []
    for _ in range(runs):
        t0 = time.perf_counter()
        r.render(frame, timed=True)
        totals.append(time.perf_counter() - t0)
        for k, v in r.pass_times.items():
            per.setdefault(k, []).append(v)
    out = {k: statistics.median(v) for k, v in per.items()}
    out["total"] = statistics.median(totals)
    out["lights"] = len(r.last_view.lights)
    r.release()
    return out


def plot(rows, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    colors = {"seed": "tab:red", "stratified": "tab:blue"}
    styles = {"raw": "--", "r2": ":", "r4": "-"}
    markers = {"warehouse": "o", "courtyard": "s"}
    for ax, key, title in ((axes[0], "mae_crease", f"creases: vs converged (s={CONVERGED})"),
                           (axes[1], "mae_rt", "all pixels: vs ray-traced obscurance")):
        for level in dict.fromkeys(r["level"] for r in rows):
            for pattern in PATTERNS:
                for blur in dict.fromkeys(r["blur"] for r in rows):
                    sel = [r for r in rows if r["level"] == level and r["blur"] == blur
                           and r["pattern"] == pattern]
                    ax.plot([r["t"] * 1e3 for r in sel], [r[key] for r in sel],
                            styles.get(blur, "-"), marker=markers.get(level, "o"), ms=3.5,
                            color=colors[pattern], lw=1.0,
                            label=f"{level}, {pattern}, {'raw' if blur == 'raw' else 'blur ' + blur}")
                    if level == rows[0]["level"] and blur in ("raw", "r4"):
                        for r in sel:
                            ax.annotate(str(r["s"]), (r["t"] * 1e3, r[key]), fontsize=6,
                                        xytext=(2, 2), textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("AO (+ blur) pass time, ms (llvmpipe)")
        ax.set_ylabel("mean absolute error")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
    axes[1].legend(fontsize=6, ncol=2)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def run(quick: bool = False, progress=None, size=None, levels=None, samples=None) -> dict:
    """``umbra bench ao``: the sweep as tables and curves (error against time per method).

    ``quick``: 320x180, warehouse only, 3 runs, 16 rays every 8th pixel; otherwise
    480x270 (a quarter of the script's default pixels, so `umbra bench all` stays in
    minutes on llvmpipe), both levels."""
    global SAMPLES
    size = size or ((320, 180) if quick else (480, 270))
    levels = levels or (["warehouse"] if quick else ["warehouse", "courtyard"])
    runs, rays, stride = (3, 16, 8) if quick else (5, 64, 4)
    old = SAMPLES
    if samples is not None:
        SAMPLES = tuple(samples)
    ctx = create_headless()
    rows, refs = [], []
    try:
        for i, name in enumerate(levels):
            lr, ref = bench_level(ctx, name, size, runs, rays, stride)
            rows += lr
            refs.append(ref)
            if progress:
                progress(i + 1, len(levels), f"ao: {name}")
    finally:
        SAMPLES = old
        ctx.release()
    table = [[r["level"], r["pattern"], r["s"], r["blur"], round(r["mae_conv"], 4),
              round(r["mae_crease"], 4), round(r["mae_rt"], 4), round(r["t_ao"] * 1e3, 2),
              round(r["t_blur"] * 1e3, 2), round(r["t"] * 1e3, 2)] for r in rows]
    curves = []
    d = RenderSettings()
    for level in dict.fromkeys(r["level"] for r in rows):
        for pattern in PATTERNS:
            for blur in dict.fromkeys(r["blur"] for r in rows):
                sel = [r for r in rows if r["level"] == level and r["pattern"] == pattern
                       and r["blur"] == blur]
                dflt = next(((r["t"] * 1e3, r["mae_crease"]) for r in sel
                             if r["s"] == d.ao_samples and pattern == d.ao_pattern
                             and r["blur_radius"] == (d.ao_blur_radius if d.ao_blur else 0)), None)
                curves.append({"method": f"{level}, {pattern}, {blur}",
                               "points": [(r["t"] * 1e3, r["mae_crease"]) for r in sel],
                               "labels": [str(r["s"]) for r in sel], "default": dflt})
    notes = [f"{size[0]}x{size[1]}, median of {runs} runs. Error: mean absolute error on crease "
             f"pixels against the converged estimator (stratified, s = {CONVERGED}); the "
             f"ray-traced column is against cosine-weighted ambient obscurance ({rays} rays, "
             f"every {stride}th pixel)."]
    for ref in refs:
        notes.append(f"{ref['level']}: converged vs ray-traced MAE {ref['converged_vs_rt']:.4f}; "
                     f"seed s={CONVERGED} differs from the reference by "
                     f"{ref['seed_1024_vs_ref']:.4f} on creases.")
    return {"title": "Alchemy AO: samples, blur and pattern against error and time",
            "tables": [{"name": "AO error and time per (pattern, samples, blur)",
                        "columns": ["level", "pattern", "s", "blur", "MAE vs s=1024",
                                    "creases only", "vs ray-traced", "AO ms", "blur ms",
                                    "total ms"], "rows": table}],
            "curves": curves, "x_label": "AO + blur time per frame (ms)",
            "y_label": "crease MAE vs converged", "notes": "\n\n".join(notes),
            "raw": {"rows": rows, "refs": refs}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", default="960x540")
    ap.add_argument("--levels", nargs="+", default=["warehouse", "courtyard"])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--rays", type=int, default=64)
    ap.add_argument("--stride", type=int, default=4)
    ap.add_argument("--plot", type=Path, default=Path("docs/ao_bench.png"))
    ap.add_argument("--no-frame", action="store_true", help="skip the full-frame table")
    args = ap.parse_args(argv)
    size = tuple(int(x) for x in args.size.split("x"))
    ctx = create_headless()
    load0 = os.getloadavg()
    print(f"# {ctx.info['GL_RENDERER']}, {size[0]}x{size[1]}, median of {args.runs} runs "
          f"(blur: {2 * args.runs}); load average at start {load0[0]:.2f} {load0[1]:.2f} "
          f"{load0[2]:.2f} on {os.cpu_count()} cores\n")
    rows, refs = [], []
    for name in args.levels:
        lr, ref = bench_level(ctx, name, size, args.runs, args.rays, args.stride)
        rows += lr
        refs.append(ref)
    print("| level | pattern | s | blur | MAE vs s=1024 | same, creases only | MAE vs ray-traced "
          "| AO ms | blur ms | total ms |")
    print("|---|---|---:|:---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['level']} | {r['pattern']} | {r['s']} | {r['blur']} | {r['mae_conv']:.4f} | "
              f"{r['mae_crease']:.4f} | {r['mae_rt']:.4f} | {r['t_ao'] * 1e3:.1f} | "
              f"{r['t_blur'] * 1e3:.1f} | {r['t'] * 1e3:.1f} |")
    print()
    for ref in refs:
        print(f"- {ref['level']}: converged ({REF_PATTERN}, s={CONVERGED}) vs ray-traced MAE "
              f"{ref['converged_vs_rt']:.4f} ({ref['rt_points']} points x {ref['rt_rays']} rays, "
              f"{ref['rt_time']:.1f} s CPU; {ref['pixels']} geometry pixels, {ref['creases']} "
              f"crease pixels (converged < 0.9)); on creases, {REF_PATTERN} s={4 * CONVERGED} "
              f"differs from it by {ref['ref_4096_vs_ref']:.4f} MAE, seed s={CONVERGED} by "
              f"{ref['seed_1024_vs_ref']:.4f}")
    print("\nSeed -> stratified: error reduction at equal s (1 - MAE_strat / MAE_seed), and the "
          "seed's samples and time for the stratified crease error (equal-error speedup)\n")
    print("| level | blur | s | reduction, all | creases | vs ray-traced | seed s for same "
          "crease error | equal-error speedup |")
    print("|---|:---:|---:|---:|---:|---:|---:|---:|")
    for c in compare_patterns(rows):
        s_eq = "> 64" if c["s_eq"] is None else f"{c['s_eq']:.1f}"
        sp = "-" if c["speedup"] is None else f"{c['speedup']:.2f}x"
        print(f"| {c['level']} | {c['blur']} | {c['s']} | {100 * c['red_conv']:.0f} % | "
              f"{100 * c['red_crease']:.0f} % | {100 * c['red_rt']:.0f} % | {s_eq} | {sp} |")
    if not args.no_frame:
        print("\n| level | lights | " + " | ".join(["shadow", "gbuffer", "ao", "blur", "spotlights",
                                                      "volumetric", "resolve", "total"]) + " |")
        print("|---|---:|" + "---:|" * 8)
        for name in args.levels:
            ft = frame_times(ctx, name, size, args.runs)
            cols = [ft.get(k) for k in ("shadow", "gbuffer", "ao", "blur", "spotlights",
                                        "volumetric", "resolve", "total")]
            print(f"| {name} | {ft['lights']} | " + " | ".join(
                "-" if c is None else f"{c * 1e3:.1f}" for c in cols) + " |")
    plot(rows, args.plot)
    load1 = os.getloadavg()
    print(f"\nplot: {args.plot}; load average at end {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Volumetric spotlights: error against time of the march estimators (issue 5).

Sweeps the step budget of every ``VL_METHOD`` of ``shaders/volumetric.frag`` on one
scene (two spotlights seen from the side, boxes shadowing the beams, floor cutting
them) and prints, per method and budget: RMSE over the beam pixels against a converged
reference, the march's wall-clock time (median of several runs, bracketed by
``ctx.finish()``: llvmpipe's timer queries report submission only) and the samples per
pixel (mean and max, read back from ``volumetric_count``). Then the speedup at equal
error of each method over the naive march, measured in the same run, by log-log
interpolation of time against error.

Run from the repository root::

    python bench/volumetric.py                   # table + docs/volumetric_bench.png
    python bench/volumetric.py --size 320x180 --repeats 3 --quick

The reference is the equi-angular estimator at 4096 steps averaged over 4 noise
seeds (frame times), checked against adaptive quadrature (umbra.engine.volumetric_ref) on a
few pixels; every estimator converges to the same integral.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from umbra.engine import volumetric_ref as ref  # noqa: E402
from umbra.engine.cone import Spotlight  # noqa: E402
from umbra.engine.frame import Camera, FrameDescription  # noqa: E402
from umbra.engine.gl.context import create_headless  # noqa: E402
from umbra.engine.gl.passes.volumetric import VolumetricPass  # noqa: E402
from umbra.engine.gl.renderer import Renderer  # noqa: E402
from umbra.engine.gl.settings import RenderSettings  # noqa: E402

BUDGETS = {
    "naive": (16, 32, 64, 128, 256, 512, 1024, 2048, 4096),
    "clipped": (2, 4, 8, 16, 32, 64, 128),
    "jittered": (2, 4, 8, 16, 32, 64, 128),
    "equiangular": (2, 4, 8, 16, 32, 64, 128),
}
QUICK = {k: v[::2] for k, v in BUDGETS.items()}
REF_STEPS, REF_SEEDS = 4096, 4

LIGHTS = (
    Spotlight(position=(0.0, 3.5, 0.0), direction=(0.3, -1.0, 0.2), outer_angle=np.radians(30),
              inner_angle=np.radians(20), range=7.0, intensity=16.0, color=(1.0, 0.85, 0.6)),
    Spotlight(position=(4.0, 1.4, -1.0), direction=(-0.2, -0.45, 1.0), outer_angle=np.radians(22),
              inner_angle=np.radians(14), range=9.0, intensity=18.0, color=(0.9, 0.95, 1.0)),
)
BOXES = np.array([
    [[-0.4, 1.6, -0.3], [0.5, 2.0, 0.4]],     # slab under the lamp: a shadow shaft
    [[1.6, 0.0, 0.9], [2.4, 1.2, 1.7]],       # crate on the floor in the beam
    [[3.0, 0.0, 2.5], [3.6, 1.8, 3.1]],       # pillar in the guard's beam
])
CAMERA = Camera(eye=(7.5, 2.4, 8.0), target=(1.5, 1.2, 1.0), fov_y=60.0)


def make_frame(t: float = 0.0) -> FrameDescription:
    return FrameDescription(camera=CAMERA, box_min=BOXES[:, 0], box_max=BOXES[:, 1],
                            box_color=np.full((len(BOXES), 3), 0.5), spotlights=LIGHTS,
                            floor_min=np.array([-20.0, -20.0]), floor_max=np.array([20.0, 20.0]),
                            time=t)


def median_time(fn, repeats: int, ctx) -> float:
    times = []
    for _ in range(repeats):
        ctx.finish()
        t0 = time.perf_counter()
        fn()
        ctx.finish()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def equal_error_speedup(base, other, err):
    """time_base(err) / time_other(err) by log-log interpolation; None outside both ranges."""
    def t_at(rows):
        e = np.log([r["rmse"] for r in rows])
        t = np.log([r["time"] for r in rows])
        order = np.argsort(e)
        e, t = e[order], t[order]
        le = np.log(err)
        if le < e[0] or le > e[-1]:
            return None
        return float(np.exp(np.interp(le, e, t)))
    tb, to = t_at(base), t_at(other)
    return None if tb is None or to is None else tb / to


def sweep_budgets(ctx, r, base, frame, view, budgets, repeats, lum, beam, scale,
                  print_rows=False, progress=None) -> dict:
    """Every (method, step budget): RMSE against ``lum`` over ``beam``, median time."""
    w, h = base.width, base.height
    rows = {}
    total = sum(len(v) for v in budgets.values())
    done = 0
    for method, steps_list in budgets.items():
        rows[method] = []
        for steps in steps_list:
            st = base.with_(vl_method=method, vl_steps=steps)
            vp = VolumetricPass(ctx, r.targets, st)
            vp.resize(w, h)
            vp.march(frame, view)       # compile + warm up
            t = median_time(lambda: vp.march(frame, view), repeats, ctx)
            img = r.read("volumetric_raw")[..., :3].astype(np.float64).sum(axis=2)
            rmse = float(np.sqrt(np.mean((img[beam] - lum[beam]) ** 2)))
            stats = vp.sample_stats(beam)
            row = dict(steps=steps, rmse=rmse, rel=rmse / scale, time=t, **stats)
            rows[method].append(row)
            if print_rows:
                print(f"{method:<12} {steps:>6} {rmse:>10.3e} {rmse / scale:>9.2%} "
                      f"{t * 1e3:>9.2f} {stats['mean']:>9.2f} {stats['max']:>8.0f}")
            vp.release()
            done += 1
            if progress:
                progress(done, total, f"volumetric: {method} {steps} steps")
    return rows


def run(quick: bool = False, progress=None, size=None, budgets=None) -> dict:
    """``umbra bench volumetric``: relative RMSE against time per method and budget, the
    reference (equi-angular, REF_STEPS x REF_SEEDS) from the same run."""
    w, h = size or ((240, 135) if quick else (480, 270))
    d = RenderSettings()
    budgets = {k: list(v) for k, v in (budgets or (QUICK if quick else BUDGETS)).items()}
    if quick and "naive" in budgets:
        budgets["naive"] = [s for s in budgets["naive"] if s <= 512]
    if d.vl_method in budgets and d.vl_steps not in budgets[d.vl_method]:
        budgets[d.vl_method] = sorted(budgets[d.vl_method] + [d.vl_steps])   # mark the default
    repeats = 3 if quick else 5
    ref_steps, ref_seeds = (1024, 2) if quick else (REF_STEPS, REF_SEEDS)
    ctx = create_headless()
    base = RenderSettings(width=w, height=h, ao=False, ao_blur=False, vl_half_res=False,
                          vl_filter=0.0, shadow_size=1024)
    r = Renderer(ctx, base)
    try:
        frame = make_frame()
        view = r.render(frame)
        acc = None
        for s in range(ref_seeds):
            vp = VolumetricPass(ctx, r.targets, base.with_(vl_method="equiangular",
                                                           vl_steps=ref_steps))
            vp.resize(w, h)
            vp.march(frame, type(view)(**{**view.__dict__, "time": 0.123 * (s + 1)}))
            img = r.read("volumetric_raw")[..., :3].astype(np.float64)
            acc = img if acc is None else acc + img
            vp.release()
        lum = (acc / ref_seeds).sum(axis=2)
        beam = lum > 0.01 * lum.max()
        scale = float(np.sqrt(np.mean(lum[beam] ** 2)))
        rows = sweep_budgets(ctx, r, base, frame, view, budgets, repeats, lum, beam, scale,
                             progress=progress)
    finally:
        r.release()
        ctx.release()
    table, curves = [], []
    for method, rs in rows.items():
        for x in rs:
            table.append([method, x["steps"], f"{100 * x['rel']:.2f} %",
                          round(x["time"] * 1e3, 3), round(x["mean"], 2), int(x["max"])])
        dflt = next(((x["time"] * 1e3, x["rel"]) for x in rs
                     if method == d.vl_method and x["steps"] == d.vl_steps), None)
        curves.append({"method": method, "points": [(x["time"] * 1e3, x["rel"]) for x in rs],
                       "labels": [str(x["steps"]) for x in rs], "default": dflt})
    speed = []
    for target in (0.20, 0.10, 0.05):
        cells = [f"{100 * target:.0f} %"]
        for method in ("clipped", "jittered", "equiangular"):
            s = equal_error_speedup(rows["naive"], rows[method], target * scale) \
                if method in rows and "naive" in rows else None
            cells.append(f"{s:.1f}x" if s else "n/a")
        speed.append(cells)
    return {"title": "Volumetric spotlights: march estimators against error and time",
            "tables": [{"name": "relative RMSE over beam pixels against the converged reference",
                        "columns": ["method", "steps", "rel. RMSE", "march ms", "spp mean",
                                    "spp max"], "rows": table},
                       {"name": "speedup over naive at equal error",
                        "columns": ["rel. RMSE", "clipped", "jittered", "equiangular"],
                        "rows": speed}],
            "curves": curves, "x_label": "march time per frame (ms)",
            "y_label": "relative RMSE over beam pixels",
            "notes": f"{w}x{h}, {len(LIGHTS)} lights, {int(beam.sum())} beam pixels; reference: "
                     f"equi-angular {ref_steps} steps x {ref_seeds} seeds; median of {repeats} runs.",
            "raw": rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", default="480x270")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="every other budget only")
    ap.add_argument("--plot", type=Path, default=ROOT / "docs" / "volumetric_bench.png")
    args = ap.parse_args(argv)
    w, h = (int(x) for x in args.size.split("x"))
    budgets = QUICK if args.quick else BUDGETS

    ctx = create_headless()
    base = RenderSettings(width=w, height=h, ao=False, ao_blur=False, vl_half_res=False,
                          vl_filter=0.0, shadow_size=1024)
    r = Renderer(ctx, base)
    frame = make_frame()
    view = r.render(frame)            # G-buffer and shadow maps, shared by every variant

    def march(settings, t=0.0):
        vp = VolumetricPass(ctx, r.targets, settings)
        vp.resize(w, h)
        v = view if t == 0.0 else type(view)(**{**view.__dict__, "time": t})
        vp.march(frame, v)
        return vp, v

    # converged reference
    acc = None
    for s in range(REF_SEEDS):
        vp, _ = march(base.with_(vl_method="equiangular", vl_steps=REF_STEPS), t=0.123 * (s + 1))
        img = r.read("volumetric_raw")[..., :3].astype(np.float64)
        acc = img if acc is None else acc + img
        vp.release()
    reference = acc / REF_SEEDS
    lum = reference.sum(axis=2)
    beam = lum > 0.01 * lum.max()
    print(f"# {w}x{h}, {len(LIGHTS)} lights, {int(beam.sum())} beam pixels, "
          f"reference: equiangular {REF_STEPS} steps x {REF_SEEDS} seeds")

    # the reference against adaptive quadrature on a few pixels (all lights summed)
    from umbra.engine.occlusion import Occluders
    occ = Occluders(BOXES[:, 0], BOXES[:, 1])
    depth = r.read("depth")[..., 0].astype(float)
    rng = np.random.default_rng(1)
    idx = np.argwhere(beam)
    checks = []
    for i, j in idx[rng.choice(len(idx), 6, replace=False)]:
        ndc = np.array([(j + 0.5) / w * 2 - 1, 1 - (i + 0.5) / h * 2, 1.0, 1.0])
        p = view.inv_proj.astype(float) @ ndc
        ray = p[:3] / p[3]
        ray = ray / -ray[2]
        length = np.linalg.norm(ray)
        d = view.inv_view[:3, :3].astype(float) @ (ray / length)
        q = sum(np.asarray(l.color) * ref.quadrature(l, view.eye.astype(float), d, depth[i, j] * length,
                                                     density=base.vl_density, occluders=occ)
                for l in LIGHTS)
        checks.append(abs(q.sum() - lum[i, j]) / q.sum())
    print(f"# reference vs quadrature on 6 pixels: max relative difference {max(checks):.2%}")

    print(f"{'method':<12} {'steps':>6} {'rmse':>10} {'rel rmse':>9} {'time ms':>9} "
          f"{'spp mean':>9} {'spp max':>8}")
    scale = float(np.sqrt(np.mean(lum[beam] ** 2)))
    rows = sweep_budgets(ctx, r, base, frame, view, budgets, args.repeats, lum, beam, scale,
                         print_rows=True)

    print("\n# speedup over naive at equal error (relative rmse)")
    for target in (0.20, 0.10, 0.05, 0.03, 0.02):
        parts = []
        for method in ("clipped", "jittered", "equiangular"):
            s = equal_error_speedup(rows["naive"], rows[method], target * scale)
            parts.append(f"{method} {s:.1f}x" if s else f"{method} n/a")
        print(f"rel rmse {target:.0%}: " + ", ".join(parts))

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for method, rs in rows.items():
            ax.loglog([x["time"] * 1e3 for x in rs], [x["rel"] for x in rs], "o-", label=method)
            for x in rs:
                ax.annotate(str(x["steps"]), (x["time"] * 1e3, x["rel"]), fontsize=6,
                            xytext=(3, 3), textcoords="offset points")
        ax.set_xlabel("march time per frame (ms, llvmpipe, median)")
        ax.set_ylabel("RMSE over beam pixels / RMS of reference")
        ax.set_title(f"Volumetric march, {w}x{h}, {len(LIGHTS)} lights (labels: step budget)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        args.plot.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.plot, dpi=120)
        print(f"\nplot: {args.plot}")
    except ImportError:
        pass
    r.release()
    return 0


if __name__ == "__main__":
    sys.exit(main())

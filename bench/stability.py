"""Numerical stability: float32 GLSL against float64 numpy, and NaN/Inf over every buffer.

1. **Cone math on the GPU**: ``shaders/tests/cone_parity.comp`` (the render passes'
   ``cone.glsl`` functions in a compute shader) on hard rays -- through the apex, along
   the axis, grazing the cone's surface, ending on the range sphere, from 10 km away --
   and random ones, against :mod:`umbra.engine.cone` in float64 on the same float32-rounded
   inputs: the worst segment error ``max(|dt_enter|, |dt_exit|) / scale`` (scale =
   max(1, range, |origin - apex|)) and the worst exposure error ``|dE| / max(1, I)``.
2. **Hard cameras**: the warehouse rendered (every pass, default settings) from straight
   down, straight up, at a lamp's apex, inside a box and 10 km away; every target the
   renderer can show is read back and its NaN and Inf values are counted. The count
   must be 0.

Usage: ``python bench/stability.py``; ``umbra bench stability`` runs :func:`run`.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from umbra.engine.cone import Spotlight, exposure, ray_segment  # noqa: E402

DEG = math.pi / 180


def hard_rays(n_random: int = 2048, seed: int = 3):
    """(lights, origins, directions, t_max, kind) of the hard cases plus random rays."""
    rng = np.random.default_rng(seed)
    lights, o, d, tm, kind = [], [], [], [], []

    def add(L, oo, dd, t, k):
        L = Spotlight(position=np.asarray(L.position, np.float32).astype(float),
                      direction=L.direction, outer_angle=L.outer_angle,
                      inner_angle=L.inner_angle, range=L.range, intensity=L.intensity)
        dd = np.asarray(dd, float)
        lights.append(L)
        o.append(np.asarray(oo, np.float32).astype(float))
        d.append(dd / np.linalg.norm(dd))
        tm.append(t)
        kind.append(k)

    for _ in range(64):
        outer = rng.uniform(2, 85)
        L = Spotlight(position=rng.uniform(-10, 10, 3), direction=rng.normal(size=3),
                      outer_angle=outer * DEG, inner_angle=outer * rng.uniform(0.3, 1) * DEG,
                      range=rng.uniform(1, 30), intensity=rng.uniform(0.1, 20))
        ax = np.asarray(L.direction, float)
        perp = np.cross(ax, [0.3, 1.0, 0.2])
        perp /= np.linalg.norm(perp)
        gen = ax * math.cos(L.outer_angle) + perp * math.sin(L.outer_angle)  # on the surface
        add(L, L.position, ax, np.inf, "from the apex along the axis")
        add(L, L.position - 5 * ax, ax, np.inf, "along the axis through the apex")
        add(L, L.position + gen * 0.5 * L.range - perp * 3.0, perp, np.inf, "grazing the surface")
        add(L, L.position + gen * L.range * 0.999 - ax * 2.0, ax, np.inf, "near the range sphere")
        far = L.position + rng.normal(size=3) / 1.0 * 1e4 / np.sqrt(3)
        add(L, far, L.position + ax * 0.5 * L.range - far, np.inf, "from 10 km away")
        add(L, L.position + ax * 0.3 * L.range, rng.normal(size=3), 1e-4, "tiny t_max")
    for _ in range(n_random):
        outer = rng.uniform(1, 80)
        L = Spotlight(position=rng.uniform(-20, 20, 3), direction=rng.normal(size=3),
                      outer_angle=outer * DEG, inner_angle=outer * rng.uniform(0.3, 1) * DEG,
                      range=rng.uniform(2, 25), intensity=rng.uniform(0, 5))
        oo = np.asarray(L.position) + rng.uniform(-30, 30, 3)
        add(L, oo, np.asarray(L.position) + np.asarray(L.direction) * 5 + rng.normal(0, 3, 3) - oo,
            np.inf if rng.uniform() > 0.3 else rng.uniform(0, 60), "random")
    return lights, np.array(o), np.array(d), np.array(tm), np.array(kind)


def glsl_vs_float64(ctx, n_random: int = 2048) -> list[dict]:
    from umbra.engine.gl.parity import parity_program, run_parity

    prog = parity_program(ctx)
    lights, o, d, tm, kind = hard_rays(n_random)
    d32 = d.astype(np.float32)
    res, _ = run_parity(ctx, prog, lights, o.astype(np.float32), d32, tm.astype(np.float32))
    nonfinite = int((~np.isfinite(res)).sum())
    g_te, g_tx, g_hit, g_e = res[:, 0], res[:, 1], res[:, 2] > 0.5, res[:, 3]
    d_in = d32.astype(float)
    f_te = np.zeros(len(o))
    f_tx = np.zeros(len(o))
    f_hit = np.zeros(len(o), bool)
    f_e = np.zeros(len(o))
    for i, L in enumerate(lights):    # float64 reference, one ray at a time (exact path)
        a, b, h = ray_segment(L, o[i:i + 1], d_in[i:i + 1], tm[i:i + 1], dtype=np.float64)
        f_te[i], f_tx[i], f_hit[i] = a[0], b[0], h[0]
        f_e[i] = exposure(L, o[i:i + 1], dtype=np.float64)[0]
    scale = np.array([max(1.0, L.range, float(np.linalg.norm(oo - L.position)))
                      for L, oo in zip(lights, o)])
    inten = np.array([max(1.0, L.intensity) for L in lights])
    both = g_hit & f_hit
    seg = np.where(both, np.maximum(np.abs(g_te - f_te), np.abs(g_tx - f_tx)) / scale, 0.0)
    # A hit decision may differ only on a degenerate (near-empty) interval.
    mism = g_hit != f_hit
    mism_len = np.where(mism, np.where(g_hit, g_tx - g_te, f_tx - f_te) / scale, 0.0)
    e_err = np.abs(g_e - f_e) / inten
    rows = []
    for k in list(dict.fromkeys(kind.tolist())) + ["all"]:
        m = np.ones(len(o), bool) if k == "all" else kind == k
        rows.append(dict(case=k, rays=int(m.sum()), hits=int((both & m).sum()),
                         worst_segment=float(seg[m].max(initial=0)),
                         worst_exposure=float(e_err[m].max(initial=0)),
                         hit_mismatches=int((mism & m).sum()),
                         worst_mismatch_length=float(np.abs(mism_len[m]).max(initial=0)),
                         nonfinite=int((~np.isfinite(res[m])).sum())))
    rows[-1]["nonfinite"] = nonfinite
    return rows


def hard_cameras(level):
    """Name -> Camera of the hard-camera set for ``level``."""
    from umbra.engine.frame import Camera

    lo, hi = np.asarray(level.world_min, float), np.asarray(level.world_max, float)
    c = (lo + hi) / 2
    lamp = level.lamps[0].light if level.lamps else None
    box = level.boxes[0]
    inside = (np.asarray(box.min) + np.asarray(box.max)) / 2
    cams = {
        "straight down": Camera(eye=(c[0], 20.0, c[1]), target=(c[0], 0.0, c[1])),
        "straight up": Camera(eye=(c[0], 0.5, c[1]), target=(c[0], 30.0, c[1])),
        "inside a box": Camera(eye=tuple(inside), target=tuple(inside + [1.0, -0.2, 0.5])),
        "10 km away": Camera(eye=(c[0] + 1e4, 50.0, c[1]), target=(c[0], 0.0, c[1]),
                             far=2e4),
    }
    if lamp is not None:
        p = np.asarray(lamp.position, float)
        cams["at a lamp's apex"] = Camera(eye=tuple(p), target=tuple(p + np.asarray(lamp.direction)))
    return cams


def nan_inf_counts(ctx, level_name: str = "warehouse", size=(160, 90)) -> list[dict]:
    from umbra.engine.gl.renderer import standard_renderer
    from umbra.engine.gl.settings import RenderSettings
    from umbra.game.level import load_level
    from umbra.game.view.scene import build_frame
    from umbra.paths import resolve_level

    level = load_level(resolve_level(level_name))
    r = standard_renderer(ctx, RenderSettings(width=size[0], height=size[1]))
    rows = []
    try:
        for name, cam in hard_cameras(level).items():
            r.render(build_frame(level, cam, 0.0))
            names = r.view_names()
            bad = {}
            for t in names:
                data = r.read(t)
                n = int((~np.isfinite(data)).sum())
                if n:
                    bad[t] = n
            rows.append(dict(camera=name, buffers=len(names), nonfinite=sum(bad.values()),
                             where=", ".join(f"{k}: {v}" for k, v in bad.items()) or "-"))
    finally:
        r.release()
    return rows


def run(quick: bool = False, progress=None) -> dict:
    """``umbra bench`` entry: the two stability tables."""
    from umbra.engine.gl.context import create_headless

    ctx = create_headless()
    try:
        par = glsl_vs_float64(ctx, 512 if quick else 4096)
        if progress:
            progress(1, 2, "stability: cone GLSL vs float64")
        cams = nan_inf_counts(ctx)
        if progress:
            progress(2, 2, "stability: hard cameras")
    finally:
        ctx.release()
    total = sum(r["nonfinite"] for r in cams)
    return {"title": "Numerical stability",
            "tables": [
                {"name": "cone.glsl (float32, GPU) against umbra.engine.cone in float64",
                 "columns": ["case", "rays", "hits", "worst |dt| / scale", "worst |dE| / max(1, I)",
                             "hit mismatches", "longest mismatched interval / scale", "NaN/Inf"],
                 "rows": [[r["case"], r["rays"], r["hits"], f"{r['worst_segment']:.2e}",
                           f"{r['worst_exposure']:.2e}", r["hit_mismatches"],
                           f"{r['worst_mismatch_length']:.2e}", r["nonfinite"]] for r in par]},
                {"name": "NaN/Inf over every buffer, hard cameras (warehouse, 160x90)",
                 "columns": ["camera", "buffers read", "NaN/Inf values", "where"],
                 "rows": [[r["camera"], r["buffers"], r["nonfinite"], r["where"]] for r in cams]}],
            "curves": [],
            "notes": f"NaN/Inf values over all hard-camera buffers: **{total}** (must be 0).",
            "nonfinite_total": total, "parity": par}


def main(argv=None) -> int:
    res = run()
    for t in res["tables"]:
        print(f"\n{t['name']}\n")
        print("| " + " | ".join(t["columns"]) + " |")
        print("|" + "---|" * len(t["columns"]))
        for r in t["rows"]:
            print("| " + " | ".join(str(c) for c in r) + " |")
    print("\n" + res["notes"])
    return 0


if __name__ == "__main__":
    sys.exit(main())

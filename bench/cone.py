"""Throughput of the cone model and CPU occlusion against a plain-Python baseline.

    python bench/cone.py [--rays N] [--points N] [--baseline N] [--repeats R]

Uses ``levels/stress.toml`` through ``umbra.game.level.load_level`` when both exist (its
boxes, its lamps and the guards' carried lights at ``SCENE_TIME`` on their patrols,
from ``umbra.game.view.scene.guard_poses_at`` and ``umbra.game.world.lights.level_lights``), else a synthetic scene of 12 lights and 160 boxes. The baseline is
the same maths per ray / per point / per box with the ``math`` module, timed in the
same run; both sides' results are compared so the speedup is for equal answers.
Timings belong here, never in tests.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from umbra.engine.cone import Spotlight, exposure, ray_segment  # noqa: E402
from umbra.engine.occlusion import END_EPS, Occluders, lit_exposure  # noqa: E402

SCENE_TIME = 7.0  # s into the guards' patrols


def load_scene(rng):
    try:
        from umbra.game.level import load_level
        from umbra.game.view.scene import guard_poses_at
        from umbra.game.world.lights import level_lights
        from umbra.paths import level_dir

        level = load_level(level_dir() / "stress.toml")
        # Lamps and the guards' carried lights at one moment of their patrols: what
        # detection evaluates every tick.
        pos, head = guard_poses_at(level, SCENE_TIME)
        lights = list(level_lights(level, pos, head, SCENE_TIME))
        if len(level.lamps) >= 12 and len(level.box_min) >= 100:
            return (f"levels/stress.toml at t = {SCENE_TIME:g} s ({len(level.lamps)} lamps + "
                    f"{len(level.guards)} guard lights)", lights, len(level.lamps),
                    level.box_min, level.box_max)
    except Exception as exc:  # loader not there yet, or no stress level
        print(f"(stress level unavailable: {exc}; using a synthetic scene)")
    lo = rng.uniform(0, 60, (160, 3)) * [1, 0, 1]
    hi = lo + rng.uniform(0.5, 4, (160, 3))
    lights = [Spotlight(position=[x, 3.0, z], direction=rng.normal(size=3) * [0.3, 0, 0.3] + [0, -1, 0],
                        outer_angle=math.radians(35), inner_angle=math.radians(25),
                        range=9.0, intensity=10.0)
              for x, z in rng.uniform(0, 60, (12, 2))]
    return "synthetic", lights, len(lights), lo, hi


# -- plain Python baseline ---------------------------------------------------------

def py_ray_segment(light, o, d, t_max=math.inf):
    """Per-ray scalar version of umbra.engine.cone's algorithm (math module only)."""
    B = light.basis().tolist()
    p = light.position.tolist()
    n = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    d = [x / n for x in d]
    r = [o[i] - p[i] for i in range(3)]
    ol = [sum(B[k][i] * r[i] for i in range(3)) for k in range(3)]
    dl = [sum(B[k][i] * d[i] for i in range(3)) for k in range(3)]
    c, R = light.cos_outer, light.range
    t0 = -sum(ol[i] * dl[i] for i in range(3))
    px, py, pz = (ol[i] + t0 * dl[i] for i in range(3))
    dx, dy, dz = dl
    big = 2 * R
    disc_b = R * R - (px * px + py * py + pz * pz)
    if disc_b < 0:
        return 0.0, 0.0, False
    sb = math.sqrt(disc_b)
    s2, c2 = (1 - c) * (1 + c), c * c
    A = s2 * dz * dz - c2 * (dx * dx + dy * dy)
    Bq = s2 * pz * dz - c2 * (px * dx + py * dy)
    C = s2 * pz * pz - c2 * (px * px + py * py)
    disc = Bq * Bq - A * C
    sq = math.sqrt(max(disc, 0.0))
    q = -(Bq + (sq if Bq >= 0 else -sq))
    near = C / q if q != 0 else 0.0
    far = q / A if abs(q) < big * abs(A) else (big if (A > 0) == (q >= 0) else -big)
    lo_r, hi_r = min(near, far), max(near, far)
    if A > 0:
        cl, ch = (-big, big) if disc < 0 else ((hi_r, big) if dz > 0 else (-big, lo_r))
    elif A == 0 and Bq == 0:
        cl, ch = (-big, big) if C >= 0 else (big, -big)
    else:
        cl, ch = (big, -big) if disc < 0 else (lo_r, hi_r)
    if dz != 0:
        zr = -pz / dz if abs(pz) < big * abs(dz) else ((-big) if (pz > 0) == (dz > 0) else big)
        hl, hh = (zr, big) if dz > 0 else (-big, zr)
    else:
        hl, hh = (-big, big) if pz >= 0 else (big, -big)
    te = max(t0 + max(-sb, cl, hl), 0.0)
    tx = min(t0 + min(sb, ch, hh), t_max)
    return (te, tx, True) if tx > te else (0.0, 0.0, False)


def py_exposure(light, x):
    r = [x[i] - light.position[i] for i in range(3)]
    d = math.sqrt(sum(v * v for v in r))
    ct = sum(r[i] * light.direction[i] for i in range(3)) / d if d > 0 else 1.0
    co, ci = light.cos_outer, light.cos_inner
    if ci == co:
        a = 1.0 if ct >= co else 0.0
    else:
        t = min(max((ct - co) / (ci - co), 0.0), 1.0)
        a = t * t * (3 - 2 * t)
    w = min(max(1 - (d / light.range) ** 4, 0.0), 1.0)
    return light.intensity * a * w * w / (d * d + 1)


def py_segment_blocked(a, b, boxes):
    d = [b[i] - a[i] for i in range(3)]
    for lo, hi in boxes:
        u0, u1 = END_EPS, 1 - END_EPS
        for k in range(3):
            if d[k] == 0:
                if not lo[k] < a[k] < hi[k]:
                    break
            else:
                v0, v1 = (lo[k] - a[k]) / d[k], (hi[k] - a[k]) / d[k]
                u0, u1 = max(u0, min(v0, v1)), min(u1, max(v0, v1))
        else:
            if u0 < u1:
                return True
    return False


def py_lit(lights, boxes, x):
    total = 0.0
    for L in lights:
        e = py_exposure(L, x)
        if e > 0 and not py_segment_blocked(x, L.position.tolist(), boxes):
            total += e
    return total


def interleaved(variants: dict, repeats: int) -> dict:
    """Time every variant the same way: ``repeats`` rounds, each running every variant
    once in turn (interleaved, so load drifts hit all alike). Returns name -> (median s,
    min s, last result)."""
    times = {k: [] for k in variants}
    out = {}
    for _ in range(repeats):
        for k, fn in variants.items():
            t = time.perf_counter()
            out[k] = fn()
            times[k].append(time.perf_counter() - t)
    return {k: (float(np.median(v)), float(np.min(v)), out[k]) for k, v in times.items()}


def measure(rays=200_000, points=20_000, baseline=2_000, repeats=5, log=print):
    """Rows ``(what, items per second, baseline per second, note)``; rates from the median
    of ``repeats`` interleaved rounds, numpy and the Python loop timed identically."""
    rng = np.random.default_rng(0)
    name, lights, n_lamps, bmin, bmax = load_scene(rng)
    occ = Occluders(bmin, bmax)
    lo = bmin.min(axis=0)
    hi = bmax.max(axis=0)
    log(f"scene: {name}, {len(lights)} lights, {len(bmin)} boxes, "
        f"extent {np.round(hi - lo, 1).tolist()} m; median of {repeats} interleaved rounds")
    nb = baseline
    rows = []

    # rays from camera-like origins through the first light's volume
    L = lights[0]
    o = L.position + rng.uniform(-15, 15, (rays, 3))
    tgt = L.position + L.direction * rng.uniform(0, L.range, (rays, 1)) + rng.normal(0, 2, (rays, 3))
    d = tgt - o
    ol, dl = o[:nb].tolist(), d[:nb].tolist()
    r = interleaved({
        "f64": lambda: ray_segment(L, o, d),
        "f32": lambda: ray_segment(L, o, d, dtype=np.float32),
        "py": lambda: [py_ray_segment(L, ol[i], dl[i]) for i in range(nb)],
    }, repeats)
    r64 = r["f64"][2]
    rpy = np.array(r["py"][2], dtype=float)
    agree = np.max(np.abs(rpy[:, :2] - np.stack([r64[0][:nb], r64[1][:nb]], 1)))
    base = nb / r["py"][0]
    rows.append(("ray_segment float64", rays / r["f64"][0], base, f"{r64[2].mean():.0%} hit"))
    rows.append(("ray_segment float32", rays / r["f32"][0], base, ""))
    rows.append(("ray_segment Python loop", base, base, f"max |dt| vs numpy {agree:.1e} m"))

    # exposure * visibility at player-height points over the level
    pts = np.column_stack([rng.uniform(lo[0], hi[0], points),
                           rng.uniform(0.0, 1.8, points),
                           rng.uniform(lo[2], hi[2], points)])
    # the hard case for occlusion: every point under some lamp, most of them lit
    k = rng.integers(0, len(lights), points)
    cen = np.array([lights[i].position for i in k])
    near = cen + rng.uniform(-4, 4, (points, 3)) * [1, 0, 1]
    near[:, 1] = rng.uniform(0.0, 1.8, points)
    boxes = list(zip(bmin.tolist(), bmax.tolist()))
    lamps = lights[:n_lamps]
    pl, nl_ = pts[:nb].tolist(), near[:nb].tolist()
    r = interleaved({
        "lit": lambda: lit_exposure(occ, lights, pts),
        "lit_py": lambda: [py_lit(lights, boxes, pl[i]) for i in range(nb)],
        "near": lambda: lit_exposure(occ, lights, near),
        "near_py": lambda: [py_lit(lights, boxes, nl_[i]) for i in range(nb)],
        "lamps": lambda: lit_exposure(occ, lamps, pts),
        "lamps_py": lambda: [py_lit(lamps, boxes, pl[i]) for i in range(nb)],
        "exp": lambda: np.sum([exposure(Lk, pts) for Lk in lights], axis=0),
        "exp_py": lambda: [sum(py_exposure(Lk, pl[i]) for Lk in lights) for i in range(nb)],
    }, repeats)

    def row(what, key, note):
        rate, b = points / r[key][0], nb / r[key + "_py"][0]
        err = np.max(np.abs(np.array(r[key + "_py"][2]) - np.asarray(r[key][2])[:nb]))
        rows.append((what, rate, b, f"{note}baseline {b:,.0f}/s, max |dE| vs numpy {err:.1e}"))
        return rate

    nl = len(lights)
    all_rate = row(f"lit_exposure ({nl} lights)", "lit", f"{np.mean(r['lit'][2] > 0):.0%} lit, ")
    row("lit_exposure, under lights", "near", f"{np.mean(r['near'][2] > 0):.0%} lit, ")
    lamp_rate = row(f"lit_exposure ({n_lamps} lamps only)", "lamps",
                    f"{np.mean(r['lamps'][2] > 0):.0%} lit, ")
    row(f"exposure only ({nl} lights)", "exp", "no occlusion, ")
    log(f"lit_exposure: {nl} lights cost {lamp_rate / all_rate:.1f}x more per point than the "
        f"{n_lamps} lamps alone")
    return rows


def format_rows(rows) -> str:
    lines = [f"| {'what':<30} | {'per second':>12} | {'speedup':>8} | note",
             f"|{'-' * 32}|{'-' * 14}|{'-' * 10}|------"]
    for what, rate, b, note in rows:
        lines.append(f"| {what:<30} | {rate:>12,.0f} | {rate / b:>7.1f}x | {note}")
    return "\n".join(lines)


def run(quick: bool = False, progress=None) -> dict:
    """``umbra bench`` entry: the throughput table as plain data."""
    notes = []
    kw = {"rays": 20_000, "points": 2_000, "baseline": 300, "repeats": 3} if quick else {}
    rows = measure(log=notes.append, **kw)
    if progress:
        progress(1, 1, "cone")
    return {"title": "Cone model and CPU occlusion throughput",
            "tables": [{"name": "throughput", "columns": ["what", "per second", "speedup", "note"],
                        "rows": [[w, round(rate), round(rate / b, 1), note] for w, rate, b, note in rows]}],
            "curves": [], "notes": "\n".join(notes)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rays", type=int, default=200_000)
    ap.add_argument("--points", type=int, default=20_000)
    ap.add_argument("--baseline", type=int, default=2_000, help="rays/points for the Python loop")
    ap.add_argument("--repeats", type=int, default=5,
                    help="interleaved rounds; every variant's rate is the median over them")
    args = ap.parse_args(argv)
    rows = measure(args.rays, args.points, args.baseline, args.repeats)
    print()
    print(format_rows(rows))


if __name__ == "__main__":
    main()

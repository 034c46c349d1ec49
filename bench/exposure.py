"""The player's light meter: sample points per player against error and time per query.

The game's meter is the largest exposure E (``umbra.game.world.detection.point_exposure``:
ambient + every spotlight's cone exposure times its ray-cast visibility) over sample
points on the player's body. This sweep measures how many points that needs:

* **cone-math meter, k = 1, 3, 5, 9 points** on the body's vertical axis, from the feet
  (y = 0) to 0.1 m under the top, evenly spaced and nested (the 1-point meter is the
  centre, 3 adds feet and head as the game does standing, 5 and 9 halve the spacing);
* **reference**: the same meter over 65 points (the 9-point grid refined 8 times), the
  dense limit of the body-axis maximum;
* **GPU read-back probe** (like The Dark Mod's light gem: render the player's
  surroundings and read the light back): a 32 x 32 ``direct`` view straight down at
  the player's feet, rendered once per light with only that light (the player's body
  not drawn), each light's Lambert factor and colour divided out, summed: the
  renderer's shadow-mapped E at the feet. It sees only the floor under the player, so
  it also gets the error of a 1-point meter at the feet; its error against the cone math
  at the same feet point is reported separately (shadow-map and float32 error only).

Error: relative, ``|meter - reference| / reference`` (the reference includes ambient, so
it is never 0), median and 95th percentile over player positions on lit, walkable floor
of the shipped levels, guards at their patrol start. Time: wall clock per query (one
player's meter, as one game step computes it), median over interleaved rounds.

Usage: ``python bench/exposure.py [--quick] [--no-probe]`` (prints the table);
``umbra bench exposure`` runs :func:`run` and writes the plot.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from umbra.game.level import load_level  # noqa: E402
from umbra.game.world import Arena, new_world  # noqa: E402
from umbra.game.world.detection import point_exposure  # noqa: E402
from umbra.paths import resolve_level  # noqa: E402

POINTS = (1, 3, 5, 9)
"""Sample points per player of the meter variants (nested grids on the body axis)."""
DENSE = 65
DEFAULT_POINTS = 3          # what the game uses standing (feet, centre, head)
LEVELS = ("warehouse", "courtyard")
PROBE_SIZE = 32
PROBE_HEIGHT = 2.5          # m above the feet
PROBE_FOV = 8.0             # degrees: the 32 px view covers about 0.35 m of floor


def axis_heights(k: int, top: float) -> np.ndarray:
    """Heights (k,) of a k-point meter: nested evenly spaced grids on [0, top]."""
    if k == 1:
        return np.array([0.5 * top])
    return np.linspace(0.0, top, k)


def scene(name: str, n_positions: int, seed: int = 0):
    """Level, lights, occluders and player positions on lit walkable floor."""
    level = load_level(resolve_level(name))
    arena = Arena.from_level(level)
    world = new_world(arena, seed=0)
    lights = tuple(world.lights())
    grid = arena.paths.grid if hasattr(arena.paths, "grid") else None
    if grid is None:
        from umbra.game.level.walkgrid import WalkGrid
        grid = WalkGrid.from_level(level)
    cells = grid.to_world(np.argwhere(grid.free))
    rng = np.random.default_rng(seed)
    cand = cells[rng.permutation(len(cells))[: 40 * n_positions]]
    cand = cand + rng.uniform(-0.5, 0.5, cand.shape) * grid.cell
    top = level.tuning.player_height - 0.1
    # Keep positions where some light reaches the body (the meter has something to get
    # right); the dark floor is ambient everywhere and every variant is exact there.
    pts = np.concatenate([np.column_stack([np.full(DENSE, x), axis_heights(DENSE, top),
                                           np.full(DENSE, z)]) for x, z in cand])
    e = point_exposure(arena.occluders, lights, pts, 0.0).reshape(len(cand), DENSE)
    lit = cand[e.max(axis=1) > 1e-3][:n_positions]
    return level, arena, lights, lit, top


def meter(arena, lights, xz, heights, ambient) -> float:
    pts = np.column_stack([np.full(len(heights), xz[0]), heights, np.full(len(heights), xz[1])])
    return float(point_exposure(arena.occluders, lights, pts, ambient).max())


class Probe:
    """The GPU read-back probe: per light, a PROBE_SIZE^2 ``direct`` view of the floor at
    the feet; E = sum over lights of direct / (colour * Lambert) at the centre pixels."""

    def __init__(self, ctx, level):
        from umbra.engine.gl.renderer import standard_renderer
        from umbra.engine.gl.settings import RenderSettings

        self.level = level
        self.r = standard_renderer(ctx, RenderSettings(
            width=PROBE_SIZE, height=PROBE_SIZE, ao=False, vl=False, shadow_cache=False))
        self.ctx = ctx

    def __call__(self, lights, xz) -> float:
        from dataclasses import replace

        from umbra.engine.frame import Camera
        from umbra.game.view.scene import build_frame

        feet = np.array([xz[0], 0.0, xz[1]])
        cam = Camera(eye=(xz[0], PROBE_HEIGHT, xz[1] + 1e-3), target=tuple(feet),
                     fov_y=PROBE_FOV, near=0.05, far=10.0)
        base = build_frame(self.level, cam, 0.0, show_exit=False)
        c = PROBE_SIZE // 2
        total = 0.0
        for light in lights:
            frame = replace(base, spotlights=(light,))
            self.r.render(frame)
            px = self.r.read("direct")[c - 1:c + 1, c - 1:c + 1, :3].astype(float).mean(axis=(0, 1))
            to_light = np.asarray(light.position, float) - feet
            lam = max(to_light[1] / np.linalg.norm(to_light), 0.0)     # floor normal (0, 1, 0)
            col = float(np.mean(light.color))
            if lam > 1e-6 and col > 0:
                total += float(px.mean()) / (col * lam)
        return total

    def release(self):
        self.r.release()


def _median_time(fn, items, rounds_out: list) -> None:
    t = time.perf_counter()
    for it in items:
        fn(it)
    rounds_out.append((time.perf_counter() - t) / max(len(items), 1))


def sweep(quick: bool = False, probe: bool = True, progress=None, levels=LEVELS,
          n_positions: int | None = None, rounds: int | None = None) -> dict:
    """Measure every variant on every level; returns raw per-variant numbers."""
    n_positions = n_positions or (12 if quick else 60)
    rounds = rounds or (2 if quick else 5)
    ctx = None
    if probe:
        try:
            from umbra.engine.gl.context import create_headless
            ctx = create_headless()
        except Exception as exc:   # no GL here: the cone-math rows still run
            probe = False
            probe_error = f"{type(exc).__name__}: {exc}"
    variants = [f"meter, {k} point{'s' * (k > 1)}" for k in POINTS]
    if probe:
        variants.append("GPU probe 32x32")
    errs = {v: [] for v in variants}
    times = {v: [] for v in variants}
    probe_vs_feet = []
    total_steps = len(levels) * (rounds + 1)
    done = 0
    for name in levels:
        level, arena, lights, pos, top = scene(name, n_positions)
        amb = level.ambient
        ref = np.array([meter(arena, lights, p, axis_heights(DENSE, top), amb) for p in pos])
        fns = {f"meter, {k} point{'s' * (k > 1)}":
               (lambda p, h=axis_heights(k, top): meter(arena, lights, p, h, amb)) for k in POINTS}
        pr = None
        if probe:
            pr = Probe(ctx, level)
            fns["GPU probe 32x32"] = lambda p: amb + pr(lights, p)
        for v, fn in fns.items():
            vals = np.array([fn(p) for p in pos])
            errs[v] += list(np.abs(vals - ref) / ref)
            if v == "GPU probe 32x32":
                feet = np.array([meter(arena, lights, p, np.zeros(1), amb) for p in pos])
                probe_vs_feet += list(np.abs(vals - feet) / feet)
        done += 1
        if progress:
            progress(done, total_steps, f"exposure: {name} errors")
        per = {v: [] for v in fns}
        for _ in range(rounds):
            for v, fn in fns.items():        # interleaved
                _median_time(fn, pos, per[v])
            done += 1
            if progress:
                progress(done, total_steps, f"exposure: {name} timing")
        for v in fns:
            times[v].append(statistics.median(per[v]))
        if pr is not None:
            pr.release()
    if ctx is not None:
        ctx.release()
    out = {"variants": variants, "errors": errs, "times": times, "levels": list(levels),
           "positions_per_level": n_positions, "rounds": rounds,
           "probe_vs_feet": probe_vs_feet}
    if not probe and "probe_error" in locals():
        out["probe_error"] = probe_error
    return out


def run(quick: bool = False, progress=None, probe: bool = True, **kw) -> dict:
    """``umbra bench`` entry: the exposure table and the error-against-time curve."""
    raw = sweep(quick, probe, progress, **kw)
    rows, points = [], []
    for v in raw["variants"]:
        e = np.array(raw["errors"][v])
        t_us = 1e6 * float(np.mean(raw["times"][v]))
        mean, med, p95 = float(e.mean()), float(np.median(e)), float(np.percentile(e, 95))
        rows.append([v, round(t_us, 1), f"{100 * mean:.3f} %", f"{100 * med:.3f} %",
                     f"{100 * p95:.2f} %", f"{100 * float(e.max()):.2f} %"])
        points.append((v, t_us, mean))   # the mean: the median of the finer meters is 0
    meters = [(t, e) for v, t, e in points if v.startswith("meter")]
    default = next((t, e) for v, t, e in points if v == f"meter, {DEFAULT_POINTS} points")
    curves = [{"method": "cone-math meter (1, 3, 5, 9 points)", "points": meters,
               "default": default, "labels": [str(k) for k in POINTS]}]
    probe_pts = [(t, e) for v, t, e in points if v.startswith("GPU")]
    if probe_pts:
        curves.append({"method": "GPU read-back probe 32x32", "points": probe_pts, "default": None})
    notes = [f"{raw['positions_per_level']} lit positions per level ({', '.join(raw['levels'])}), "
             f"guards at their patrol start; reference: {DENSE} points on the body axis; time: "
             f"median of {raw['rounds']} interleaved rounds, per query (one player's meter)."]
    if raw["probe_vs_feet"]:
        pf = np.array(raw["probe_vs_feet"])
        notes.append(f"The probe against the cone math at the same feet point (shadow-map and "
                     f"float32 error only): median {100 * np.median(pf):.3f} %, 95th percentile "
                     f"{100 * np.percentile(pf, 95):.2f} %.")
    if raw.get("probe_error"):
        notes.append(f"No GPU probe rows: no OpenGL context ({raw['probe_error']}).")
    return {"title": "Light meter: sample points per player",
            "tables": [{"name": "error against the 65-point reference, time per query",
                        "columns": ["variant", "us per query", "mean error", "median",
                                    "95th pct", "max"], "rows": rows}],
            "curves": curves, "x_label": "time per query (us)",
            "y_label": "mean relative error vs 65-point meter",
            "notes": "\n\n".join(notes), "raw": raw}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-probe", action="store_true", help="skip the GPU read-back probe")
    args = ap.parse_args(argv)
    res = run(args.quick, probe=not args.no_probe)
    t = res["tables"][0]
    print("| " + " | ".join(t["columns"]) + " |")
    print("|" + "---|" * len(t["columns"]))
    for r in t["rows"]:
        print("| " + " | ".join(str(c) for c in r) + " |")
    print()
    print(res["notes"])
    return 0


if __name__ == "__main__":
    sys.exit(main())

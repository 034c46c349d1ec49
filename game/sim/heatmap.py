"""``umbra sim --heatmap``: where many episodes went, drawn on the level's floor plan.

Two panels over the same top-down plan (boxes, meshes' footprints, exit, start, patrol
routes; x to the right, z downward as in ``umbra level map``):

* left, the time-averaged light field at 0.85 m (lamps and the guards' carried lights,
  occluded; :class:`umbra.game.sim.batched.LightField`), with the level's ``see_threshold``
  contour;
* right, how densely the players' paths covered the floor (world-ticks per cell, log
  scale; :class:`umbra.game.sim.batched.Coverage`) and a cross where each caught episode
  ended.

Boxes that block walking are filled grey; overhead ones (lintels over doors) are dashed
outlines. Guards' routes are red lines, the start a blue dot, the exit green; each
lamp's switch is a yellow square (dark grey: its lamp is off at the start) with a thin
line to its lamp.

matplotlib only (imported here, in the function), no GL.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


SWITCH_ON = (1.0, 0.84, 0.25)
SWITCH_OFF = (0.38, 0.4, 0.46)


def draw_switches(ax, level) -> None:
    """Each switch: a square (yellow, or grey for a lamp off at the start) and a thin line
    to its lamp."""
    for lamp in level.lamps:
        if lamp.switch is None:
            continue
        sw, lp = np.asarray(lamp.switch, float), np.asarray(lamp.light.position, float)
        ax.plot([sw[0], lp[0]], [sw[1], lp[2]], color=(0.85, 0.8, 0.55), lw=0.7, alpha=0.9)
        ax.plot(*sw, marker="s", ms=6, mfc=SWITCH_ON if lamp.on else SWITCH_OFF, mec="k",
                mew=0.8, ls="")


def _plan(ax, level, lo, hi) -> None:
    """The level's plan on ``ax``: boxes (overhead ones outlined), meshes, the exit, the
    start and the patrols."""
    from matplotlib.patches import Polygon, Rectangle

    from umbra.game.level.walkgrid import blocks_walking, mesh_footprints

    for b in level.boxes:
        solid = blocks_walking(b.min, b.max)   # else overhead (a lintel): outline only
        ax.add_patch(Rectangle((b.min[0], b.min[2]), b.max[0] - b.min[0], b.max[2] - b.min[2],
                               fc=(0.55, 0.55, 0.6, 0.9) if solid else "none",
                               ec="k" if solid else (0.6, 0.6, 0.65), lw=0.4,
                               ls="-" if solid else "--"))
    for fp in mesh_footprints(level.meshes):   # the polygons collision uses
        ax.add_patch(Polygon(fp.polygon, closed=True, fc=(0.5, 0.6, 0.5, 0.8), ec="k", lw=0.4))
    e0, e1 = np.asarray(level.exit_min, float), np.asarray(level.exit_max, float)
    ax.add_patch(Rectangle(e0, *(e1 - e0), fc=(0.2, 0.8, 0.4, 0.35), ec=(0.1, 0.6, 0.3), lw=1.2))
    ax.plot(*level.player_start, marker="o", ms=6, mfc=(0.3, 0.6, 1.0), mec="w", ls="")
    draw_switches(ax, level)
    for g in level.guards:
        p = np.asarray(g.patrol, float)
        if g.mode == "loop":
            p = np.vstack([p, p[:1]])
        ax.plot(p[:, 0], p[:, 1], color=(0.9, 0.25, 0.25), lw=0.9, alpha=0.8)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(hi[1], lo[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")


def save_heatmap(out, level, coverage, light, results, title: str = "") -> None:
    """Write the two-panel PNG to ``out``.

    Parameters
    ----------
    out : str or Path
    level : Level
    coverage : umbra.game.sim.batched.Coverage
    light : umbra.game.sim.batched.LightField
    results : list of EpisodeResult
        Caught episodes are marked where the player ended.
    title : str
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    lo, hi = np.asarray(level.world_min, float), np.asarray(level.world_max, float)
    extent = (lo[0], hi[0], hi[1], lo[1])          # z grows downward
    w, h = hi - lo
    fig, axes = plt.subplots(1, 2, figsize=(2 * min(7.0, 0.35 * w + 2), min(6.5, 0.35 * h + 1.6)),
                             dpi=110, constrained_layout=True)

    ax = axes[0]
    field = light.mean
    im = ax.imshow(field, extent=extent, cmap="inferno", interpolation="nearest",
                   vmin=0.0, vmax=max(float(field.max()), 1e-6))
    if field.max() > level.tuning.see_threshold > field.min():
        xs = lo[0] + (np.arange(field.shape[1]) + 0.5) * light.cell
        zs = lo[1] + (np.arange(field.shape[0]) + 0.5) * light.cell
        ax.contour(xs, zs, field, levels=[level.tuning.see_threshold], colors="c", linewidths=0.8)
    _plan(ax, level, lo, hi)
    ax.set_title(f"time-averaged light ({light.samples} samples; cyan: see_threshold)", fontsize=9)
    fig.colorbar(im, ax=ax, shrink=0.8, label="exposure")

    ax = axes[1]
    counts = coverage.counts.astype(float)
    ext2 = (coverage.lo[0], coverage.lo[0] + coverage.shape[0] * coverage.cell,
            coverage.lo[1] + coverage.shape[1] * coverage.cell, coverage.lo[1])
    if counts.max() > 0:
        im2 = ax.imshow(np.where(counts > 0, counts, np.nan), extent=ext2, cmap="viridis",
                        norm=LogNorm(vmin=1, vmax=counts.max()), interpolation="nearest")
        fig.colorbar(im2, ax=ax, shrink=0.8, label="world-ticks per cell")
    caught = np.array([r.player_pos for r in results if r.status == "caught"], float).reshape(-1, 2)
    _plan(ax, level, lo, hi)
    if len(caught):
        ax.plot(caught[:, 0], caught[:, 1], ls="", marker="x", ms=6, mew=1.6, color=(1.0, 0.1, 0.1),
                label=f"caught ({len(caught)})")
        ax.legend(loc="upper right", fontsize=8, framealpha=0.8)
    ax.set_title(f"path density and captures ({len(results)} episodes)", fontsize=9)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.savefig(Path(out))
    plt.close(fig)

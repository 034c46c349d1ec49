"""The light field a level map shows: every spotlight's irradiance on a floor grid, and
the overlay surfaces (warm light, threshold outline) that draw it.

Uses the same cone model and occlusion as detection (:mod:`umbra.engine.cone`,
:mod:`umbra.engine.occlusion`), so the map's lit floor is the floor that gets you seen.
"""

from __future__ import annotations

import math

import numpy as np

FLOOR_Y = 0.02          # sample the lit footprint just above the floor plane
MAX_SAMPLES = 250_000   # floor samples for the light overlay (then smooth-scaled)
LIGHT_COLOR = (255, 178, 72)       # warm overlay
THRESHOLD_COLOR = (255, 110, 40)
PANEL_W = 250           # legend panel width (px)


def map_lights(level) -> list[tuple[str, object]]:
    """(label, Spotlight) of every lamp lit when the level starts (``on``) and of each
    guard's light at its first patrol point, facing the second."""
    from umbra.game.world.lights import guard_spotlight

    out = [(lamp.name, lamp.light) for lamp in level.lamps if lamp.on]
    for g in level.guards:
        p0, p1 = np.asarray(g.patrol[0], float), np.asarray(g.patrol[1], float)
        heading = math.atan2(p1[1] - p0[1], p1[0] - p0[0])
        out.append((g.name, guard_spotlight(g.light, p0, heading)))
    return out


def _fallback_visibility(bmin, bmax, light, points):
    """Boxes-only slab test, used only while umbra.engine.occlusion is not available."""
    a = np.asarray(light.position, float)
    d = np.asarray(points, float) - a
    vis = np.ones(len(d))
    for lo, hi in zip(bmin, bmax):
        with np.errstate(divide="ignore", invalid="ignore"):
            t1, t2 = (lo - a) / d, (hi - a) / d
        t1 = np.where(np.isnan(t1), -np.inf, t1)
        t2 = np.where(np.isnan(t2), np.inf, t2)
        tn = np.minimum(t1, t2).max(axis=1)
        tf = np.maximum(t1, t2).min(axis=1)
        vis[(tn <= tf) & (tf > 1e-6) & (tn < 1 - 1e-6)] = 0.0
    return vis


def _occluders(level):
    """umbra.engine.occlusion.Occluders of the level's boxes (and meshes where supported)."""
    try:
        from umbra.engine.occlusion import Occluders
    except ImportError:  # umbra.engine.occlusion not there yet: boxes and mesh bounds only
        mins = np.vstack([level.box_min] + [m.bounds[0] for m in level.meshes])
        maxs = np.vstack([level.box_max] + [m.bounds[1] for m in level.meshes])
        return ("fallback", mins, maxs)

    bmin, bmax = level.box_min, level.box_max
    if level.meshes:
        import trimesh

        meshes = [trimesh.Trimesh(vertices=np.array(m.vertices), faces=np.array(m.faces),
                                  process=False) for m in level.meshes]
        return Occluders(bmin, bmax, meshes=meshes)
    return Occluders(bmin, bmax)


def floor_irradiance(level, points_xz: np.ndarray, lights=None) -> np.ndarray:
    """Summed irradiance ``sum_l exposure_l * visibility_l`` at floor points (N, 2).

    Only points inside a light's lit volume are ray-cast for visibility, so the cost
    follows the lit area, not the floor area times the number of lights."""
    from umbra.engine.cone import exposure
    try:
        from umbra.engine.occlusion import visibility
    except ImportError:
        def visibility(occ, light, points):
            return _fallback_visibility(occ[1], occ[2], light, points)

    pts_xz = np.asarray(points_xz, float).reshape(-1, 2)
    pts = np.column_stack([pts_xz[:, 0], np.full(len(pts_xz), FLOOR_Y), pts_xz[:, 1]])
    if lights is None:
        lights = [light for _, light in map_lights(level)]
    occ = _occluders(level)
    total = np.zeros(len(pts))
    for light in lights:
        # Cheap pre-cull by the range ball before the exact cone exposure.
        near = np.linalg.norm(pts - np.asarray(light.position, float), axis=1) <= light.range
        if not near.any():
            continue
        idx = np.nonzero(near)[0]
        e = np.asarray(exposure(light, pts[idx]), float)
        lit = e > 0
        if not lit.any():
            continue
        idx, e = idx[lit], e[lit]
        vis = np.asarray(visibility(occ, light, pts[idx]), float)
        total[idx] += e * vis
    return total


def light_overlay(pg, level, scale, w_px, h_px):
    """RGBA surface of the world area: warm light with alpha following irradiance."""
    lo = np.asarray(level.world_min, float)
    step = max(1, int(math.ceil(math.sqrt(w_px * h_px / MAX_SAMPLES))))
    nx, nz = max(1, w_px // step), max(1, h_px // step)
    xs = lo[0] + (np.arange(nx) + 0.5) * (w_px / nx) / scale
    zs = lo[1] + (np.arange(nz) + 0.5) * (h_px / nz) / scale
    gx, gz = np.meshgrid(xs, zs, indexing="ij")
    e = floor_irradiance(level, np.column_stack([gx.ravel(), gz.ravel()])).reshape(nx, nz)
    thr = float(level.tuning.see_threshold)
    # Opacity: a soft saturating curve so both faint fringes and hot spots read.
    e_ref = max(3.0 * thr, 0.3)
    alpha = 225.0 * (1.0 - np.exp(-e / e_ref))
    surf = pg.Surface((nx, nz), pg.SRCALPHA)
    rgb = pg.surfarray.pixels3d(surf)
    # Hotter light tends to white.
    heat = np.clip(e / (8.0 * e_ref), 0.0, 1.0)[..., None]
    col = np.array(LIGHT_COLOR, float) * (1 - heat) + np.array([255.0, 250.0, 225.0]) * heat
    rgb[...] = col.astype(np.uint8)
    del rgb
    a = pg.surfarray.pixels_alpha(surf)
    a[...] = alpha.astype(np.uint8)
    del a
    if (nx, nz) != (w_px, h_px):
        surf = pg.transform.smoothscale(surf, (w_px, h_px))
    above = e >= thr if thr > 0 else e > 0
    return surf, above, (nx, nz)


def threshold_outline(pg, above, shape, w_px, h_px):
    """Pixels on the boundary of the "seen" region (irradiance >= see_threshold)."""
    edge = np.zeros_like(above)
    edge[1:, :] |= above[1:, :] != above[:-1, :]
    edge[:, 1:] |= above[:, 1:] != above[:, :-1]
    surf = pg.Surface(shape, pg.SRCALPHA)
    if edge.any():
        rgb = pg.surfarray.pixels3d(surf)
        rgb[...] = THRESHOLD_COLOR
        del rgb
        a = pg.surfarray.pixels_alpha(surf)
        a[...] = np.where(edge, 235, 0).astype(np.uint8)
        del a
    if shape != (w_px, h_px):
        surf = pg.transform.scale(surf, (w_px, h_px))
    return surf

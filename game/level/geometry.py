"""Geometric checks of a level: points and patrols clear of footprints, exit reachable.

Run by the loader after the structural checks, on the elements that passed them.
"""

from __future__ import annotations

import numpy as np

from game.level.checker import _pt
from game.level.walkgrid import (
    DEFAULT_CELL,
    Footprint,
    WalkGrid,
    blocks_walking,
    box_footprint,
    mesh_footprint,
)


def _inside_world(q, wmin, wmax) -> bool:
    return bool((q >= wmin).all() and (q <= wmax).all())


def _check_point(ck, p, q, wmin, wmax, footprints, radius, who) -> bool:
    """Point must be inside the world and at least `radius` from every footprint."""
    if not _inside_world(q, wmin, wmax):
        ck.err(p, f"point {_pt(q)} is outside the world {_pt(wmin)}-{_pt(wmax)}")
        return False
    ok = True
    for fp in footprints:
        d = float(fp.distance(q))
        if d == 0.0:
            ck.err(p, f"point {_pt(q)} is inside {fp.label}")
            ok = False
        elif d < radius - 1e-9:
            ck.err(p, f"point {_pt(q)} is {d:.2f} m from {fp.label}; "
                      f"{who} needs {radius:.2f} m of clearance")
            ok = False
    edge = min(q[0] - wmin[0], q[1] - wmin[1], wmax[0] - q[0], wmax[1] - q[1])
    if ok and edge < radius - 1e-9:
        ck.err(p, f"point {_pt(q)} is {edge:.2f} m from the edge of the world; "
                  f"{who} needs {radius:.2f} m of clearance")
        ok = False
    return ok


def check_geometry(ck, wmin, wmax, start, emin, emax, boxes, meshes, lamps, guards,
                   radius):
    """Record every geometric problem of the parsed elements on ``ck``."""
    fps: list[Footprint] = [box_footprint(b.name, b.min, b.max) for b in boxes
                            if blocks_walking(b.min, b.max)]
    fps += [mesh_footprint(m.name, m.vertices) for m in meshes if blocks_walking(*m.bounds)]

    for i, m in enumerate(meshes):
        lo, hi = m.bounds
        if (hi[[0, 2]] < wmin).any() or (lo[[0, 2]] > wmax).any():
            ck.err(f"mesh[{i}]", f"mesh '{m.name}' lies entirely outside the world")

    start_ok = start is not None and _check_point(ck, "player.start", start, wmin, wmax, fps,
                                                  radius, "the player")

    exit_ok = False
    if emin is not None:
        if not (_inside_world(emin, wmin, wmax) and _inside_world(emax, wmin, wmax)):
            ck.err("exit", f"exit zone {_pt(emin)}-{_pt(emax)} extends outside the world "
                           f"{_pt(wmin)}-{_pt(wmax)}")
        else:
            exit_ok = True
            if start is not None and (start >= emin).all() and (start <= emax).all():
                ck.err("player.start", f"point {_pt(start)} is inside the exit zone")

    for i, lamp in enumerate(lamps):
        q = np.asarray(lamp.light.position, float)
        for b in boxes:
            if (q > b.min).all() and (q < b.max).all():
                ck.err(f"lamp[{i}].position", f"lamp {_pt(q)} is inside box '{b.name}'")

    for g, guard in enumerate(guards):
        p = f"guard[{g}].patrol"
        pts = guard.patrol
        pts_ok = [_check_point(ck, f"{p}[{k}]", q, wmin, wmax, fps, radius, "a guard")
                  for k, q in enumerate(pts)]
        segs = [(k, k + 1) for k in range(len(pts) - 1)]
        if guard.mode == "loop" and len(pts) > 2:
            segs.append((len(pts) - 1, 0))
        for a, b in segs:
            if not (pts_ok[a] and pts_ok[b]):
                continue
            for fp in fps:
                d = fp.segment_distance(pts[a], pts[b])
                if d == 0.0:
                    ck.err(f"{p}[{a}->{b}]", f"segment {_pt(pts[a])} -> {_pt(pts[b])} "
                                             f"crosses {fp.label}")
                elif d < radius - 1e-9:
                    ck.err(f"{p}[{a}->{b}]", f"segment {_pt(pts[a])} -> {_pt(pts[b])} passes "
                                             f"{d:.2f} m from {fp.label}; a guard needs "
                                             f"{radius:.2f} m of clearance")

    if start_ok and exit_ok:
        grid = WalkGrid.from_footprints(wmin, wmax, fps, cell=DEFAULT_CELL, radius=radius)
        labels = grid.rect_labels(emin, emax)
        if not (labels > 0).any():
            ck.err("exit", f"exit zone {_pt(emin)}-{_pt(emax)} has no walkable floor "
                           f"(covered by geometry)")
        elif grid.component(start) == 0:
            ck.err("player.start", f"point {_pt(start)} has no walkable floor around it")
        elif not grid.reachable_rect(start, emin, emax):
            ck.err("exit", f"exit zone {_pt(emin)}-{_pt(emax)} cannot be reached on foot "
                           f"from the player start {_pt(start)} (walk grid {DEFAULT_CELL:g} m, "
                           f"player radius {radius:g} m)")

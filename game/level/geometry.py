"""Geometric checks of a level: points and patrols clear of footprints, exit reachable.

Run by the loader after the structural checks, on the elements that passed them. Every
message carries its place on the floor (a point, a segment or a rectangle) so that
``umbra level map`` can mark it.

Patrol points and segments are checked against all footprints at once
(:class:`umbra.game.level.walkgrid.PolygonSet`: one numpy pass per guard), not one Python
call per segment and footprint; ``method="loop"`` keeps the per-pair version
(``tests/test_level_geometry.py`` checks both give the same messages;
``python bench/level_load.py`` times them).

Reachability is proved on a walk grid of :func:`umbra.game.level.walkgrid.check_cell`
(0.05 m), with the start and the exit zone joined to it by exact segment clearances, so
any opening at least ``2 * radius + 2 * cell`` wide counts as open.
"""

from __future__ import annotations

import numpy as np

from umbra.game.level.checker import point_str
from umbra.game.level.walkgrid import (
    Footprint,
    PolygonSet,
    WalkGrid,
    box_footprints,
    check_cell,
    mesh_footprints,
)

METHODS = ("vectorised", "loop")


def _inside_world(q, wmin, wmax) -> bool:
    return bool((q >= wmin).all() and (q <= wmax).all())


def _point_distances(points, fps, polys, method, within):
    if method == "loop":
        return np.array([[float(fp.distance(q)) for fp in fps] for q in points]).reshape(
            len(points), len(fps))
    return polys.point_distances(points, within)


def _segment_distances(a, b, fps, polys, method, within):
    if method == "loop":
        return np.array([[fp.segment_distance(p, q) for fp in fps]
                         for p, q in zip(a, b)]).reshape(len(a), len(fps))
    return polys.segment_distances(a, b, within)


def _check_points(ck, paths, pts, wmin, wmax, fps, polys, radius, who, method) -> np.ndarray:
    """Each point must be inside the world and at least ``radius`` from every footprint.

    Returns (N,) bool: which points passed."""
    pts = np.asarray(pts, float).reshape(-1, 2)
    ok = np.ones(len(pts), bool)
    inside = (pts >= wmin).all(axis=1) & (pts <= wmax).all(axis=1)
    d = _point_distances(pts, fps, polys, method, radius) if fps else np.zeros((len(pts), 0))
    for k, (p, q) in enumerate(zip(paths, pts)):
        where = ("point", tuple(q))
        if not inside[k]:
            ck.err(p, f"point {point_str(q)} is outside the world {point_str(wmin)}-{point_str(wmax)}", where)
            ok[k] = False
            continue
        for f in np.flatnonzero(d[k] < radius - 1e-9):
            if d[k, f] == 0.0:
                ck.err(p, f"point {point_str(q)} is inside {fps[f].label}", where)
            else:
                ck.err(p, f"point {point_str(q)} is {d[k, f]:.2f} m from {fps[f].label}; "
                          f"{who} needs {radius:.2f} m of clearance", where)
            ok[k] = False
        edge = min(q[0] - wmin[0], q[1] - wmin[1], wmax[0] - q[0], wmax[1] - q[1])
        if ok[k] and edge < radius - 1e-9:
            ck.err(p, f"point {point_str(q)} is {edge:.2f} m from the edge of the world; "
                      f"{who} needs {radius:.2f} m of clearance", where)
            ok[k] = False
    return ok


def _labels(fps, limit=4) -> str:
    names = [fp.label for fp in fps[:limit]]
    more = len(fps) - limit
    return ", ".join(names) + (f" and {more} more" if more > 0 else "")


def check_geometry(ck, wmin, wmax, start, emin, emax, boxes, meshes, lamps, guards,
                   radius, method: str = "vectorised", use_radius: float = 1.0):
    """Record every geometric problem of the parsed elements on ``ck``.

    ``method`` is ``"vectorised"`` (default) or ``"loop"`` (one distance call per
    point/segment and footprint: the former algorithm, same messages in the same order).
    ``use_radius`` is how far (m) from a lamp's switch the player may stand to work it.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    fps: list[Footprint] = box_footprints(boxes)
    fps += mesh_footprints(meshes)   # each mesh's hull over the blocking band
    polys = PolygonSet.of([fp.polygon for fp in fps])

    for i, m in enumerate(meshes):
        lo, hi = m.bounds
        if (hi[[0, 2]] < wmin).any() or (lo[[0, 2]] > wmax).any():
            ck.err(f"mesh[{i}]", f"mesh '{m.name}' lies entirely outside the world",
                   ("rect", (tuple(lo[[0, 2]]), tuple(hi[[0, 2]]))))

    start_ok = start is not None and bool(_check_points(
        ck, ["player.start"], [start], wmin, wmax, fps, polys, radius, "the player",
        method)[0])

    exit_ok = False
    if emin is not None:
        rect = ("rect", (tuple(emin), tuple(emax)))
        if not (_inside_world(emin, wmin, wmax) and _inside_world(emax, wmin, wmax)):
            ck.err("exit", f"exit zone {point_str(emin)}-{point_str(emax)} extends outside the world "
                           f"{point_str(wmin)}-{point_str(wmax)}", rect)
        else:
            exit_ok = True
            if start is not None and (start >= emin).all() and (start <= emax).all():
                ck.err("player.start", f"point {point_str(start)} is inside the exit zone",
                       ("point", tuple(start)))

    if lamps and boxes:   # every lamp against every box at once; messages in box order
        bmin = np.array([b.min for b in boxes], float)
        bmax = np.array([b.max for b in boxes], float)
        for i, lamp in enumerate(lamps):
            q = np.asarray(lamp.light.position, float)
            for k in np.flatnonzero((q > bmin).all(axis=1) & (q < bmax).all(axis=1)):
                ck.err(f"lamp[{i}].position", f"lamp {point_str(q)} is inside box '{boxes[k].name}'",
                       ("point", (float(q[0]), float(q[2]))))

    for g, guard in enumerate(guards):
        p = f"guard[{g}].patrol"
        pts = np.asarray(guard.patrol, float)
        pts_ok = _check_points(ck, [f"{p}[{k}]" for k in range(len(pts))], pts, wmin, wmax,
                               fps, polys, radius, "a guard", method)
        segs = [(k, k + 1) for k in range(len(pts) - 1)]
        if guard.mode == "loop" and len(pts) > 2:
            segs.append((len(pts) - 1, 0))
        segs = [(a, b) for a, b in segs if pts_ok[a] and pts_ok[b]]
        if not segs or not fps:
            continue
        ia = np.array([a for a, _ in segs])
        ib = np.array([b for _, b in segs])
        d = _segment_distances(pts[ia], pts[ib], fps, polys, method, radius)
        for s, f in zip(*np.nonzero(d < radius - 1e-9)):   # row-major: segment, then footprint
            a, b = int(ia[s]), int(ib[s])
            where = ("segment", (tuple(pts[a]), tuple(pts[b])))
            if d[s, f] == 0.0:
                ck.err(f"{p}[{a}->{b}]", f"segment {point_str(pts[a])} -> {point_str(pts[b])} "
                                         f"crosses {fps[f].label}", where)
            else:
                ck.err(f"{p}[{a}->{b}]", f"segment {point_str(pts[a])} -> {point_str(pts[b])} passes "
                                         f"{d[s, f]:.2f} m from {fps[f].label}; a guard needs "
                                         f"{radius:.2f} m of clearance", where)

    switches_ok = _check_switch_points(ck, lamps, wmin, wmax, fps, polys)
    grid = None
    if start_ok and (exit_ok or switches_ok):
        grid = WalkGrid.from_footprints(wmin, wmax, fps, cell=check_cell(wmin, wmax),
                                        radius=radius)
    if start_ok and exit_ok:
        check_reachable(ck, wmin, wmax, start, emin, emax, fps, radius, grid)
    if start_ok and switches_ok:
        check_switches_reachable(ck, grid, start, lamps, switches_ok, use_radius)


SWITCH_SHARE_DISTANCE = 0.05
"""Two switches closer than this (m, one walk-grid cell) are one switch point: an error."""


def _check_switch_points(ck, lamps, wmin, wmax, fps, polys) -> dict:
    """Each switch inside the world, not inside a footprint, not another lamp's switch.

    Returns {lamp index: switch point} of the switches that passed."""
    ok = {}
    for i, lamp in enumerate(lamps):
        if lamp.switch is None:
            continue
        q = np.asarray(lamp.switch, float)
        p, where = f"lamp[{i}].switch", ("point", tuple(q))
        if not _inside_world(q, wmin, wmax):
            ck.err(p, f"point {point_str(q)} is outside the world {point_str(wmin)}-{point_str(wmax)}", where)
            continue
        d = polys.point_distances(q[None], 0.01)[0] if fps else np.zeros(0)
        inside = np.flatnonzero(d <= 0.0)
        if len(inside):
            ck.err(p, f"point {point_str(q)} is inside {fps[inside[0]].label}", where)
            continue
        other = next((j for j, r in ok.items()
                      if np.linalg.norm(r - q) < SWITCH_SHARE_DISTANCE), None)
        if other is not None:
            ck.err(p, f"point {point_str(q)} is already the switch of lamp[{other}] "
                      f"'{lamps[other].name}'; each lamp needs its own switch", where)
            continue
        ok[i] = q
    return ok


def check_switches_reachable(ck, grid, start, lamps, switches: dict, use_radius) -> None:
    """The player must be able to walk to within ``use_radius`` of every switch.

    A switch counts as reachable when a free walk-grid cell of the start's component
    has its centre within ``use_radius`` of the switch point (the player can stand
    there: the grid is inflated by the player's radius)."""
    la = grid.component(start)
    if la == 0:
        return   # reported with the exit
    for i, q in switches.items():
        c = grid.to_cell(q)
        r = int(np.ceil(use_radius / grid.cell)) + 1
        i0, i1 = max(c[0] - r, 0), min(c[0] + r + 1, grid.shape[0])
        j0, j1 = max(c[1] - r, 0), min(c[1] + r + 1, grid.shape[1])
        labels = np.zeros(0, int)
        if i0 < i1 and j0 < j1:
            ii, jj = np.nonzero(grid.free[i0:i1, j0:j1])
            cells = np.column_stack([ii + i0, jj + j0])
            near = np.linalg.norm(grid.to_world(cells) - q, axis=1) <= use_radius
            labels = grid.labels_at(cells[near])
        p, where = f"lamp[{i}].switch", ("point", tuple(q))
        if len(labels) == 0:
            ck.err(p, f"switch {point_str(q)} has no floor within the use radius {use_radius:g} m "
                      f"where the player (radius {grid.radius:g} m) can stand", where)
        elif not (labels == la).any():
            walls = grid.blockers(int(labels[0]))
            by = f": it is closed off by {_labels(walls)}" if walls else ""
            ck.err(p, f"switch {point_str(q)} cannot be reached on foot from the player start "
                      f"{point_str(start)}{by}", where)


def check_reachable(ck, wmin, wmax, start, emin, emax, fps, radius, grid=None) -> None:
    """The exit zone must hold a point the player can stand on, reachable from the start.

    ``grid`` is the level's walk grid at :func:`check_cell` when the caller has built it."""
    cell = check_cell(wmin, wmax)
    if grid is None:
        grid = WalkGrid.from_footprints(wmin, wmax, fps, cell=cell, radius=radius)
    rect = ("rect", (tuple(emin), tuple(emax)))
    reach = grid.rect_reach_labels(emin, emax)
    if len(reach) == 0:
        # Nowhere in the zone is the player's centre `radius` clear: say of what.
        ps = PolygonSet.of([fp.polygon for fp in fps])
        corners = np.array([emin, [emax[0], emin[1]], emax, [emin[0], emax[1]]], float)
        d = ps.segment_distances(corners, np.roll(corners, -1, axis=0)).min(axis=0) \
            if fps else np.zeros(0)
        # A footprint entirely inside the zone touches no edge of it.
        inside = [(fp.polygon >= emin).all() and (fp.polygon <= emax).all() for fp in fps]
        near = [fp for f, fp in enumerate(fps) if d[f] < radius or inside[f]]
        edge = min(emin[0] - wmin[0], emin[1] - wmin[1], wmax[0] - emax[0],
                   wmax[1] - emax[1]) < radius
        what = [_labels(near)] if near else []
        if edge:
            what.append("the edge of the world")
        ck.err("exit", f"exit zone {point_str(emin)}-{point_str(emax)} has no point where the player "
                       f"(radius {radius:g} m) can stand: all of it is closer than "
                       f"{radius:g} m to " + (" or ".join(what) or "geometry"), rect)
        return
    la = grid.component(start)
    if la == 0:
        ck.err("player.start", f"point {point_str(start)} is in a pocket of free floor smaller than "
                               f"the walk grid's {cell:g} m cells: the player cannot move from "
                               f"it", ("point", tuple(start)))
    elif la not in reach:
        walls = grid.blockers(la)
        by = f" by {_labels(walls)}" if walls else ""
        ck.err("exit", f"exit zone {point_str(emin)}-{point_str(emax)} cannot be reached on foot from the "
                       f"player start {point_str(start)}: the start's area is closed off{by} "
                       f"(no opening is {2 * radius + 2 * cell:g} m wide: the player's "
                       f"{2 * radius:g} m plus two {cell:g} m walk-grid cells; player radius "
                       f"{radius:g} m)", rect)

"""Compiled form (numba) of a guard's path request after its shortest-path tree, for
:meth:`umbra.game.world.pathing.PathFinder.path`: snapping the ends to the grid
(:func:`near_cell`), walking the tree back and string pulling (:func:`pulled`).

Each function does the float operations of the plain-Python form in
:mod:`umbra.game.world.pathing` and :mod:`umbra.game.level.walkgrid` (``nearest_free``,
``is_free``, ``to_world``, ``clear_segments``, numpy's ``linspace``, ``norm``,
``allclose``) in the same order, so the same cells, the same tests and the same
waypoints, bit for bit (``tests/test_pathing_compiled.py`` compares the two on every
bundled level). Not a rule of the step (the path finder is shared by both forms of
it), so it has no reference twin.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from umbra.game.world.compiled.common import JIT


@njit(**JIT)
def near_cell(x, z, max_dist, origin, cell, free):
    """Flat index ``i * nz + j`` of the free cell whose centre is closest to (x, z)
    within ``max_dist`` (the first in row-major order on a tie), or -1: ``nearest_free``."""
    nx, nz = free.shape
    ci = int(np.floor((x - origin[0]) / cell))
    cj = int(np.floor((z - origin[1]) / cell))
    r = int(np.ceil(max_dist / cell)) + 1
    i0, i1 = max(ci - r, 0), min(ci + r + 1, nx)
    j0, j1 = max(cj - r, 0), min(cj + r + 1, nz)
    best, best_d = -1, np.inf
    for i in range(i0, i1):
        for j in range(j0, j1):
            if free[i, j]:
                dx = (origin[0] + (i + 0.5) * cell) - x
                dz = (origin[1] + (j + 0.5) * cell) - z
                d = np.sqrt(dx * dx + dz * dz)
                if d < best_d:
                    best, best_d = i * nz + j, d
    if best < 0 or not best_d <= max_dist:
        return -1
    return best


@njit(**JIT)
def cell_free(x, z, origin, cell, free):
    """Whether the cell holding (x, z) is free (False off the grid): ``is_free``."""
    nx, nz = free.shape
    i = np.floor((x - origin[0]) / cell)
    j = np.floor((z - origin[1]) / cell)
    return 0 <= i < nx and 0 <= j < nz and free[int(i), int(j)]


@njit(**JIT)
def _point_polygon(px, pz, v, solid):
    """Distance from (px, pz) to the padded convex polygon ``v`` (K, 2); 0 inside it."""
    K = v.shape[0]
    d = np.inf
    inside = solid
    for k in range(K):
        k1 = (k + 1) % K
        e0, e1 = v[k1, 0] - v[k, 0], v[k1, 1] - v[k, 1]
        a0, a1 = px - v[k, 0], pz - v[k, 1]
        ee = max(e0 * e0 + e1 * e1, 1e-300)
        t = min(max((a0 * e0 + a1 * e1) / ee, 0.0), 1.0)
        q0, q1 = a0 - t * e0, a1 - t * e1
        d = min(d, np.sqrt(q0 * q0 + q1 * q1))
        if not e0 * a1 - e1 * a0 >= 0:
            inside = False
    return 0.0 if inside else d


@njit(**JIT)
def _segment_polygon(ax, az, bx, bz, v, solid):
    """Distance from segment a-b to the padded convex polygon ``v``; 0 on a proper
    crossing (footprints' ``_pair_segment_distance``)."""
    K = v.shape[0]
    d = min(_point_polygon(ax, az, v, solid), _point_polygon(bx, bz, v, solid))
    u0, u1 = bx - ax, bz - az
    uu = max(u0 * u0 + u1 * u1, 1e-300)
    dv = np.inf
    cross = False
    for k in range(K):
        k1 = (k + 1) % K
        e0, e1 = v[k1, 0] - v[k, 0], v[k1, 1] - v[k, 1]
        w0, w1 = v[k, 0] - ax, v[k, 1] - az
        t = min(max((w0 * u0 + w1 * u1) / uu, 0.0), 1.0)
        q0, q1 = w0 - t * u0, w1 - t * u1
        dv = min(dv, np.sqrt(q0 * q0 + q1 * q1))
        n0, n1 = v[k, 0] + e0, v[k, 1] + e1            # v + e, as numpy forms it
        o1 = u0 * (v[k, 1] - az) - u1 * (v[k, 0] - ax)
        o2 = u0 * (n1 - az) - u1 * (n0 - ax)
        ex, ez = ax + u0, az + u1                       # a + u
        o3 = e0 * (az - v[k, 1]) - e1 * (ax - v[k, 0])
        o4 = e0 * (ez - v[k, 1]) - e1 * (ex - v[k, 0])
        if o1 * o2 < 0 and o3 * o4 < 0:
            cross = True
    return 0.0 if cross else min(d, dv)


@njit(**JIT)
def clear(ax, az, bx, bz, lo, hi, radius, verts, solid, pmin, pmax):
    """Whether the walker's centre can move straight from a to b: ``clear_segments``
    (ends inside the world shrunk by ``radius``, ``lo``/``hi`` its corners less and plus
    1e-9; every footprint whose box lies within ``radius`` at least ``radius`` away)."""
    if not (ax >= lo[0] and az >= lo[1] and bx >= lo[0] and bz >= lo[1]):
        return False
    if not (ax <= hi[0] and az <= hi[1] and bx <= hi[0] and bz <= hi[1]):
        return False
    sx0, sx1 = min(ax, bx), max(ax, bx)
    sz0, sz1 = min(az, bz), max(az, bz)
    for f in range(verts.shape[0]):
        if sx0 <= pmax[f, 0] + radius and sz0 <= pmax[f, 1] + radius and \
                sx1 >= pmin[f, 0] - radius and sz1 >= pmin[f, 1] - radius:
            if not _segment_polygon(ax, az, bx, bz, verts[f], solid[f]) >= radius - 1e-9:
                return False
    return True


@njit(**JIT)
def _sampled(ax, az, bx, bz, m, origin, cell, free):
    """Whether every one of ``m`` samples ``a + t (b - a)`` (t numpy's ``linspace(0, 1,
    m)``) lies in a free cell: :func:`umbra.game.world.compiled.gridline.sampled_free`."""
    nx, nz = free.shape
    dx, dz = bx - ax, bz - az
    step = 1.0 / (m - 1)
    for k in range(m):
        t = 1.0 if k == m - 1 else k * step
        i = np.floor(((ax + t * dx) - origin[0]) / cell)
        j = np.floor(((az + t * dz) - origin[1]) / cell)
        if i < 0 or j < 0 or i >= nx or j >= nz or not free[int(i), int(j)]:
            return False
    return True


@njit(**JIT)
def _farthest(pts, i, n, origin, cell, free, lo, hi, radius, verts, solid, pmin, pmax):
    """Offset (>= 1) of the farthest later point ``pts[i + k]`` in sampled line of sight
    of ``pts[i]`` and clear by the radius (1, the next point, when none is); the sample
    count is the one the longest segment needs, as the plain form's."""
    longest = 0.0
    for k in range(i + 1, n):
        dx, dz = pts[k, 0] - pts[i, 0], pts[k, 1] - pts[i, 1]
        longest = max(longest, np.sqrt(dx * dx + dz * dz))
    m = max(int(np.ceil(longest / (cell / 4))) + 1, 2)
    for k in range(n - 1, i + 1, -1):
        if _sampled(pts[i, 0], pts[i, 1], pts[k, 0], pts[k, 1], m, origin, cell, free) and \
                clear(pts[i, 0], pts[i, 1], pts[k, 0], pts[k, 1], lo, hi, radius, verts, solid,
                      pmin, pmax):
            return k - i
    return 1


@njit(**JIT)
def pulled(a, b, src, dst, pred, cells, origin, cell, free, lo, hi, radius, verts, solid,
           pmin, pmax):
    """The smoothed path from ``a`` to ``b`` along the tree ``pred`` (from node ``src``
    to ``dst``, reachable, src != dst): the cell centres of the tree's chain, its ends
    replaced by ``a`` and ``b`` where those are walkable, ``a`` put first unless the
    chain starts there (``allclose``), string-pulled; returns the waypoints after ``a``."""
    n = 1
    node = dst
    while node != src:
        node = pred[node]
        n += 1
    pts = np.empty((n + 1, 2))
    node = dst
    for k in range(n, 0, -1):     # slot 0 is for a
        pts[k, 0] = origin[0] + (cells[node, 0] + 0.5) * cell
        pts[k, 1] = origin[1] + (cells[node, 1] + 0.5) * cell
        node = pred[node]
    if cell_free(a[0], a[1], origin, cell, free):
        pts[1, 0], pts[1, 1] = a[0], a[1]
    if cell_free(b[0], b[1], origin, cell, free):
        pts[n, 0], pts[n, 1] = b[0], b[1]
    same = abs(pts[1, 0] - a[0]) <= 1e-8 + 1e-5 * abs(a[0]) and \
        abs(pts[1, 1] - a[1]) <= 1e-8 + 1e-5 * abs(a[1])
    first = 1
    if not same:
        first = 0
        pts[0, 0], pts[0, 1] = a[0], a[1]
    total = n + 1 - first
    p = pts[first:]
    if total <= 2:
        return p[1:].copy()
    keep = np.empty(total, np.int64)
    keep[0], kept, i = 0, 1, 0
    while i < total - 1:
        i = i + _farthest(p, i, total, origin, cell, free, lo, hi, radius, verts, solid,
                          pmin, pmax)
        keep[kept] = i
        kept += 1
    out = np.empty((kept - 1, 2))
    for k in range(1, kept):
        out[k - 1, 0], out[k - 1, 1] = p[keep[k], 0], p[keep[k], 1]
    return out

"""Compiled form (numba) of :func:`umbra.game.world.mesh_walls.deepest_mesh`.

Same rule, same float operations in the same order, on the arrays of
:meth:`umbra.game.world.mesh_walls.MeshWalls.as_tuple`; called by the player's push-out in
:mod:`umbra.game.world.compiled.move`. numpy's tie rules are written out (``np.maximum(t, 0.0)``
is ``0.0`` on a tie, as in :mod:`umbra.game.world.compiled.common`); no fastmath.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from umbra.game.world.compiled.common import INF, JIT


@njit(**JIT)
def deepest_mesh(p0, p1, radius, walls):
    """(depth, push x, push z) of the disc at (p0, p1) against its deepest polygon."""
    vertices, edges, edge2, length, normal, lo, hi = walls
    M, K = length.shape
    best, jb, q0, q1 = -INF, -1, 0.0, 0.0
    for j in range(M):
        if not (p0 >= lo[j, 0] - radius and p0 <= hi[j, 0] + radius
                and p1 >= lo[j, 1] - radius and p1 <= hi[j, 1] + radius):
            continue
        nearest, n0, n1 = INF, 0.0, 0.0
        gap, g = INF, -1
        inside = True
        for i in range(K):
            if not length[j, i] > 0:
                continue
            e0, e1 = edges[j, i, 0], edges[j, i, 1]
            a0, a1 = p0 - vertices[j, i, 0], p1 - vertices[j, i, 1]
            t = (a0 * e0 + a1 * e1) / edge2[j, i]
            t = t if t > 0.0 else 0.0          # np.maximum(t, 0.0)
            t = t if t < 1.0 else 1.0          # np.minimum(t, 1.0)
            d0, d1 = a0 - t * e0, a1 - t * e1
            dist = np.hypot(d0, d1)
            if dist < nearest:
                nearest, n0, n1 = dist, d0, d1
            side = (e0 * a1 - e1 * a0) / length[j, i]
            if side < 0.0:
                inside = False
            if side < gap:
                gap, g = side, i
        if inside or nearest == 0.0:
            depth = INF
        else:
            depth = radius - nearest
        if jb < 0 or depth > best:
            best, jb = depth, j
            if depth == INF:
                q0 = normal[j, g, 0] * (gap + radius)
                q1 = normal[j, g, 1] * (gap + radius)
            else:
                q0, q1 = n0 / nearest * depth, n1 / nearest * depth
    return best, q0, q1

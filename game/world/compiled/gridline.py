"""Compiled form (numba) of a sampled line of sight on the walk grid, for
:meth:`umbra.game.world.pathing.PathFinder.line_of_sight` (guards' string pulling).

The same float operations as :meth:`umbra.game.level.walkgrid.WalkGrid.is_free` of the
sample points, so the same cells; a segment stops at its first blocked sample. Not a
rule of the step (the path finder is static per level), so it has no reference twin:
:mod:`umbra.game.world.pathing`'s tests compare its paths with a fresh search's.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from umbra.game.world.compiled.common import JIT


@njit(**JIT)
def sampled_free(a, b, t, origin, cell, free):
    """Whether every point a + t (b - a) of each segment lies in a free cell: the
    arithmetic of ``grid.is_free(a[:, None] + t[None, :, None] * (b - a)[:, None])``
    (same float operations, so the same cells), stopping at a segment's first blocked one."""
    S, m = a.shape[0], t.shape[0]
    nx, nz = free.shape
    out = np.ones(S, np.bool_)
    for s in range(S):
        dx, dz = b[s, 0] - a[s, 0], b[s, 1] - a[s, 1]
        for k in range(m):
            i = np.floor(((a[s, 0] + t[k] * dx) - origin[0]) / cell)
            j = np.floor(((a[s, 1] + t[k] * dz) - origin[1]) / cell)
            if i < 0 or j < 0 or i >= nx or j >= nz or not free[int(i), int(j)]:
                out[s] = False
                break
    return out

"""Compiled (numba) walk-grid rasters: boxes' clearance and 4-connected components.

:func:`clear_of_boxes` is the loop of :meth:`umbra.game.level.walkgrid.WalkGrid.from_footprints`
over axis-aligned box footprints in one call (the same index ranges and float operations,
so the same cells); :func:`runs4` labels the free cells' 4-connected components as
:func:`scipy.ndimage.label` does (the same numbers: components counted in the order of
their first cell in C order), as labelled runs of each row, which :func:`labels_at`
reads for a few cells (the loader's checks) and :func:`label4` spreads on a grid. A level of a few dozen boxes paid ~20 us of numpy calls
per box and per grid, and scipy's labelling ~1 ms on the loader's 0.05 m grid.
``tests/test_walkgrid_compiled.py`` compares both with the numpy forms on every bundled
level and on generated ones.

The kernels are self-contained (no jitted helper from another file), so numba's own
disk cache, keyed by this file, is never stale.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


def _can_cache() -> bool:
    """Whether numba has a folder to cache kernels in (else they compile per process)."""
    try:
        njit(cache=True)(_can_cache_probe)
    except RuntimeError:
        return False
    return True


def _can_cache_probe():   # pragma: no cover (never called: only where numba would cache)
    pass


JIT = dict(cache=_can_cache(), nogil=True)


@njit(**JIT)
def clear_of_boxes(free, cx, cz, lo, cell, radius, bmin, bmax):
    """Clear, in place, each cell of ``free`` (nx, nz) whose centre (cx[i], cz[j]) is
    closer than ``radius`` to one of the floor rectangles bmin[k]-bmax[k] ((F, 2) each).

    Per rectangle, only the cells whose centre can be within ``radius`` of it, with the
    index bounds and the per-axis distances of the numpy form in its order of operations.
    """
    nx, nz = free.shape
    r2 = radius * radius
    for k in range(bmin.shape[0]):
        i0 = max(int(math.floor((bmin[k, 0] - radius - lo[0]) / cell)), 0)
        i1 = min(int(math.ceil((bmax[k, 0] + radius - lo[0]) / cell)) + 1, nx)
        j0 = max(int(math.floor((bmin[k, 1] - radius - lo[1]) / cell)), 0)
        j1 = min(int(math.ceil((bmax[k, 1] + radius - lo[1]) / cell)) + 1, nz)
        for i in range(i0, i1):
            dx = max(max(bmin[k, 0] - cx[i], cx[i] - bmax[k, 0]), 0.0)
            for j in range(j0, j1):
                dz = max(max(bmin[k, 1] - cz[j], cz[j] - bmax[k, 1]), 0.0)
                if not dx * dx + dz * dz >= r2:
                    free[i, j] = False


@njit(**JIT)
def _root(runs, r):
    """The root run of run ``r`` (column 3 holds each run's parent), halving the path."""
    while runs[r, 3] != r:
        runs[r, 3] = runs[runs[r, 3], 3]
        r = runs[r, 3]
    return r


@njit(**JIT)
def runs4(free):
    """The 4-connected components of the True cells of ``free`` (2-D) as labelled runs:
    (runs (R, 3) int64 of row, first and end column, label (R,) int32 of each run,
    row_start (nx + 1,) int64: row i's runs are ``row_start[i]:row_start[i + 1]``,
    count). Labels number the components 1, 2, ... in the C order of their first cell
    (:func:`scipy.ndimage.label`'s numbers with its default structure).

    A run joins the runs of the row before that overlap it (union-find, the earlier run
    the root), so a component's root is its first run in C order; a walk grid of rooms
    has a few runs per row, and the cells are read once."""
    nx, nz = free.shape
    runs = np.empty((4 * nx + 16, 4), np.int64)   # row, first, end, parent; grown as needed
    row_start = np.empty(nx + 1, np.int64)
    n_runs, prev0 = 0, 0
    for i in range(nx):
        row_start[i] = n_runs
        j = 0
        while j < nz:
            if not free[i, j]:
                j += 1
                continue
            j0 = j
            while j < nz and free[i, j]:
                j += 1
            if n_runs == runs.shape[0]:
                more = np.empty((2 * n_runs, 4), np.int64)
                more[:n_runs] = runs
                runs = more
            r = n_runs
            runs[r, 0], runs[r, 1], runs[r, 2], runs[r, 3] = i, j0, j, r
            n_runs += 1
            for q in range(prev0, row_start[i]):   # the row before's runs overlapping [j0, j)
                if runs[q, 2] > j0 and runs[q, 1] < j:
                    a, b = _root(runs, q), _root(runs, r)
                    if a < b:
                        runs[b, 3] = a
                    elif b < a:
                        runs[a, 3] = b
        prev0 = row_start[i]
    row_start[nx] = n_runs
    num = np.zeros(n_runs, np.int32)
    n = 0
    for r in range(n_runs):
        root = _root(runs, r)
        if root == r:
            n += 1
            num[r] = n
        else:
            num[r] = num[root]
    return runs[:n_runs, :3].copy(), num, row_start, n


@njit(**JIT)
def fill_runs(runs, num, nx, nz):
    """The (nx, nz) int32 label grid of :func:`runs4`'s runs (0 between them)."""
    lab = np.zeros((nx, nz), np.int32)
    for r in range(runs.shape[0]):
        for j in range(runs[r, 1], runs[r, 2]):
            lab[runs[r, 0], j] = num[r]
    return lab


@njit(**JIT)
def labels_at(runs, num, row_start, ii, jj):
    """The labels of cells (ii[k], jj[k]) (in the grid) from :func:`runs4`'s runs, without
    the label grid: each row's runs are sorted, so a binary search finds the cell's."""
    out = np.zeros(ii.shape[0], np.int32)
    for k in range(ii.shape[0]):
        lo, hi = row_start[ii[k]], row_start[ii[k] + 1]
        while lo < hi:                 # the first run of the row ending after jj[k]
            mid = (lo + hi) // 2
            if runs[mid, 2] <= jj[k]:
                lo = mid + 1
            else:
                hi = mid
        if lo < row_start[ii[k] + 1] and runs[lo, 1] <= jj[k]:
            out[k] = num[lo]
    return out


def label4(free) -> tuple[np.ndarray, int]:
    """4-connected component labels of the True cells of ``free`` (2-D): (labels int32,
    count), 0 where False: :func:`scipy.ndimage.label`'s (default structure) numbers."""
    free = np.ascontiguousarray(free, bool)
    runs, num, _, n = runs4(free)
    return fill_runs(runs, num, free.shape[0], free.shape[1]), int(n)


def box_rects(footprints) -> tuple[np.ndarray, np.ndarray]:
    """(F, 2) minimum and maximum corners of box footprints (their polygons' bounds)."""
    if not footprints:
        return np.zeros((0, 2)), np.zeros((0, 2))
    polys = np.array([fp.polygon for fp in footprints], float)   # boxes: 4 vertices each
    return np.ascontiguousarray(polys.min(axis=1)), np.ascontiguousarray(polys.max(axis=1))

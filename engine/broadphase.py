"""Broad phase for segment-against-box tests: a uniform grid over the boxes' floor footprints.

A segment's exact slab test (:func:`umbra.engine.occlusion.boxes_block`) only has to run
against the boxes whose bounding boxes overlap the segment's; finding those by testing
every box is O(N B). :class:`BoxGrid` buckets the boxes by the floor cells (x, z) their
footprints cover, once per level, and :meth:`BoxGrid.pairs` returns, for N segments at
once, the (segment, box) pairs whose axis-aligned bounding boxes overlap strictly -- the
same pairs the brute-force prefilter keeps, so every answer built on them is bit for bit
the brute-force one. All of it is numpy over segments: no Python loop over segments,
cells or boxes.

Each pair is produced exactly once: a box spanning several cells of a segment's
footprint is kept only in the cell that holds the lower corner of the two footprints'
intersection (the usual "reference point" rule of grid broad phases).

No GL, no game code: pure numpy.
"""

from __future__ import annotations

import numpy as np

__all__ = ["BoxGrid", "overlaps", "slab_enter"]

# Below this many boxes the dense (segments x boxes) prefilter is cheaper than the grid.
DENSE_BELOW = 24
# Up to this many (segment, box) pairs a call tests them all rather than walk the grid.
DENSE_PAIRS = 4096
# The grid never has more cells than this (memory of the CSR tables).
MAX_CELLS = 1 << 14


def overlaps(lo, hi, bmin, bmax) -> np.ndarray:
    """Strict overlap of boxes [lo, hi] and [bmin, bmax] (broadcast, last axis x, y, z),
    written per axis (cheaper than a reduction over a length-3 axis)."""
    return ((lo[..., 0] < bmax[..., 0]) & (hi[..., 0] > bmin[..., 0])
            & (lo[..., 2] < bmax[..., 2]) & (hi[..., 2] > bmin[..., 2])
            & (lo[..., 1] < bmax[..., 1]) & (hi[..., 1] > bmin[..., 1]))


def slab_enter(o: np.ndarray, b: np.ndarray, bmin: np.ndarray, bmax: np.ndarray):
    """The exact open-slab test of segments o -> b against boxes (..., 3), broadcast.

    The one slab test of the project: :func:`umbra.engine.occlusion.boxes_block` calls it on
    (segment, box) pairs, :func:`umbra.engine.occlusion.first_entry` on every segment against
    every box, the grid here on its candidate pairs.

    Returns
    -------
    u_near, u_far : ndarray, the broadcast shape without its last axis
        The segment enters the box's open interior iff ``u_near < u_far``; then
        ``u_near`` is where (segment parameter in [0, 1)).
    """
    d = b - o
    nz = d != 0
    safe = np.where(nz, d, 1.0)
    with np.errstate(over="ignore"):   # a tiny d: +-inf is the right parameter
        u1 = (bmin - o) / safe
        u2 = (bmax - o) / safe
    # A segment parallel to a slab is inside it for all u or for none; strict so that a
    # segment lying in a face plane does not count as entering.
    inside = (bmin < o) & (o < bmax)
    lo_k = np.where(nz, np.minimum(u1, u2), np.where(inside, -np.inf, np.inf))
    hi_k = np.where(nz, np.maximum(u1, u2), np.where(inside, np.inf, -np.inf))
    u_near = np.maximum(lo_k.max(axis=-1), 0.0)
    u_far = np.minimum(hi_k.min(axis=-1), 1.0)
    return u_near, u_far


class BoxGrid:
    """Boxes bucketed by the floor cells their (x, z) footprints cover.

    Parameters
    ----------
    box_min, box_max : array_like, shape (B, 3)
        Already validated corners (finite, ``min <= max``).
    cell : float, optional
        Cell edge (m). Default: the median footprint edge of the boxes, at least
        1/128 of the boxes' extent, and coarse enough for :data:`MAX_CELLS`.

    Notes
    -----
    Below :data:`DENSE_BELOW` boxes :meth:`pairs` tests every box (cheaper than any
    grid); the pairs are the same either way.
    """

    def __init__(self, box_min, box_max, cell: float | None = None):
        self.box_min = np.asarray(box_min, float).reshape(-1, 3)
        self.box_max = np.asarray(box_max, float).reshape(-1, 3)
        n = len(self.box_min)
        self.dense = n < DENSE_BELOW
        if self.dense or n == 0:
            return
        lo = self.box_min[:, [0, 2]].min(axis=0)
        hi = self.box_max[:, [0, 2]].max(axis=0)
        ext = np.maximum(hi - lo, 1e-9)
        if cell is None:
            edge = np.median(np.maximum(self.box_max - self.box_min, 0.0)[:, [0, 2]])
            cell = max(float(edge), float(ext.max()) / 128.0, 1e-6)
        while np.prod(np.floor(ext / cell) + 1) > MAX_CELLS:
            cell *= 1.5
        self.cell = float(cell)
        self.origin = lo
        self.shape = (np.floor(ext / cell) + 1).astype(np.int64)       # (nx, nz)
        bx0, bz0 = self._cells(self.box_min[:, 0], self.box_min[:, 2])
        bx1, bz1 = self._cells(self.box_max[:, 0], self.box_max[:, 2])
        self.bx0, self.bz0 = bx0, bz0
        # CSR: for each cell the boxes whose footprint covers it.
        cells, boxes = self._expand(bx0, bz0, bx1, bz1)
        order = np.argsort(cells, kind="stable")
        cells, boxes = cells[order], boxes[order]
        ncell = int(self.shape[0] * self.shape[1])
        self.count = np.bincount(cells, minlength=ncell)
        self.start = np.concatenate([[0], np.cumsum(self.count)[:-1]])
        self.boxes = boxes

    def _cells(self, x, z):
        nx, nz = self.shape
        ix = np.clip(np.floor((x - self.origin[0]) / self.cell), 0, nx - 1).astype(np.int64)
        iz = np.clip(np.floor((z - self.origin[1]) / self.cell), 0, nz - 1).astype(np.int64)
        return ix, iz

    def _expand(self, x0, z0, x1, z1):
        """(cell, owner) for every cell of every inclusive rectangle [x0..x1] x [z0..z1]."""
        wx = x1 - x0 + 1
        cnt = wx * (z1 - z0 + 1)
        owner = np.repeat(np.arange(len(x0)), cnt)
        local = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        cx = x0[owner] + local % wx[owner]
        cz = z0[owner] + local // wx[owner]
        return cz * self.shape[0] + cx, owner

    def pairs(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(segment, box) index pairs whose bounding boxes overlap strictly.

        Parameters
        ----------
        lo, hi : ndarray, shape (N, 3)
            Segments' bounding boxes (``minimum(a, b)``, ``maximum(a, b)``).

        Returns
        -------
        si, bi : int arrays, shape (M,)
            Exactly the pairs with ``all(lo < box_max) & all(hi > box_min)``, each once.
        """
        if len(self.box_min) == 0 or len(lo) == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        if self.dense or len(lo) * len(self.box_min) <= DENSE_PAIRS:
            return np.nonzero(overlaps(lo[:, None, :], hi[:, None, :], self.box_min, self.box_max))
        sx0, sz0 = self._cells(lo[:, 0], lo[:, 2])
        sx1, sz1 = self._cells(hi[:, 0], hi[:, 2])
        cells, seg = self._expand(sx0, sz0, sx1, sz1)
        cnt = self.count[cells]
        si = np.repeat(seg, cnt)
        first = np.repeat(self.start[cells] - (np.cumsum(cnt) - cnt), cnt)
        bi = self.boxes[first + np.arange(len(si))]
        cell_of = np.repeat(cells, cnt)
        # Reference point: only the cell holding the lower corner of the intersection.
        ref = (np.maximum(sz0[si], self.bz0[bi]) * self.shape[0]
               + np.maximum(sx0[si], self.bx0[bi]))
        keep = ref == cell_of
        si, bi = si[keep], bi[keep]
        ok = overlaps(lo[si], hi[si], self.box_min[bi], self.box_max[bi])
        return si[ok], bi[ok]

    def blocked(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(N,) whether each open segment a -> b enters some box's open interior."""
        out = np.zeros(len(a), bool)
        si, bi = self.pairs(np.minimum(a, b), np.maximum(a, b))
        if len(si):
            u_near, u_far = slab_enter(a[si], b[si], self.box_min[bi], self.box_max[bi])
            out[si[u_near < u_far]] = True
        return out

    def first_entry(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(N,) smallest segment parameter at which a -> b is inside a box (inf: none)."""
        out = np.full(len(a), np.inf)
        si, bi = self.pairs(np.minimum(a, b), np.maximum(a, b))
        if len(si):
            u_near, u_far = slab_enter(a[si], b[si], self.box_min[bi], self.box_max[bi])
            np.minimum.at(out, si, np.where(u_near < u_far, u_near, np.inf))
        return out

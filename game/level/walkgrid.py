"""Walkable floor as a boolean grid, plus the 2D footprint geometry it is built from.

The level loader uses it to prove that the exit can be reached on foot; the game uses
the same grid for guard path finding (A*), so a level that validates is also a level
guards can path through.

Conventions
-----------
* Floor coordinates are ``(x, z)`` in metres (y is up and ignored here).
* Cell ``(i, j)`` covers ``[x0 + i*cell, x0 + (i+1)*cell) x [z0 + j*cell, z0 + (j+1)*cell)``
  where ``(x0, z0)`` is the world's minimum corner; ``free[i, j]`` is indexed x first.
* A cell is free when a disc of radius ``radius`` centred at the cell *centre* lies
  inside the world rectangle and touches no blocking footprint. The obstacles are thus
  inflated by the walker's radius and a walker may be treated as a point on the grid.
* Reachability uses 4-connectivity (no diagonal squeezing between two blocked cells
  that meet at a corner), which is the conservative choice for "can walk there".
* The grid samples the free space at cell centres, so an opening only shows if cell
  centres fall inside it. The loader therefore checks reachability on a finer grid
  (:func:`check_cell`: 0.05 m, coarser only for huge worlds) and joins points that are
  not cell centres (the player start, a small exit zone) to the grid by exact segment
  clearances (:meth:`WalkGrid.clear_segments`): every opening at least
  ``2 * radius + 2 * cell`` wide is walkable, and nothing the walker does not fit
  through is. Path finding keeps the coarser :data:`DEFAULT_CELL`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from umbra.game.level.footprints import (  # noqa: F401 (re-exported: the walk grid's geometry)
    BLOCK_HEIGHT,
    Footprint,
    PolygonSet,
    blocks_walking,
    box_footprint,
    box_footprints,
    convex_hull_2d,
    grid_clear_of_polygon,
    level_footprints,
    mesh_footprint,
    mesh_footprints,
    polygon_distance,
    segment_polygon_distance,
)
from umbra.game.level.raster import box_rects, clear_of_boxes, fill_runs, labels_at, runs4
from umbra.game.level.tuning import Tuning

PLAYER_RADIUS = Tuning.player_radius
"""Default radius (m) of the player's (and a guard's) body disc: the tuning default."""

DEFAULT_CELL = 0.25
"""Cell (m) of the path-finding grid."""

CHECK_CELL = 0.05
"""Cell (m) of the grid the loader proves the exit reachable on (see :func:`check_cell`)."""

MAX_CHECK_CELLS = 4_000_000
"""Most cells of the loader's reachability grid; a larger world gets coarser cells."""


def check_cell(world_min, world_max) -> float:
    """Cell size (m) of the loader's reachability grid for a world rectangle.

    :data:`CHECK_CELL`, or coarser when that would exceed :data:`MAX_CHECK_CELLS` cells
    (a 500 m x 500 m world gets 0.25 m). Openings at least ``2 * radius + 2 * cell``
    wide are always found open.
    """
    size = np.asarray(world_max, float) - np.asarray(world_min, float)
    area = float(np.prod(np.maximum(size, 0.0)))
    cell = max(CHECK_CELL, float(np.sqrt(area / MAX_CHECK_CELLS)))
    return float(np.ceil(cell * 1000.0 - 1e-9) / 1000.0)   # whole millimetres, for messages


@dataclass(frozen=True, eq=False)
class WalkGrid:
    """Boolean occupancy grid of the floor for a walker of radius ``radius``.

    Attributes
    ----------
    origin : (2,) array
        World minimum corner (x, z); cell (0, 0) starts here.
    cell : float
        Cell size in metres.
    radius : float
        Walker radius the obstacles were inflated by.
    free : (nx, nz) bool array, read-only
        ``free[i, j]`` is True where the walker's centre may stand.
    world_max : (2,) array or None
        World maximum corner (for exact segment clearances; None: unbounded).
    footprints : tuple of Footprint
        The blocking footprints the grid was built from (for exact segment clearances).
    """

    origin: np.ndarray
    cell: float
    radius: float
    free: np.ndarray
    world_max: np.ndarray | None = None
    footprints: tuple = ()

    # -- construction -----------------------------------------------------------------
    @classmethod
    def from_level(cls, level, cell: float = DEFAULT_CELL, radius: float = PLAYER_RADIUS,
                   compiled: bool = True) -> "WalkGrid":
        """Grid of a loaded :class:`umbra.game.level.Level`."""
        return cls.from_footprints(level.world_min, level.world_max, level_footprints(level),
                                   cell=cell, radius=radius, compiled=compiled)

    @classmethod
    def from_footprints(cls, world_min, world_max, footprints, cell: float = DEFAULT_CELL,
                        radius: float = PLAYER_RADIUS, compiled: bool = True) -> "WalkGrid":
        """Rasterise blocking ``footprints`` (iterable of :class:`Footprint`) in the world.

        ``compiled``: the boxes' footprints in one kernel call
        (:func:`umbra.game.level.raster.clear_of_boxes`), else one numpy pass per box;
        the same cells either way (``tests/test_walkgrid_compiled.py``)."""
        if not cell > 0:
            raise ValueError("cell must be > 0")
        footprints = tuple(footprints)
        lo = np.asarray(world_min, float)
        hi = np.asarray(world_max, float)
        n = np.maximum(np.ceil((hi - lo) / cell - 1e-9).astype(int), 1)
        cx = lo[0] + (np.arange(n[0]) + 0.5) * cell
        cz = lo[1] + (np.arange(n[1]) + 0.5) * cell
        # Inside the world rectangle shrunk by the radius.
        free = ((cx >= lo[0] + radius) & (cx <= hi[0] - radius))[:, None] & \
               ((cz >= lo[1] + radius) & (cz <= hi[1] - radius))[None, :]
        rest = footprints
        if compiled:
            boxes = [fp for fp in footprints if fp.kind == "box"]
            rest = [fp for fp in footprints if fp.kind != "box"]
            if boxes:
                clear_of_boxes(free, cx, cz, lo, float(cell), float(radius), *box_rects(boxes))
        for fp in rest:
            _clear_of(free, fp, cx, cz, lo, float(cell), float(radius), n)
        free.setflags(write=False)
        origin = lo.copy()
        origin.setflags(write=False)
        return cls(origin=origin, cell=float(cell), radius=float(radius), free=free,
                   world_max=hi.copy(), footprints=footprints)

    @cached_property
    def polygons(self) -> PolygonSet:
        """The footprints as one :class:`PolygonSet`."""
        return PolygonSet.of([fp.polygon for fp in self.footprints])

    def clear_segments(self, a, b) -> np.ndarray:
        """Whether the walker's centre can move straight from a[s] to b[s] ((S, 2) each).

        Exact, not sampled on the grid: both ends inside the world shrunk by the radius
        (then the whole segment is: the shrunk world is convex) and the segment at least
        ``radius`` from every footprint.
        """
        a = np.asarray(a, float).reshape(-1, 2)
        b = np.asarray(b, float).reshape(-1, 2)
        lo = self.origin + self.radius
        ok = np.ones(len(a), bool)
        for q in (a, b):
            ok &= (q >= lo - 1e-9).all(axis=1)
            if self.world_max is not None:
                ok &= (q <= self.world_max - self.radius + 1e-9).all(axis=1)
        if self.footprints and ok.any():
            # Only pairs whose boxes lie within the radius can be too close: the others
            # (inf) are skipped, which matters once a mesh's hull has hundreds of vertices.
            d = self.polygons.segment_distances(a[ok], b[ok], within=self.radius)
            ok[np.flatnonzero(ok)] = (d >= self.radius - 1e-9).all(axis=1)
        return ok

    # -- coordinates ------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        return self.free.shape

    def to_cell(self, xz) -> np.ndarray:
        """Cell indices (…, 2) int of floor points (…, 2); may lie outside the grid."""
        xz = np.asarray(xz, float)
        return np.floor((xz - self.origin) / self.cell).astype(int)

    def to_world(self, ij) -> np.ndarray:
        """Floor coordinates (…, 2) of the centres of cells (…, 2)."""
        return self.origin + (np.asarray(ij, float) + 0.5) * self.cell

    def in_grid(self, ij) -> np.ndarray:
        ij = np.asarray(ij)
        return (ij[..., 0] >= 0) & (ij[..., 0] < self.shape[0]) & \
               (ij[..., 1] >= 0) & (ij[..., 1] < self.shape[1])

    def is_free(self, xz) -> np.ndarray:
        """Whether the cells containing floor points (…, 2) are free (False off the grid)."""
        ij = self.to_cell(xz)
        ok = self.in_grid(ij)
        out = np.zeros(ij.shape[:-1], bool)
        out[ok] = self.free[ij[ok][:, 0], ij[ok][:, 1]]
        return out

    def nearest_free(self, xz, max_dist: float | None = None):
        """Free cell (i, j) closest to the floor point ``xz``, or None if none is within
        ``max_dist`` metres (default: one cell diagonal)."""
        if max_dist is None:
            max_dist = self.cell * 1.5
        p = np.asarray(xz, float)
        c = self.to_cell(p)
        r = int(np.ceil(max_dist / self.cell)) + 1
        i0, i1 = max(c[0] - r, 0), min(c[0] + r + 1, self.shape[0])
        j0, j1 = max(c[1] - r, 0), min(c[1] + r + 1, self.shape[1])
        if i0 >= i1 or j0 >= j1:
            return None
        sub = self.free[i0:i1, j0:j1]
        if not sub.any():
            return None
        ii, jj = np.nonzero(sub)
        cells = np.column_stack([ii + i0, jj + j0])
        d = np.linalg.norm(self.to_world(cells) - p, axis=1)
        k = int(np.argmin(d))
        return tuple(int(v) for v in cells[k]) if d[k] <= max_dist else None

    # -- connectivity -----------------------------------------------------------------
    @cached_property
    def _runs(self) -> tuple:
        """The free cells' components as labelled runs (:func:`umbra.game.level.raster.runs4`)."""
        return runs4(np.ascontiguousarray(self.free, bool))

    @cached_property
    def labels(self) -> np.ndarray:
        """Connected-component label of each free cell (0 for blocked), 4-connected:
        :func:`scipy.ndimage.label`'s numbers (:mod:`umbra.game.level.raster`)."""
        runs, num, _, _ = self._runs
        lab = fill_runs(runs, num, self.shape[0], self.shape[1])
        lab.setflags(write=False)
        return lab

    def labels_at(self, cells) -> np.ndarray:
        """:attr:`labels` of cells (K, 2) int inside the grid, read from the labelled runs
        (the label grid itself is not built for a few cells)."""
        cells = np.asarray(cells, np.int64).reshape(-1, 2)
        if "labels" in self.__dict__:
            return self.labels[cells[:, 0], cells[:, 1]]
        runs, num, row_start, _ = self._runs
        return labels_at(runs, num, row_start, np.ascontiguousarray(cells[:, 0]),
                         np.ascontiguousarray(cells[:, 1]))

    def component(self, xz) -> int:
        """Component label at a floor point; 0 if none.

        The point joins the component of the nearest free cell (within two cells) whose
        centre it can walk to in a straight line (:meth:`clear_segments`), so a point in
        a pocket the walker cannot leave gets 0, and a point between cell centres still
        joins its component."""
        p = np.asarray(xz, float).reshape(2)
        c = self.to_cell(p)
        r = 3
        i0, i1 = max(c[0] - r, 0), min(c[0] + r + 1, self.shape[0])
        j0, j1 = max(c[1] - r, 0), min(c[1] + r + 1, self.shape[1])
        if i0 >= i1 or j0 >= j1:
            return 0
        ii, jj = np.nonzero(self.free[i0:i1, j0:j1])
        if len(ii) == 0:
            return 0
        cells = np.column_stack([ii + i0, jj + j0])
        centres = self.to_world(cells)
        d = np.linalg.norm(centres - p, axis=1)
        near = np.argsort(d, kind="stable")
        near = near[d[near] <= 2.0 * self.cell]
        if len(near) == 0:
            return 0
        ok = self.clear_segments(np.broadcast_to(p, (len(near), 2)), centres[near])
        if not ok.any():
            return 0
        ij = cells[near[np.argmax(ok)]]
        return int(self.labels_at(ij)[0])

    def reachable(self, a_xz, b_xz) -> bool:
        """Whether a walker can go from floor point ``a_xz`` to ``b_xz``."""
        la = self.component(a_xz)
        return la != 0 and la == self.component(b_xz)

    def rect_reach_labels(self, rect_min, rect_max) -> np.ndarray:
        """Component labels from which the walker's centre can enter the rectangle.

        A free cell counts when its centre lies in the rectangle, or when the straight
        walk from its centre to the rectangle's nearest point is clear
        (:meth:`clear_segments`): so a rectangle smaller than a cell, or a thin strip
        between cell centres, is still found. Sorted unique labels (> 0)."""
        rmin = np.asarray(rect_min, float)
        rmax = np.asarray(rect_max, float)
        i0, j0 = np.floor((rmin - self.origin) / self.cell - 1.5).astype(int)
        i1, j1 = np.ceil((rmax - self.origin) / self.cell + 0.5).astype(int)
        i0, j0 = max(i0, 0), max(j0, 0)
        i1, j1 = min(i1, self.shape[0] - 1), min(j1, self.shape[1] - 1)
        if i0 > i1 or j0 > j1:   # empty results have the labels' dtype, as the others do
            return np.zeros(0, np.int32)
        ii, jj = np.nonzero(self.free[i0:i1 + 1, j0:j1 + 1])
        if len(ii) == 0:
            return np.zeros(0, np.int32)
        cells = np.column_stack([ii + i0, jj + j0])
        centres = self.to_world(cells)
        q = np.clip(centres, rmin, rmax)
        inside = (q == centres).all(axis=1)
        lab = self.labels_at(cells)
        # Only cells outside whose component no cell inside already brings need the
        # exact walk (they could add a label; the others add nothing to the set).
        test = ~inside & ~np.isin(lab, lab[inside])
        ok = inside.copy()
        if test.any():
            ok[test] = self.clear_segments(centres[test], q[test])
        return np.unique(lab[ok])

    def reachable_rect(self, a_xz, rect_min, rect_max) -> bool:
        """Whether the walker's centre can get from ``a_xz`` into the rectangle."""
        la = self.component(a_xz)
        if la == 0:
            return False
        return bool((self.rect_reach_labels(rect_min, rect_max) == la).any())

    def blockers(self, label: int) -> list:
        """The footprints that bound component ``label`` (the walls of its room), in order.

        A footprint counts when it lies within ``radius + 1.5 * cell`` of a blocked cell
        next to the component (file order)."""
        from scipy import ndimage

        comp = self.labels == label
        ring = ndimage.binary_dilation(comp) & ~self.free
        if not ring.any() or not self.footprints:
            return []
        pts = self.to_world(np.argwhere(ring))
        reach = self.radius + 1.5 * self.cell
        out = []
        for fp in self.footprints:
            lo, hi = fp.bounds
            near = ((pts >= lo - reach) & (pts <= hi + reach)).all(axis=1)
            if near.any() and float(fp.distance(pts[near]).min()) <= reach:
                out.append(fp)
        return out

    def rect_labels(self, rect_min, rect_max) -> np.ndarray:
        """Labels of the cells whose centres lie in the rectangle (flat array)."""
        i0, j0 = np.ceil((np.asarray(rect_min, float) - self.origin) / self.cell - 0.5).astype(int)
        i1, j1 = np.floor((np.asarray(rect_max, float) - self.origin) / self.cell - 0.5).astype(int)
        i0, j0 = max(i0, 0), max(j0, 0)
        i1, j1 = min(i1, self.shape[0] - 1), min(j1, self.shape[1] - 1)
        if i0 > i1 or j0 > j1:
            return np.zeros(0, self.labels.dtype)
        return self.labels[i0:i1 + 1, j0:j1 + 1].ravel()

    def neighbours(self, ij, diagonal: bool = True):
        """Free neighbour cells of ``ij`` for path finding, with step costs in metres.

        Diagonal steps are only offered when both orthogonal cells they pass are free
        (no corner cutting)."""
        i, j = ij
        out = []
        nx, nz = self.shape
        for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            a, b = i + di, j + dj
            if 0 <= a < nx and 0 <= b < nz and self.free[a, b]:
                out.append(((a, b), self.cell))
        if diagonal:
            for di, dj in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
                a, b = i + di, j + dj
                if (0 <= a < nx and 0 <= b < nz and self.free[a, b]
                        and self.free[i + di, j] and self.free[i, j + dj]):
                    out.append(((a, b), self.cell * np.sqrt(2.0)))
        return out


def _clear_of(free, fp, cx, cz, lo, cell: float, radius: float, n) -> None:
    """Clear, in place, the cells of ``free`` whose centres are closer than ``radius``
    to footprint ``fp`` (one footprint's numpy pass of :meth:`WalkGrid.from_footprints`)."""
    fmin, fmax = fp.bounds
    # Only the cells whose centre can be within `radius` of the footprint.
    i0 = max(int(np.floor((fmin[0] - radius - lo[0]) / cell)), 0)
    i1 = min(int(np.ceil((fmax[0] + radius - lo[0]) / cell)) + 1, n[0])
    j0 = max(int(np.floor((fmin[1] - radius - lo[1]) / cell)), 0)
    j1 = min(int(np.ceil((fmax[1] + radius - lo[1]) / cell)) + 1, n[1])
    if i0 >= i1 or j0 >= j1:
        return
    if fp.kind == "box":
        # Axis-aligned: the distance separates per axis (no (n, K) edge arrays).
        dx = np.maximum(np.maximum(fmin[0] - cx[i0:i1], cx[i0:i1] - fmax[0]), 0.0)
        dz = np.maximum(np.maximum(fmin[1] - cz[j0:j1], cz[j0:j1] - fmax[1]), 0.0)
        free[i0:i1, j0:j1] &= dx[:, None] ** 2 + dz[None, :] ** 2 >= radius * radius
        return
    free[i0:i1, j0:j1] &= grid_clear_of_polygon(fp.polygon, cx[i0:i1], cz[j0:j1], radius)

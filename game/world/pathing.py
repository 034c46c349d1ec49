"""Guard path finding on the walk grid: shortest grid paths plus string pulling.

The walk grid (:class:`umbra.game.level.walkgrid.WalkGrid`) already inflates every obstacle by the
walker's radius, so a guard is a point on it. The free cells form a graph (8-connected,
diagonals only where both orthogonal neighbours are free, so paths never cut a box
corner); it is built once per level as a sparse matrix and searched with
:func:`scipy.sparse.csgraph.dijkstra` (A* with a zero heuristic: on grids of a few
thousand cells one Dijkstra sweep costs about a millisecond, so the heuristic would buy
nothing worth its code). The staircase of cell centres it returns is then smoothed by
string pulling: from each kept waypoint jump to the farthest later one that is in
straight line of sight on the grid.

A request costs a search only the first time its start cell is seen: each start
cell's shortest-path tree (scipy's predecessor array, int32) is kept, least recently
used first out, within :data:`TREE_BUDGET` bytes per level; the trees of the cells along
the guards' patrols (where a guard leaves its route) are computed once per level and
kept on disk under the walk grid's content hash (:func:`umbra.paths.cache_dir`,
``paths/``). A request already answered (same start, goal and snap, to the bit) is
returned from a memo of :data:`MEMO_SIZE` paths. The paths are those of a fresh
search, bit for bit: the trees are scipy's own, and only the search is skipped.

What follows the tree (snapping the ends to the grid, walking the tree back, string
pulling with the exact clearance test) runs compiled
(:mod:`umbra.game.world.compiled.paths`, a few microseconds a request); the plain-Python
form below stays as the readable one and is selected with ``compiled=False`` or the
environment variable ``UMBRA_PATHS=python``: the same paths, bit for bit.
"""

from __future__ import annotations

import hashlib
import os
from collections import OrderedDict

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from umbra.game.world.compiled import paths as compiled_paths
from umbra.game.world.compiled.gridline import sampled_free

TREE_BUDGET = 64 * 2**20
"""Bytes of shortest-path trees kept in memory per level (4 bytes per free cell per
tree); the patrols' trees on disk take at most half of it. Warehouse: 4,872 free cells,
19 KB a tree, 3,443 trees fit (its patrols' 398 trees: a 4 MB file). Stress: 26,762
cells, 107 KB a tree, 626 fit (313 on disk: 33 MB). A 200 m x 200 m level: up to
640,000 cells at 0.25 m, 2.6 MB a tree, 26 fit, and the path graph itself is about
25 MB (CSR, 4 edges a cell)."""

MEMO_SIZE = 4096
"""Answered path requests kept per level."""

PATHS = os.environ.get("UMBRA_PATHS", "compiled")
"""The form of a path request after its tree (environment variable ``UMBRA_PATHS``):
``compiled`` (default) or ``python``, the plain form; the same paths either way."""

# Half the offsets of the 8-neighbourhood; the graph is undirected.
_OFFSETS = ((1, 0), (0, 1), (1, 1), (1, -1))


class PathFinder:
    """Shortest smoothed paths between floor points of one level.

    Parameters
    ----------
    grid : WalkGrid
        Anything with ``free`` ((nx, nz) bool, x first), ``cell``, ``to_cell``,
        ``to_world``, ``is_free``, ``nearest_free`` and ``clear_segments`` as
        :class:`umbra.game.level.walkgrid.WalkGrid`.
    compiled : bool, optional
        Answer requests with :mod:`umbra.game.world.compiled.paths` (default: unless
        :data:`PATHS` is ``"python"``; only for a :class:`WalkGrid`, whose geometry the
        kernels read), else in plain Python: the same paths.
    """

    def __init__(self, grid, compiled: bool | None = None):
        self.grid = grid
        free = np.asarray(grid.free, bool)
        self.shape = free.shape
        self.node = np.full(free.shape, -1, dtype=np.int64)
        self.node[free] = np.arange(int(free.sum()))
        self.cells = np.argwhere(free)  # node id -> (i, j), same order as node[] above
        nx, nz = free.shape
        rows, cols, costs = [], [], []
        for di, dj in _OFFSETS:
            # Every cell pair (i, j) -> (i+di, j+dj) inside the grid, as slices.
            a = (slice(0, nx - di), slice(max(-dj, 0), nz - max(dj, 0)))
            b = (slice(di, nx), slice(max(dj, 0), nz - max(-dj, 0)))
            ok = free[a] & free[b]
            if di and dj:  # no corner cutting: both orthogonal cells must be free too
                ok &= free[(slice(di, nx), a[1])] & free[(a[0], b[1])]
            rows.append(self.node[a][ok])
            cols.append(self.node[b][ok])
            costs.append(np.full(int(ok.sum()), grid.cell * np.hypot(di, dj)))
        n = len(self.cells)
        r, c, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(costs)
        self.graph = coo_matrix((w, (r, c)), shape=(n, n)).tocsr()
        self.max_trees = max(1, TREE_BUDGET // (4 * max(n, 1)))
        self._trees: OrderedDict[int, np.ndarray] = OrderedDict()
        self._memo: OrderedDict[tuple, np.ndarray | None] = OrderedDict()
        self._routes = np.zeros((0, 2))     # patrol points whose start cells are precomputed
        self._warm = False
        self._kernel_args = self._tables() if (PATHS != "python" if compiled is None
                                                else compiled) else None

    def _tables(self) -> tuple | None:
        """The grid's geometry as :func:`umbra.game.world.compiled.paths.pulled` takes it
        (None for a grid that is not a WalkGrid: the plain form answers)."""
        g = self.grid
        if not all(hasattr(g, k) for k in ("origin", "radius", "world_max", "polygons")):
            return None
        origin = np.asarray(g.origin, float)
        lo = (origin + g.radius) - 1e-9     # clear_segments' bounds, the same float operations
        hi = np.full(2, np.inf) if g.world_max is None else (g.world_max - g.radius) + 1e-9
        poly = g.polygons if g.footprints else None
        verts = np.zeros((0, 1, 2)) if poly is None else np.ascontiguousarray(poly.vertices)
        solid = np.zeros(0, bool) if poly is None else np.ascontiguousarray(poly.solid)
        pmin, pmax = (np.zeros((0, 2)), np.zeros((0, 2))) if poly is None else poly.bounds
        free = np.ascontiguousarray(g.free, bool)
        return (self.cells, origin, float(g.cell), free, lo, hi, float(g.radius), verts, solid,
                np.ascontiguousarray(pmin), np.ascontiguousarray(pmax))

    @classmethod
    def from_level(cls, level, cell: float = 0.25, radius: float = 0.3) -> "PathFinder":
        """Path finder on the walk grid of a :class:`umbra.game.level.Level`."""
        from umbra.game.level.walkgrid import WalkGrid

        pf = cls(WalkGrid.from_level(level, cell=cell, radius=radius))
        pf.precompute_along([g.patrol for g in level.guards])
        return pf

    # -- shortest-path trees ------------------------------------------------------------
    def precompute_along(self, patrols) -> None:
        """Have the trees of the cells along ``patrols`` (each (K, 2), closed) computed or
        read from disk before the first request (done lazily, at that request)."""
        pts = []
        for p in patrols:
            p = np.asarray(p, float).reshape(-1, 2)
            for a, b in zip(p, np.roll(p, -1, axis=0)):
                n = int(np.ceil(np.linalg.norm(b - a) / (self.grid.cell / 2))) + 1
                pts.append(a + np.linspace(0.0, 1.0, n)[:, None] * (b - a))
        self._routes = np.vstack(pts) if pts else np.zeros((0, 2))

    def content_hash(self) -> str:
        """A hash of everything a tree depends on: the walk grid's free cells, size, cell."""
        h = hashlib.sha256(np.ascontiguousarray(self.grid.free, bool).tobytes())
        h.update(np.asarray([*self.shape, self.grid.cell, *np.asarray(self.grid.origin, float)],
                            float).tobytes())
        return h.hexdigest()[:32]

    def _warm_up(self) -> None:
        """Load (or compute and save) the trees of the patrols' cells."""
        self._warm = True
        nodes = sorted({n for n in (self._node_near(p, 1.5) for p in self._routes) if n >= 0})
        nodes = nodes[:self.max_trees // 2]
        if not nodes:
            return
        from umbra.paths import cache_dir

        path = cache_dir() / "paths" / f"{self.content_hash()}.npz"
        try:
            with np.load(path) as f:
                if np.array_equal(f["nodes"], nodes):
                    for n, pred in zip(nodes, f["preds"]):
                        self._keep(int(n), pred)
                    return
        except (OSError, KeyError, ValueError):
            pass
        _, preds = dijkstra(self.graph, directed=False, indices=nodes, return_predecessors=True)
        preds = preds.astype(np.int32)
        for n, pred in zip(nodes, preds):
            self._keep(int(n), pred)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(f"{path.stem}.{os.getpid()}.tmp.npz")
            np.savez(tmp, nodes=np.asarray(nodes), preds=preds)
            tmp.replace(path)   # atomic: another process never reads half a file
        except OSError:
            pass                # no disk cache: the next process computes them again

    def _keep(self, src: int, pred: np.ndarray) -> None:
        self._trees[src] = pred
        self._trees.move_to_end(src)
        while len(self._trees) > self.max_trees:
            self._trees.popitem(last=False)

    def tree(self, src: int) -> np.ndarray:
        """Predecessors (N,) int32 of the shortest-path tree from node ``src`` (-9999 where
        unreachable), as :func:`scipy.sparse.csgraph.dijkstra` returns them."""
        if not self._warm:
            self._warm_up()
        pred = self._trees.get(src)
        if pred is None:
            _, pred = dijkstra(self.graph, directed=False, indices=src, return_predecessors=True)
            pred = pred.astype(np.int32)
        self._keep(src, pred)
        return pred

    # -- queries ----------------------------------------------------------------------
    def _node_near(self, xz, max_dist: float) -> int:
        xz = np.asarray(xz, float)
        if self._kernel_args is not None:
            _, origin, cell, free = self._kernel_args[:4]
            flat = compiled_paths.near_cell(float(xz[0]), float(xz[1]), float(max_dist), origin,
                                            cell, free)
            return -1 if flat < 0 else int(self.node.flat[flat])
        ij = self.grid.nearest_free(xz, max_dist=max_dist)
        return -1 if ij is None else int(self.node[ij])

    def line_of_sight(self, a, b, samples: int | None = None) -> np.ndarray:
        """Whether straight segments a-b ((…, 2) each) stay on free cells.

        Sampled every quarter cell, so a segment may graze a blocked cell's corner by at
        most that much; the grid's inflation by the walker radius absorbs it. Every
        segment gets the same number of samples, enough for the longest (or
        ``samples``, at least that).
        """
        a = np.asarray(a, float)
        b = np.asarray(b, float)
        a, b = np.broadcast_arrays(a, b)
        shape = a.shape[:-1]
        a, b = a.reshape(-1, 2), b.reshape(-1, 2)
        m = samples if samples is not None else self._samples(np.linalg.norm(b - a, axis=1))
        t = np.linspace(0.0, 1.0, m)
        free = np.ascontiguousarray(self.grid.free, bool)
        origin = np.asarray(self.grid.origin, float)
        return sampled_free(a, b, t, origin, float(self.grid.cell), free).reshape(shape)

    def _samples(self, length) -> int:
        """Samples per segment of :meth:`line_of_sight` for segments of ``length`` (m)."""
        return max(int(np.ceil(np.max(length, initial=0.0) / (self.grid.cell / 4))) + 1, 2)

    def smooth(self, points: np.ndarray) -> np.ndarray:
        """String-pull a polyline (K, 2): keep only the waypoints needed for line of sight."""
        pts = np.asarray(points, float).reshape(-1, 2)
        if len(pts) <= 2:
            return pts
        keep = [0]
        i = 0
        while i < len(pts) - 1:
            i = i + 1 + self._farthest_visible(pts[i], pts[i + 1:])
            keep.append(i)
        return pts[keep]

    def _farthest_visible(self, start, later, chunk: int = 16) -> int:
        """Index of the farthest point of ``later`` in sampled line of sight of ``start``
        and clear of every footprint by the walker's radius (0, the next grid neighbour,
        when none is). Tested from the far end, ``chunk`` points at a time, each with the
        sample count the whole set would get, so the answer is that of testing them all."""
        m = self._samples(np.linalg.norm(later - start, axis=1))
        for hi in range(len(later), 1, -chunk):
            lo = max(hi - chunk, 1)
            seg = later[lo:hi]
            begin = np.broadcast_to(start, seg.shape)
            # Sampled line of sight, then the exact clearance: a pulled string must keep
            # the walker's radius from every footprint (collision uses the same ones).
            vis = self.line_of_sight(begin, seg, samples=m)
            if vis.any():
                vis[vis] = self.grid.clear_segments(begin[vis], seg[vis])
                if vis.any():
                    return lo + int(np.nonzero(vis)[0].max())
        return 0

    def path(self, a, b, snap: float = 1.5, memo: bool = True) -> np.ndarray | None:
        """Smoothed walking path from floor point ``a`` to ``b``.

        ``memo=False`` answers without the memo of requests (reading or filling it):
        the same path, at a request's own cost (``bench/paths.py``).

        Returns
        -------
        (K, 2) array or None
            Waypoints after ``a`` (``a`` itself is not included), the last one being
            ``b`` (or the nearest free cell centre when ``b`` itself is not walkable);
            empty when ``a`` and ``b`` are the same point, None when ``b`` cannot be
            reached (or either end is more than ``snap`` metres from a free cell).
        """
        a = np.asarray(a, float)
        b = np.asarray(b, float)
        if not memo:
            return self._search(a, b, snap)
        key = (a.tobytes(), b.tobytes(), float(snap))
        if key in self._memo:
            self._memo.move_to_end(key)
            p = self._memo[key]
            return None if p is None else p.copy()
        p = self._search(a, b, snap)
        self._memo[key] = None if p is None else p.copy()
        if len(self._memo) > MEMO_SIZE:
            self._memo.popitem(last=False)
        return p

    def _search(self, a: np.ndarray, b: np.ndarray, snap: float) -> np.ndarray | None:
        src, dst = self._node_near(a, snap), self._node_near(b, snap)
        if src < 0 or dst < 0:
            return None
        if src == dst:
            end = b if bool(self.grid.is_free(b)) else self.grid.to_world(self.cells[dst])
            return np.asarray([end]) if np.linalg.norm(end - a) > 1e-9 else np.zeros((0, 2))
        pred = self.tree(src)
        if pred[dst] < 0:
            return None
        if self._kernel_args is not None:
            return compiled_paths.pulled(a, b, src, dst, pred, *self._kernel_args)
        chain = [dst]
        while chain[-1] != src:  # walk the predecessor tree back; tens of cells at most
            chain.append(int(pred[chain[-1]]))
        pts = self.grid.to_world(self.cells[np.array(chain[::-1])])
        # Replace the end cell centres by the true end points where those are walkable.
        if bool(self.grid.is_free(a)):
            pts[0] = a
        if bool(self.grid.is_free(b)):
            pts[-1] = b
        pts = self.smooth(np.vstack([a, pts]) if not np.allclose(pts[0], a) else pts)
        return pts[1:]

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
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

# Half the offsets of the 8-neighbourhood; the graph is undirected.
_OFFSETS = ((1, 0), (0, 1), (1, 1), (1, -1))


class PathFinder:
    """Shortest smoothed paths between floor points of one level.

    Parameters
    ----------
    grid : WalkGrid
        Anything with ``free`` ((nx, nz) bool, x first), ``cell``, ``to_cell``,
        ``to_world``, ``is_free`` and ``nearest_free`` as :class:`umbra.game.level.walkgrid.WalkGrid`.
    """

    def __init__(self, grid):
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

    @classmethod
    def from_level(cls, level, cell: float = 0.25, radius: float = 0.3) -> "PathFinder":
        """Path finder on the walk grid of a :class:`umbra.game.level.Level`."""
        from umbra.game.level.walkgrid import WalkGrid

        return cls(WalkGrid.from_level(level, cell=cell, radius=radius))

    # -- queries ----------------------------------------------------------------------
    def _node_near(self, xz, max_dist: float) -> int:
        ij = self.grid.nearest_free(np.asarray(xz, float), max_dist=max_dist)
        return -1 if ij is None else int(self.node[ij])

    def line_of_sight(self, a, b) -> np.ndarray:
        """Whether straight segments a-b ((…, 2) each) stay on free cells.

        Sampled every quarter cell, so a segment may graze a blocked cell's corner by at
        most that much; the grid's inflation by the walker radius absorbs it.
        """
        a = np.asarray(a, float)
        b = np.asarray(b, float)
        a, b = np.broadcast_arrays(a, b)
        shape = a.shape[:-1]
        a, b = a.reshape(-1, 2), b.reshape(-1, 2)
        step = self.grid.cell / 4
        length = np.linalg.norm(b - a, axis=1)
        m = int(np.ceil(length.max(initial=0.0) / step)) + 1
        t = np.linspace(0.0, 1.0, max(m, 2))
        pts = a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]
        return self.grid.is_free(pts).all(axis=1).reshape(shape)

    def smooth(self, points: np.ndarray) -> np.ndarray:
        """String-pull a polyline (K, 2): keep only the waypoints needed for line of sight."""
        pts = np.asarray(points, float).reshape(-1, 2)
        if len(pts) <= 2:
            return pts
        keep = [0]
        i = 0
        while i < len(pts) - 1:
            later = pts[i + 1:]
            start = np.broadcast_to(pts[i], later.shape)
            # Sampled line of sight, then the exact clearance: a pulled string must keep
            # the walker's radius from every footprint (collision uses the same ones).
            vis = self.line_of_sight(start, later)
            if vis.any():
                vis[vis] = self.grid.clear_segments(start[vis], later[vis])
            vis[0] = True  # the next grid neighbour is always reachable
            i = i + 1 + int(np.nonzero(vis)[0].max())
            keep.append(i)
        return pts[keep]

    def path(self, a, b, snap: float = 1.5) -> np.ndarray | None:
        """Smoothed walking path from floor point ``a`` to ``b``.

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
        src, dst = self._node_near(a, snap), self._node_near(b, snap)
        if src < 0 or dst < 0:
            return None
        if src == dst:
            end = b if bool(self.grid.is_free(b)) else self.grid.to_world(self.cells[dst])
            return np.asarray([end]) if np.linalg.norm(end - a) > 1e-9 else np.zeros((0, 2))
        dist, pred = dijkstra(self.graph, directed=False, indices=src,
                              return_predecessors=True)
        if not np.isfinite(dist[dst]):
            return None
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

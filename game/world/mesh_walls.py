"""The player's disc against the meshes' floor outlines: convex polygons, not rectangles.

Boxes stay rectangles (:func:`umbra.game.world.player.push_out` clamps to them); a mesh
collides with its footprint (:func:`umbra.game.level.footprints.mesh_footprint`, the very
polygon the walk grid, the loader's checks and the map use). :class:`MeshWalls` holds those
polygons padded to one vertex count with every edge's vector, length and outward normal
computed once, so this readable form and the compiled one
(:func:`umbra.game.world.compiled.mesh_walls.deepest_mesh`) start from the same numbers and
repeat the same float operations: they give the same bits.

The rule, per polygon: the disc's centre p is inside when it lies on the inner side of
(or on) every edge; then, or when p lies on the outline, the overlap is the deepest
possible (infinite, as a centre inside a box) and the disc leaves through the nearest
edge's line along its outward normal, by that edge's distance plus the radius. Otherwise
the overlap is the radius less p's distance to the outline (its nearest edge, the first
of equals) and the push is along p minus the outline's closest point. Polygons whose
bounding box lies farther than the radius are skipped. Of all polygons the deepest
overlap wins, the first of equals.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class MeshWalls:
    """Convex counter-clockwise floor polygons (M of them) the player's disc collides with.

    Attributes
    ----------
    vertices : (M, K, 2) array
        Each polygon's vertices, its last one repeated up to K (zero-length edges, skipped).
    edges : (M, K, 2) array
        ``vertices[:, i + 1] - vertices[:, i]`` (the last edge closes the polygon).
    edge2 : (M, K) array
        Squared edge lengths.
    length : (M, K) array
        Edge lengths (0 for the padding).
    normal : (M, K, 2) array
        Outward unit normals (``(e_z, -e_x) / length``; 0 for the padding).
    lo, hi : (M, 2) arrays
        Bounding boxes.
    """

    vertices: np.ndarray
    edges: np.ndarray
    edge2: np.ndarray
    length: np.ndarray
    normal: np.ndarray
    lo: np.ndarray
    hi: np.ndarray

    @classmethod
    def of(cls, polygons) -> "MeshWalls":
        """From convex counter-clockwise polygons, each (K_j, 2) with K_j >= 3."""
        polys = [np.asarray(p, float).reshape(-1, 2) for p in polygons]
        k = max((len(p) for p in polys), default=1)
        v = np.zeros((len(polys), k, 2))
        for j, p in enumerate(polys):
            v[j, :len(p)], v[j, len(p):] = p, p[-1]
        e = np.roll(v, -1, axis=1) - v
        e2 = e[..., 0] * e[..., 0] + e[..., 1] * e[..., 1]
        length = np.sqrt(e2)
        real = length > 0
        safe = np.where(real, length, 1.0)
        normal = np.stack([np.where(real, e[..., 1] / safe, 0.0),
                           np.where(real, -e[..., 0] / safe, 0.0)], axis=-1)
        C = np.ascontiguousarray
        return cls(C(v), C(e), C(e2), C(length), C(normal), C(v.min(axis=1)),
                   C(v.max(axis=1)))

    def __len__(self) -> int:
        return len(self.vertices)

    def polygon(self, j: int) -> np.ndarray:
        """Polygon ``j`` without its padding (K_j, 2)."""
        n = int(np.count_nonzero(self.length[j] > 0))
        return self.vertices[j, :max(n, 1)]

    def covers(self, points) -> np.ndarray:
        """Whether floor points (…, 2) lie inside or on any of the polygons."""
        q = np.asarray(points, float)
        out = np.zeros(q.shape[:-1], bool)
        for j in range(len(self)):
            a = q[..., None, :] - self.vertices[j]                    # (…, K, 2)
            e = self.edges[j]
            side = e[:, 0] * a[..., 1] - e[:, 1] * a[..., 0]
            out |= ((side >= 0.0) | ~(self.length[j] > 0)).all(axis=-1)
        return out

    def as_tuple(self) -> tuple:
        """The arrays in the order the compiled form takes them."""
        return (self.vertices, self.edges, self.edge2, self.length, self.normal, self.lo,
                self.hi)


NO_MESH_WALLS = MeshWalls.of([])


def deepest_mesh(p, radius: float, walls: MeshWalls) -> tuple[float, np.ndarray]:
    """The deepest overlap of a disc with the polygons and the push that ends it.

    Parameters
    ----------
    p : (2,) array
        Disc centre (x, z).
    radius : float
    walls : MeshWalls

    Returns
    -------
    depth : float
        How deep the disc overlaps its deepest polygon (``inf`` with its centre inside
        or on it, ``-inf`` with no polygon within reach; <= 0: no overlap).
    push : (2,) array
        The move out of that polygon (zeros when ``depth`` is ``-inf``).
    """
    if len(walls) == 0:
        return -np.inf, np.zeros(2)
    real = walls.length > 0                                     # (M, K)
    a = p - walls.vertices                                      # (M, K, 2)
    e = walls.edges
    t = (a[..., 0] * e[..., 0] + a[..., 1] * e[..., 1]) / np.where(real, walls.edge2, 1.0)
    t = np.minimum(np.maximum(t, 0.0), 1.0)
    d0, d1 = a[..., 0] - t * e[..., 0], a[..., 1] - t * e[..., 1]   # p - closest point
    dist = np.where(real, np.hypot(d0, d1), np.inf)
    side = np.where(real, (e[..., 0] * a[..., 1] - e[..., 1] * a[..., 0])
                    / np.where(real, walls.length, 1.0), np.inf)   # > 0: inner side
    rows = np.arange(len(walls))
    near_edge, gap_edge = np.argmin(dist, axis=1), np.argmin(side, axis=1)
    nearest = dist[rows, near_edge]
    within = ((p >= walls.lo - radius) & (p <= walls.hi + radius)).all(axis=1)
    inside = (side >= 0.0).all(axis=1) | (nearest == 0.0)
    depth = np.where(within, np.where(inside, np.inf, radius - nearest), -np.inf)
    j = int(np.argmax(depth))
    if depth[j] == -np.inf:
        return -np.inf, np.zeros(2)
    if inside[j]:
        g = gap_edge[j]
        return np.inf, walls.normal[j, g] * (side[j, g] + radius)
    k = near_edge[j]
    return float(depth[j]), np.array([d0[j, k] / nearest[j] * depth[j],
                                      d1[j, k] / nearest[j] * depth[j]])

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

from game.level.tuning import Tuning

PLAYER_RADIUS = Tuning.player_radius
"""Default radius (m) of the player's (and a guard's) body disc: the tuning default."""

BLOCK_HEIGHT = 1.8
"""A box whose bottom is at or above this height (m) is walked under, not around."""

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
class Footprint:
    """The floor outline of one blocking object: a convex polygon, counter-clockwise.

    ``kind`` is ``'box'`` or ``'mesh'``, used in messages ("inside box 'crate-3'").
    """

    kind: str
    name: str
    polygon: np.ndarray  # (K, 2) convex, counter-clockwise in (x, z)

    @property
    def label(self) -> str:
        return f"{self.kind} '{self.name}'"

    @cached_property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.polygon.min(axis=0), self.polygon.max(axis=0)

    def distance(self, points) -> np.ndarray:
        """Distance (…,) from floor points (…, 2) to the polygon; 0 inside."""
        return polygon_distance(self.polygon, points)

    def segment_distance(self, a, b) -> float:
        """Distance from the segment a-b to the polygon (0 when they touch or cross)."""
        return segment_polygon_distance(np.asarray(a, float), np.asarray(b, float), self.polygon)


def box_footprint(name: str, bmin, bmax) -> Footprint:
    """Footprint of an axis-aligned box given its (3,) corners."""
    x0, z0, x1, z1 = float(bmin[0]), float(bmin[2]), float(bmax[0]), float(bmax[2])
    poly = np.array([[x0, z0], [x1, z0], [x1, z1], [x0, z1]])
    return Footprint("box", name, poly)


def convex_hull_2d(points) -> np.ndarray:
    """Counter-clockwise convex hull of (N, 2) points (monotone chain; no scipy Qhull
    failures on flat or tiny inputs). Degenerate inputs give a 1- or 2-point hull."""
    pts = np.unique(np.asarray(points, float).reshape(-1, 2), axis=0)
    if len(pts) <= 2:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(tuple(p))
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(tuple(p))
    return np.array(lower[:-1] + upper[:-1], float)


def mesh_footprint(name: str, vertices) -> Footprint:
    """Footprint of a mesh: the floor rectangle of its bounds (x, z).

    The one footprint a mesh has everywhere: the loader's checks, the walk grid, the
    guards' paths, the player's collision (:func:`game.world.player.colliders`, the same
    rectangle) and the level map. The convex hull would hug a rotated mesh more
    closely, but the player collides with rectangles; two shapes let the walk grid call
    floor free that collision then pushes the player off.
    """
    v = np.asarray(vertices, float).reshape(-1, 3)
    lo, hi = v.min(axis=0), v.max(axis=0)
    return Footprint("mesh", name, np.array([[lo[0], lo[2]], [hi[0], lo[2]], [hi[0], hi[2]],
                                             [lo[0], hi[2]]]))


def polygon_distance(poly: np.ndarray, points) -> np.ndarray:
    """Distance from points (…, 2) to a convex CCW polygon (K, 2); 0 inside or on it."""
    p = np.asarray(points, float)
    shape = p.shape[:-1]
    p = p.reshape(-1, 2)
    poly = np.asarray(poly, float)
    if len(poly) == 1:
        return np.linalg.norm(p - poly[0], axis=1).reshape(shape)
    a = poly
    b = np.roll(poly, -1, axis=0)
    if len(poly) == 2:  # a segment: do not count it twice, and it has no inside
        a, b = poly[:1], poly[1:]
    e = b - a                                   # (K, 2)
    ap = p[:, None, :] - a[None]                # (N, K, 2)
    ee = np.maximum((e * e).sum(-1), 1e-300)
    t = np.clip((ap * e[None]).sum(-1) / ee, 0.0, 1.0)
    closest = a[None] + t[..., None] * e[None]
    d = np.linalg.norm(p[:, None, :] - closest, axis=-1).min(axis=1)
    if len(poly) >= 3:
        crossz = e[None, :, 0] * ap[..., 1] - e[None, :, 1] * ap[..., 0]
        inside = (crossz >= 0).all(axis=1)
        d = np.where(inside, 0.0, d)
    return d.reshape(shape)


def _seg_seg_distance(p0, p1, q0, q1) -> float:
    """Distance between segments p0-p1 and q0-q1 in 2D."""
    d1, d2 = p1 - p0, q1 - q0

    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    o1, o2 = orient(p0, p1, q0), orient(p0, p1, q1)
    o3, o4 = orient(q0, q1, p0), orient(q0, q1, p1)
    if ((o1 > 0) != (o2 > 0)) and ((o3 > 0) != (o4 > 0)) and o1 * o2 < 0 and o3 * o4 < 0:
        return 0.0

    def pt_seg(x, a, d):
        dd = float(d @ d)
        t = 0.0 if dd == 0 else min(max(float((x - a) @ d) / dd, 0.0), 1.0)
        return float(np.linalg.norm(x - (a + t * d)))

    return min(pt_seg(q0, p0, d1), pt_seg(q1, p0, d1), pt_seg(p0, q0, d2), pt_seg(p1, q0, d2))


def segment_polygon_distance(a: np.ndarray, b: np.ndarray, poly: np.ndarray) -> float:
    """Distance from segment a-b to a convex CCW polygon; 0 if they touch or overlap."""
    poly = np.asarray(poly, float)
    if float(polygon_distance(poly, np.stack([a, b])).min()) == 0.0:
        return 0.0
    k = len(poly)
    edges = [(poly[i], poly[(i + 1) % k]) for i in range(k if k > 2 else max(k - 1, 1))]
    if k == 1:
        edges = [(poly[0], poly[0])]
    return min(_seg_seg_distance(a, b, q0, q1) for q0, q1 in edges)


# -- many points / segments against many polygons at once --------------------------------
_CHUNK = 250_000   # pairs x vertices per chunk of the (P, K, 2) work arrays: bounded memory


@dataclass(frozen=True, eq=False)
class PolygonSet:
    """Convex CCW polygons padded to one vertex count, for vectorised distance queries.

    Attributes
    ----------
    vertices : (F, K, 2) array
        Each polygon's vertices, its last vertex repeated up to K (the repeats make
        zero-length edges, which change no distance).
    solid : (F,) bool array
        Whether a polygon has an inside (3 or more vertices; a 1- or 2-point hull is a
        point or a segment).
    """

    vertices: np.ndarray
    solid: np.ndarray

    @classmethod
    def of(cls, polygons) -> "PolygonSet":
        polys = [np.asarray(p, float).reshape(-1, 2) for p in polygons]
        k = max((len(p) for p in polys), default=1)
        v = np.zeros((len(polys), k, 2))
        for i, p in enumerate(polys):
            v[i, :len(p)] = p
            v[i, len(p):] = p[-1]
        return cls(v, np.array([len(p) >= 3 for p in polys], bool))

    def __len__(self) -> int:
        return len(self.vertices)

    @cached_property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(F, 2) minimum and maximum corners of each polygon."""
        return self.vertices.min(axis=1), self.vertices.max(axis=1)

    def _pairs(self, lo, hi, within):
        """Indices (rows, polygons) of the pairs whose boxes lie within ``within``: the
        only pairs whose distance can be below it (all pairs when ``within`` is None)."""
        n, f = len(lo), len(self)
        if within is None:
            return np.repeat(np.arange(n), f), np.tile(np.arange(f), n)
        pmin, pmax = self.bounds
        near = ((lo[:, None, :] <= pmax[None] + within) &
                (hi[:, None, :] >= pmin[None] - within)).all(axis=2)
        return np.nonzero(near)

    def point_distances(self, points, within: float | None = None) -> np.ndarray:
        """Distances (N, F) from floor points (N, 2) to every polygon; 0 inside or on it.

        With ``within``, only pairs whose bounding boxes are closer than it are computed;
        the others are ``inf`` (they are farther than ``within``)."""
        p = np.asarray(points, float).reshape(-1, 2)
        out = np.full((len(p), len(self)), np.inf)
        if len(self) == 0 or len(p) == 0:
            return out
        ip, jf = self._pairs(p, p, within)
        for s in range(0, len(ip), self._step()):
            i, j = ip[s:s + self._step()], jf[s:s + self._step()]
            out[i, j] = _pair_point_distance(p[i], self.vertices[j], self.solid[j])
        return out

    def segment_distances(self, a, b, within: float | None = None) -> np.ndarray:
        """Distances (S, F) from segments a[s]-b[s] ((S, 2) each) to every polygon; 0 when
        a segment touches, crosses or lies inside a polygon. ``within`` as in
        :meth:`point_distances`."""
        a = np.asarray(a, float).reshape(-1, 2)
        b = np.asarray(b, float).reshape(-1, 2)
        out = np.full((len(a), len(self)), np.inf)
        if len(self) == 0 or len(a) == 0:
            return out
        ip, jf = self._pairs(np.minimum(a, b), np.maximum(a, b), within)
        for s in range(0, len(ip), self._step()):
            i, j = ip[s:s + self._step()], jf[s:s + self._step()]
            out[i, j] = _pair_segment_distance(a[i], b[i], self.vertices[j], self.solid[j])
        return out

    def _step(self) -> int:
        return max(1, _CHUNK // max(1, self.vertices.shape[1]))


def _pair_point_distance(p, v, solid) -> np.ndarray:
    """Distance (P,) from points p (P, 2) to padded convex polygons v (P, K, 2)."""
    e = np.roll(v, -1, axis=1) - v
    ap = p[:, None, :] - v                                   # (P, K, 2)
    ee = np.maximum((e * e).sum(-1), 1e-300)
    t = np.clip((ap * e).sum(-1) / ee, 0.0, 1.0)
    d = np.sqrt(((ap - t[..., None] * e) ** 2).sum(-1)).min(axis=1)
    inside = (e[..., 0] * ap[..., 1] - e[..., 1] * ap[..., 0] >= 0).all(axis=1) & solid
    return np.where(inside, 0.0, d)


def _pair_segment_distance(a, b, v, solid) -> np.ndarray:
    """Distance (P,) from segments a-b ((P, 2) each) to padded convex polygons v (P, K, 2)."""
    d = np.minimum(_pair_point_distance(a, v, solid), _pair_point_distance(b, v, solid))
    e = np.roll(v, -1, axis=1) - v
    u = (b - a)[:, None, :]                                  # (P, 1, 2)
    uu = np.maximum((u * u).sum(-1), 1e-300)
    av = v - a[:, None, :]
    t = np.clip((av * u).sum(-1) / uu, 0.0, 1.0)
    dv = np.sqrt(((av - t[..., None] * u) ** 2).sum(-1)).min(axis=1)   # vertices to segment

    def orient(o, dvec, q):
        return dvec[..., 0] * (q[..., 1] - o[..., 1]) - dvec[..., 1] * (q[..., 0] - o[..., 0])

    A = a[:, None, :]
    o1, o2 = orient(A, u, v), orient(A, u, v + e)
    o3, o4 = orient(v, e, A), orient(v, e, A + u)
    # Proper crossings only (strict signs): touching is already a zero distance above.
    cross = ((o1 * o2 < 0) & (o3 * o4 < 0)).any(axis=1)
    return np.where(cross, 0.0, np.minimum(d, dv))


def level_footprints(level) -> list[Footprint]:
    """Blocking footprints of a :class:`game.level.Level`: boxes below BLOCK_HEIGHT, meshes."""
    out = [box_footprint(b.name, b.min, b.max) for b in level.boxes
           if blocks_walking(b.min, b.max)]
    out += [mesh_footprint(m.name, m.vertices) for m in level.meshes
            if blocks_walking(*m.bounds)]
    return out


def blocks_walking(bmin, bmax) -> bool:
    """Whether an object spanning heights bmin[1]..bmax[1] stands in a walker's way."""
    return float(bmin[1]) < BLOCK_HEIGHT and float(bmax[1]) > 0.0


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
    def from_level(cls, level, cell: float = DEFAULT_CELL, radius: float = PLAYER_RADIUS) -> "WalkGrid":
        """Grid of a loaded :class:`game.level.Level`."""
        return cls.from_footprints(level.world_min, level.world_max, level_footprints(level),
                                   cell=cell, radius=radius)

    @classmethod
    def from_footprints(cls, world_min, world_max, footprints, cell: float = DEFAULT_CELL,
                        radius: float = PLAYER_RADIUS) -> "WalkGrid":
        """Rasterise blocking ``footprints`` (iterable of :class:`Footprint`) in the world."""
        if not cell > 0:
            raise ValueError("cell must be > 0")
        lo = np.asarray(world_min, float)
        hi = np.asarray(world_max, float)
        n = np.maximum(np.ceil((hi - lo) / cell - 1e-9).astype(int), 1)
        cx = lo[0] + (np.arange(n[0]) + 0.5) * cell
        cz = lo[1] + (np.arange(n[1]) + 0.5) * cell
        # Inside the world rectangle shrunk by the radius.
        free = ((cx >= lo[0] + radius) & (cx <= hi[0] - radius))[:, None] & \
               ((cz >= lo[1] + radius) & (cz <= hi[1] - radius))[None, :]
        for fp in footprints:
            fmin, fmax = fp.bounds
            # Only the cells whose centre can be within `radius` of the footprint.
            i0 = max(int(np.floor((fmin[0] - radius - lo[0]) / cell)), 0)
            i1 = min(int(np.ceil((fmax[0] + radius - lo[0]) / cell)) + 1, n[0])
            j0 = max(int(np.floor((fmin[1] - radius - lo[1]) / cell)), 0)
            j1 = min(int(np.ceil((fmax[1] + radius - lo[1]) / cell)) + 1, n[1])
            if i0 >= i1 or j0 >= j1:
                continue
            if fp.kind == "box":
                # Axis-aligned: the distance separates per axis (no (n, K) edge arrays).
                dx = np.maximum(np.maximum(fmin[0] - cx[i0:i1], cx[i0:i1] - fmax[0]), 0.0)
                dz = np.maximum(np.maximum(fmin[1] - cz[j0:j1], cz[j0:j1] - fmax[1]), 0.0)
                free[i0:i1, j0:j1] &= dx[:, None] ** 2 + dz[None, :] ** 2 >= radius * radius
                continue
            gx, gz = np.meshgrid(cx[i0:i1], cz[j0:j1], indexing="ij")
            d = fp.distance(np.stack([gx, gz], axis=-1))
            free[i0:i1, j0:j1] &= d >= radius
        free.setflags(write=False)
        origin = lo.copy()
        origin.setflags(write=False)
        return cls(origin=origin, cell=float(cell), radius=float(radius), free=free,
                   world_max=hi.copy(), footprints=tuple(footprints))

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
            d = self.polygons.segment_distances(a[ok], b[ok])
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
    def labels(self) -> np.ndarray:
        """Connected-component label of each free cell (0 for blocked), 4-connected."""
        from scipy import ndimage

        lab, _ = ndimage.label(self.free)
        lab.setflags(write=False)
        return lab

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
        return int(self.labels[ij[0], ij[1]])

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
        if i0 > i1 or j0 > j1:
            return np.zeros(0, int)
        ii, jj = np.nonzero(self.free[i0:i1 + 1, j0:j1 + 1])
        if len(ii) == 0:
            return np.zeros(0, int)
        cells = np.column_stack([ii + i0, jj + j0])
        centres = self.to_world(cells)
        q = np.clip(centres, rmin, rmax)
        inside = (q == centres).all(axis=1)
        ok = inside.copy()
        if (~inside).any():
            ok[~inside] = self.clear_segments(centres[~inside], q[~inside])
        return np.unique(self.labels[cells[ok, 0], cells[ok, 1]])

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
            return np.zeros(0, int)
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

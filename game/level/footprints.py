"""Floor footprints of blocking objects and their distances, one at a time and vectorised.

A footprint is the convex outline on the floor (x, z) of a box or a mesh that stands in
a walker's way (:func:`blocks_walking`): a box's floor rectangle, a mesh's convex hull
over the blocking band of heights (:func:`mesh_footprint`). :func:`polygon_distance` and
:func:`segment_polygon_distance` measure one point or segment against one polygon;
:class:`PolygonSet` measures many points or segments against many polygons in one numpy
pass (the loader's patrol checks, the walk grid's exact segment clearances).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from umbra.game.level.outline import band_outline

BLOCK_HEIGHT = 1.8
"""A box whose bottom is at or above this height (m) is walked under, not around."""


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


def box_footprints(boxes) -> list[Footprint]:
    """:func:`box_footprint` of each box (``name``, ``min``, ``max``) that
    :func:`blocks_walking`, in order: the same polygons, built as one array."""
    keep = [b for b in boxes if blocks_walking(b.min, b.max)]
    if not keep:
        return []
    lo = np.array([b.min for b in keep], float)[:, [0, 2]]
    hi = np.array([b.max for b in keep], float)[:, [0, 2]]
    polys = np.stack([lo, np.column_stack([hi[:, 0], lo[:, 1]]), hi,
                      np.column_stack([lo[:, 0], hi[:, 1]])], axis=1)    # (B, 4, 2), CCW
    return [Footprint("box", b.name, polys[k]) for k, b in enumerate(keep)]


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


def mesh_footprint(name: str, vertices, faces) -> Footprint | None:
    """Footprint of a mesh: the convex hull on the floor of its part between the floor
    and :data:`BLOCK_HEIGHT` (:func:`umbra.game.level.outline.band_outline`), or None when
    no part of it lies there.

    The one footprint a mesh has everywhere: the loader's checks, the walk grid, the
    guards' paths, the player's collision (:func:`umbra.game.world.player.colliders`
    takes these very polygons) and the level map. The band is the one boxes block in
    (:func:`blocks_walking`), so a mesh and a box of the same shape block alike.
    """
    poly = band_outline(vertices, faces, 0.0, BLOCK_HEIGHT)
    if poly is None:
        return None
    poly.setflags(write=False)   # shared by every user of the footprint (cached per mesh)
    return Footprint("mesh", name, poly)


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


_STRIP = 1_000_000   # grid points x polygon vertices per strip of grid_clear_of_polygon


def grid_clear_of_polygon(poly, xs, zs, radius: float) -> np.ndarray:
    """Whether each grid point (xs[i], zs[j]) lies at least ``radius`` from a convex CCW
    polygon: (len(xs), len(zs)) bool, the same as ``polygon_distance(...) >= radius``.

    Fast for hulls with many vertices: a point's largest signed distance to the edges'
    lines is a lower bound of its distance, so points farther than ``radius`` from
    some edge line are clear and points inside every line are not; only the band
    between (about the perimeter times the radius) is measured exactly. Done in strips,
    so no (points, vertices) array exceeds a million entries.
    """
    poly = np.asarray(poly, float).reshape(-1, 2)
    xs, zs = np.asarray(xs, float), np.asarray(zs, float)
    out = np.empty((len(xs), len(zs)), bool)
    e = np.roll(poly, -1, axis=0) - poly
    length = np.hypot(e[:, 0], e[:, 1])
    x, z = poly.T
    ccw = len(poly) >= 3 and float(x @ np.roll(z, -1) - z @ np.roll(x, -1)) > 0.0
    keep = length > 0
    n = np.column_stack([e[keep, 1], -e[keep, 0]]) / length[keep, None]   # outward
    offset = (n * poly[keep]).sum(axis=1)
    rows = max(1, _STRIP // max(1, len(zs) * len(poly)))
    for a in range(0, len(xs), rows):
        gx, gz = np.meshgrid(xs[a:a + rows], zs, indexing="ij")
        pts = np.stack([gx, gz], axis=-1)
        if not ccw:   # a point or a segment: no lines to bound by
            out[a:a + rows] = polygon_distance(poly, pts) >= radius
            continue
        f = (gx[..., None] * n[:, 0] + gz[..., None] * n[:, 1] - offset).max(axis=-1)
        clear = f > radius + 1e-9
        band = ~clear & (f > -1e-9)
        clear[band] = polygon_distance(poly, pts[band]) >= radius
        out[a:a + rows] = clear
    return out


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
        if polys and all(len(p) == k for p in polys):   # boxes only: nothing to pad
            return cls(np.array(polys), np.full(len(polys), k >= 3, bool))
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
    """Blocking footprints of a :class:`umbra.game.level.Level`: boxes below BLOCK_HEIGHT, meshes."""
    return box_footprints(level.boxes) + mesh_footprints(level.meshes)


def mesh_footprints(meshes) -> list[Footprint]:
    """Footprints of the meshes (each with ``name``, ``vertices``, ``faces``) that block
    walking, in order (:func:`mesh_footprint`; a mesh with nothing in the band has none)."""
    fps = [_footprint_of(m) for m in meshes if blocks_walking(*m.bounds)]
    return [f for f in fps if f is not None]


_MESH_FOOTPRINTS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _footprint_of(mesh) -> Footprint | None:
    """:func:`mesh_footprint` of a mesh instance, computed once per instance (the loader,
    the walk grid, collision and the map all ask for it; a hull of a large mesh costs)."""
    try:
        return _MESH_FOOTPRINTS[mesh]
    except (KeyError, TypeError):
        pass
    fp = mesh_footprint(mesh.name, mesh.vertices, mesh.faces)
    try:
        _MESH_FOOTPRINTS[mesh] = fp
    except TypeError:   # not weakly referable: not cached
        pass
    return fp


def blocks_walking(bmin, bmax) -> bool:
    """Whether an object spanning heights bmin[1]..bmax[1] stands in a walker's way."""
    return float(bmin[1]) < BLOCK_HEIGHT and float(bmax[1]) > 0.0

"""Visibility of points from spotlights through level geometry (CPU, pure numpy).

Boxes are intersected as boxes (exact slab tests vectorised over segment x box pairs),
mesh triangles with trimesh's ray caster. This is the gameplay side of the shadow
maps: a guard sees the player where ``lit_exposure`` says the player is lit.

"Model only what a scene needs": a light whose range ball misses every point is
skipped, points with zero exposure cast no ray, and a segment is slab-tested only
against the boxes its bounding box overlaps.

Accepted domain: every coordinate (segment ends, box corners, mesh vertices, light
positions) and every light range must be at most
:data:`engine.cone.MAX_MAGNITUDE_F64` (1e150 m) in absolute value, the float64 limit
of :mod:`engine.cone`. Within it no difference, square or norm formed here can
overflow; beyond it the functions raise ``ValueError`` instead of answering from an
overflowed ``inf`` (which made the slab test report a blocked segment as visible).
Resolution is relative, as for any float64 segment test: an occluder thinner than
~1e-15 of the segment's length (a 2 m crate on a 2e150 m segment, or a 1e-14 m sliver
on a 10 m one) is below the rounding of the segment parameter and may be missed.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from engine.cone import MAX_MAGNITUDE_F64, Spotlight, check_magnitudes, exposure

__all__ = ["Occluders", "visibility", "lit_exposure"]

# Hits closer than this fraction of the segment to either end are ignored, so a point
# lying on a box face (a foot on the floor, a player on a crate) or a lamp mounted on
# a wall does not shadow itself.
END_EPS = 1e-6

# Rows of the (segments x boxes) overlap mask processed at once: bounds the
# temporaries to ~ _CHUNK * B * 3 booleans.
_CHUNK = 8192


def _points(name: str, x) -> np.ndarray:
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3) or (3,), got {np.shape(x)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    _check_limit(name, arr)
    return arr


def _check_limit(name: str, arr: np.ndarray) -> None:
    if arr.size and np.max(np.abs(arr)) > MAX_MAGNITUDE_F64:
        raise ValueError(f"{name}: coordinates beyond {MAX_MAGNITUDE_F64:g} m are outside "
                         f"the accepted domain")


class Occluders:
    """The level's opaque geometry, built once per level.

    Parameters
    ----------
    box_min, box_max : array_like, shape (B, 3)
        Corners of axis-aligned boxes (walls, crates, floor slabs), world frame,
        ``box_min <= box_max``. B may be 0.
    meshes : sequence of trimesh.Trimesh, optional
        Triangle meshes already in world coordinates. They are merged into one
        mesh with one ray intersector (rtree-accelerated; embree if installed).

    Raises
    ------
    ValueError
        On wrong shapes, non-finite corners, ``box_min > box_max``, or a corner or
        mesh vertex beyond ``MAX_MAGNITUDE_F64`` (1e150 m).
    """

    def __init__(self, box_min, box_max, meshes: Sequence = ()):
        bmin = np.array(box_min, dtype=np.float64)  # copies: flags below stay ours
        bmax = np.array(box_max, dtype=np.float64)
        for name, arr in (("box_min", bmin), ("box_max", bmax)):
            if arr.size == 0:
                continue
            if arr.ndim != 2 or arr.shape[1] != 3:
                raise ValueError(f"{name} must have shape (B, 3), got {arr.shape}")
        bmin = bmin.reshape(-1, 3)
        bmax = bmax.reshape(-1, 3)
        if bmin.shape != bmax.shape:
            raise ValueError(f"box_min {bmin.shape} and box_max {bmax.shape} differ")
        if not (np.all(np.isfinite(bmin)) and np.all(np.isfinite(bmax))):
            raise ValueError("box corners must be finite")
        if np.any(bmin > bmax):
            raise ValueError("box_min must be <= box_max on every axis")
        _check_limit("box corners", bmin)
        _check_limit("box corners", bmax)
        bmin.setflags(write=False)
        bmax.setflags(write=False)
        self.box_min = bmin
        self.box_max = bmax

        self._mesh = None
        self._ray = None
        meshes = [m for m in meshes if len(m.faces)]
        if meshes:
            import trimesh  # only levels with meshes pay for the import

            mesh = trimesh.util.concatenate(meshes) if len(meshes) > 1 else meshes[0]
            if not np.all(np.isfinite(mesh.vertices)):
                raise ValueError("mesh vertices must be finite")
            _check_limit("mesh vertices", np.asarray(mesh.vertices))
            self._mesh = mesh
            self._ray = mesh.ray
            self._mesh_lo, self._mesh_hi = mesh.bounds

    @property
    def n_boxes(self) -> int:
        return len(self.box_min)

    def segment_visible(self, a, b) -> np.ndarray:
        """Whether each open segment a -> b is free of boxes and triangles.

        Parameters
        ----------
        a : array_like, shape (N, 3)
            Segment starts (e.g. the points to light).
        b : array_like, shape (N, 3) or (3,)
            Segment ends (e.g. one light position for all).

        Returns
        -------
        ndarray of float64, shape (N,)
            1.0 where the segment meets no box interior and no triangle, 0.0 where
            it does. Hits within ``END_EPS`` of the segment length from either end
            are ignored; a segment that only touches a box face or edge is visible.

        Raises
        ------
        ValueError
            On wrong or mismatched shapes, non-finite coordinates, or a coordinate
            beyond ``MAX_MAGNITUDE_F64`` (1e150 m).
        """
        a = _points("a", a)
        b = _points("b", b)
        if b.shape[0] == 1 and a.shape[0] != 1:
            b = np.broadcast_to(b, a.shape)
        if a.shape != b.shape:
            raise ValueError(f"a {a.shape} and b {b.shape} differ")
        blocked = np.zeros(len(a), dtype=bool)
        if self.n_boxes:
            for s in range(0, len(a), _CHUNK):
                sl = slice(s, s + _CHUNK)
                blocked[sl] = self._boxes_block(a[sl], b[sl])
        if self._ray is not None:
            todo = np.nonzero(~blocked)[0]
            if len(todo):
                blocked[todo] = self._mesh_blocks(a[todo], b[todo])
        return np.where(blocked, 0.0, 1.0)

    def _boxes_block(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        lo = np.minimum(a, b)
        hi = np.maximum(a, b)
        # Strict: a segment whose bounding box only touches a box cannot enter its
        # interior. This prefilter is where nearly all pairs are dropped.
        cand = np.all(lo[:, None, :] < self.box_max[None, :, :], axis=2) & \
            np.all(hi[:, None, :] > self.box_min[None, :, :], axis=2)
        si, bi = np.nonzero(cand)
        out = np.zeros(len(a), dtype=bool)
        if len(si) == 0:
            return out
        o = a[si]
        d = b[si] - o
        bmin = self.box_min[bi]
        bmax = self.box_max[bi]
        nz = d != 0
        safe = np.where(nz, d, 1.0)
        u1 = (bmin - o) / safe
        u2 = (bmax - o) / safe
        # A segment parallel to a slab is inside it for all u or for none; strict so
        # that a segment lying in a face plane does not count as entering.
        inside = (bmin < o) & (o < bmax)
        lo_k = np.where(nz, np.minimum(u1, u2), np.where(inside, -np.inf, np.inf))
        hi_k = np.where(nz, np.maximum(u1, u2), np.where(inside, np.inf, -np.inf))
        u_near = np.maximum(lo_k.max(axis=1), END_EPS)
        u_far = np.minimum(hi_k.min(axis=1), 1.0 - END_EPS)
        hit = u_near < u_far
        np.logical_or.at(out, si[hit], True)
        return out

    def _mesh_blocks(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        out = np.zeros(len(a), dtype=bool)
        lo = np.minimum(a, b)
        hi = np.maximum(a, b)
        near = np.all(lo <= self._mesh_hi, axis=1) & np.all(hi >= self._mesh_lo, axis=1)
        idx = np.nonzero(near)[0]
        if len(idx) == 0:
            return out
        o = a[idx]
        d = b[idx] - o
        length = np.linalg.norm(d, axis=1)
        ok = length > 0
        idx, o, d, length = idx[ok], o[ok], d[ok], length[ok]
        if len(idx) == 0:
            return out
        u = d / length[:, None]
        loc, ray_i, _ = self._ray.intersects_location(o, u, multiple_hits=True)
        if len(ray_i):
            t = np.einsum("ij,ij->i", loc - o[ray_i], u[ray_i])
            L = length[ray_i]
            inner = (t > END_EPS * L) & (t < (1.0 - END_EPS) * L)
            out[idx[ray_i[inner]]] = True
        return out


def visibility(occluders: Occluders | None, light: Spotlight, points) -> np.ndarray:
    """Visibility of the light's apex from each point, 0 or 1.

    Parameters
    ----------
    occluders : Occluders or None
        None means an empty level (everything visible).
    light : Spotlight
    points : array_like, shape (N, 3)

    Returns
    -------
    ndarray of float64, shape (N,)
        1.0 where the segment point -> apex is unobstructed. Computed for every point,
        lit or not; ``lit_exposure`` is the call that skips unlit points.

    Raises
    ------
    ValueError
        On a wrong shape, non-finite points, or points or a light position beyond
        ``MAX_MAGNITUDE_F64`` (1e150 m).
    """
    pts = _points("points", points)
    _check_limit("light position", light.position)
    if occluders is None:
        return np.ones(len(pts))
    return occluders.segment_visible(pts, light.position)


def lit_exposure(occluders: Occluders | None, lights: Sequence[Spotlight], points) -> np.ndarray:
    """Occluded irradiance: sum over lights of ``exposure * visibility``.

    Parameters
    ----------
    occluders : Occluders or None
    lights : sequence of Spotlight
    points : array_like, shape (N, 3)

    Returns
    -------
    ndarray of float64, shape (N,)
        Scalar intensity (colour ignored), >= 0.

    Raises
    ------
    ValueError
        On a wrong shape, non-finite points, or points, a light position or a light
        range beyond ``MAX_MAGNITUDE_F64`` (1e150 m), whether or not that light
        reaches the points.

    Notes
    -----
    Rays are cast only for points with non-zero exposure, and lights whose range
    ball misses the points' bounding box are skipped without evaluating anything.
    """
    pts = _points("points", points)
    total = np.zeros(len(pts))
    if len(pts) == 0:
        return total
    for light in lights:  # validate all up front: a skipped light must not hide an error
        check_magnitudes(light, dtype=np.float64)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    for light in lights:
        gap = np.maximum(np.maximum(lo - light.position, light.position - hi), 0.0)
        if float(np.sqrt(gap @ gap)) >= light.range:  # distance falloff is 0 at range
            continue
        e = exposure(light, pts)
        lit = np.nonzero(e > 0)[0]
        if len(lit) == 0:
            continue
        if occluders is not None:
            e[lit] *= occluders.segment_visible(pts[lit], light.position)
        total += e
    return total

"""Visibility of points from spotlights through level geometry (CPU, pure numpy).

Boxes are intersected as boxes (exact slab tests vectorised over segment x box pairs),
mesh triangles with trimesh's ray caster. This is the gameplay side of the shadow
maps: a guard sees the player where ``lit_exposure`` says the player is lit.

"Model only what a scene needs": a light whose range ball misses every point is
skipped, points with zero exposure cast no ray, and a segment is slab-tested only
against the boxes its bounding box overlaps.

Dynamic occluders (guards' bodies, the very boxes the renderer draws and shadows with)
are passed per call (``extra_min`` / ``extra_max``), not baked into :class:`Occluders`:
they move every step, and the caller decides which of them a given light or eye must
ignore (a guard's own body for its own lamp and eyes, the player's body for its own
sample points).

Ends are exact for boxes: the test is whether the *open* segment meets the box's
*open* interior, with no tolerance at either end. A point on a box face is lit only
from the side the face looks to (a segment from it into the box enters the interior
at once), a lamp inside a box lights nothing outside it, and a segment that merely
touches a face, edge or corner is visible. For triangle meshes a relative tolerance
:data:`MESH_END_EPS` remains: a point on a mesh surface has no exact inside/outside
here, and the ray caster's own rounding would otherwise make it shadow itself.

Accepted domain: every coordinate (segment ends, box corners, mesh vertices, light
positions) and every light range must be at most
:data:`umbra.engine.cone.MAX_MAGNITUDE_F64` (1e150 m) in absolute value, the float64 limit
of :mod:`umbra.engine.cone`. Within it no difference, square or norm formed here can
overflow; beyond it the functions raise ``ValueError`` instead of answering from an
overflowed ``inf`` (which made the slab test report a blocked segment as visible).
Resolution is relative, as for any float64 segment test: an occluder thinner than
~1e-15 of the segment's length (a 2 m crate on a 2e150 m segment, or a 1e-14 m sliver
on a 10 m one) is below the rounding of the segment parameter and may be missed.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from umbra.engine.broadphase import slab_enter
from umbra.engine.cone import MAX_MAGNITUDE_F64, Spotlight, check_magnitudes, exposure

__all__ = ["Occluders", "visibility", "lit_exposure", "boxes_block", "first_entry"]

# Boxes: no hit is ignored near either end (the slab test is on the open segment
# against the open box, which already keeps a point on a face from shadowing itself
# from the side it faces). Kept as a name for the reference implementations.
END_EPS = 0.0

# Meshes: triangle hits closer than this fraction of the segment to either end are
# ignored, so a point on a mesh surface does not shadow itself through rounding.
MESH_END_EPS = 1e-6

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


def _extra_boxes(extra_min, extra_max) -> tuple[np.ndarray, np.ndarray]:
    if extra_min is None or extra_max is None:
        raise ValueError("extra_min and extra_max must be given together")
    emin = np.asarray(extra_min, dtype=np.float64).reshape(-1, 3)
    emax = np.asarray(extra_max, dtype=np.float64).reshape(-1, 3)
    if emin.shape != emax.shape:
        raise ValueError(f"extra_min {emin.shape} and extra_max {emax.shape} differ")
    if not (np.all(np.isfinite(emin)) and np.all(np.isfinite(emax))):
        raise ValueError("extra box corners must be finite")
    _check_limit("extra box corners", emin)
    _check_limit("extra box corners", emax)
    return emin, emax


def boxes_block(a: np.ndarray, b: np.ndarray, box_min: np.ndarray, box_max: np.ndarray,
                skip: np.ndarray | None = None) -> np.ndarray:
    """Whether each open segment a -> b (N, 3) enters the open interior of any box (B, 3).

    The slab test on the open parameter interval (0, 1), with no tolerance: the segment
    is blocked iff ``max(0, entry) < min(1, exit)`` over the box's three slabs. Inputs
    must already be validated (finite, within the magnitude limit). ``skip`` (N,) int
    names one box per segment that it ignores (-1: none).
    """
    lo = np.minimum(a, b)
    hi = np.maximum(a, b)
    # Strict: a segment whose bounding box only touches a box cannot enter its
    # interior. This prefilter is where nearly all pairs are dropped.
    cand = np.all(lo[:, None, :] < box_max[None, :, :], axis=2) & \
        np.all(hi[:, None, :] > box_min[None, :, :], axis=2)
    si, bi = np.nonzero(cand)
    if skip is not None:
        own = bi != skip[si]
        si, bi = si[own], bi[own]
    out = np.zeros(len(a), dtype=bool)
    if len(si) == 0:
        return out
    u_near, u_far = slab_enter(a[si], b[si], box_min[bi], box_max[bi])
    hit = u_near < u_far
    np.logical_or.at(out, si[hit], True)
    return out


def first_entry(a, b, box_min, box_max) -> np.ndarray:
    """Where each segment a -> b (N, 3) first enters the open interior of a box.

    Parameters
    ----------
    a, b : array_like, shape (N, 3)
    box_min, box_max : array_like, shape (B, 3)

    Returns
    -------
    ndarray of float64, shape (N,)
        The smallest segment parameter u in [0, 1) at which the open segment is inside
        some box (0 when ``a`` is inside one), ``inf`` where it enters none. Same exact
        slab test as :func:`boxes_block`.
    """
    a = _points("a", a)
    b = _points("b", b)
    bmin = np.asarray(box_min, float).reshape(-1, 3)
    bmax = np.asarray(box_max, float).reshape(-1, 3)
    out = np.full(len(a), np.inf)
    if len(bmin) == 0 or len(a) == 0:
        return out
    u_near, u_far = slab_enter(a[:, None, :], b[:, None, :], bmin[None], bmax[None])
    u = np.where(u_near < u_far, u_near, np.inf)
    return u.min(axis=1)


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

    def __init__(self, box_min, box_max, meshes: Sequence = (), broadphase: str = "grid"):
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
        # Broad phase for the static boxes (umbra.engine.broadphase): "grid" buckets them in a
        # uniform floor grid, "none" tests every box (the old brute force); same answers.
        if broadphase not in ("grid", "none"):
            raise ValueError(f"broadphase must be 'grid' or 'none', got {broadphase!r}")
        self.broadphase = broadphase
        self._grid = None
        if broadphase == "grid" and len(bmin):
            from umbra.engine.broadphase import BoxGrid

            self._grid = BoxGrid(bmin, bmax)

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

    def only_boxes(self, keep) -> "Occluders":
        """The same occluders with only the boxes where ``keep`` (B,) is True (the
        meshes all kept, not merged again)."""
        keep = np.asarray(keep, bool)
        out = Occluders(self.box_min[keep], self.box_max[keep], broadphase=self.broadphase)
        if self._mesh is not None:
            out._mesh, out._ray = self._mesh, self._ray
            out._mesh_lo, out._mesh_hi = self._mesh_lo, self._mesh_hi
        return out

    def segment_visible(self, a, b, extra_min=None, extra_max=None, extra_skip=None) -> np.ndarray:
        """Whether each open segment a -> b is free of boxes and triangles.

        Parameters
        ----------
        a : array_like, shape (N, 3)
            Segment starts (e.g. the points to light).
        b : array_like, shape (N, 3) or (3,)
            Segment ends (e.g. one light position for all).
        extra_min, extra_max : array_like, shape (E, 3), optional
            Extra boxes for this call only (dynamic bodies), tested exactly like the
            static ones. Both or neither.
        extra_skip : int or array_like of int, shape (N,), optional
            Per segment, the index of one extra box it ignores (-1: none): a guard's
            own body for its own eye or lamp.

        Returns
        -------
        ndarray of float64, shape (N,)
            1.0 where the segment meets no box interior and no triangle, 0.0 where
            it does. Box tests are exact at both ends (no tolerance); a segment that
            only touches a box face or edge is visible. Triangle hits within
            ``MESH_END_EPS`` of the segment length from either end are ignored.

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
        box_sets = [(self.box_min, self.box_max, None)] if self.n_boxes and self._grid is None else []
        if self._grid is not None:
            blocked |= self._grid.blocked(a, b)
        if extra_min is not None or extra_max is not None:
            emin, emax = _extra_boxes(extra_min, extra_max)
            skip = None
            if extra_skip is not None:
                skip = np.broadcast_to(np.asarray(extra_skip, dtype=np.int64), (len(a),))
            if len(emin):
                box_sets.append((emin, emax, skip))
        for bmin, bmax, skip in box_sets:
            for s in range(0, len(a), _CHUNK):
                sl = slice(s, s + _CHUNK)
                blocked[sl] |= boxes_block(a[sl], b[sl], bmin, bmax,
                                           None if skip is None else skip[sl])
        if self._ray is not None:
            todo = np.nonzero(~blocked)[0]
            if len(todo):
                blocked[todo] = self.mesh_blocks(a[todo], b[todo])
        return np.where(blocked, 0.0, 1.0)

    @property
    def mesh(self):
        """The merged occluding mesh (a trimesh), or None when there is none."""
        return self._mesh

    @property
    def has_mesh(self) -> bool:
        """Whether any triangles occlude (then :meth:`mesh_blocks` has work to do)."""
        return self._ray is not None

    def mesh_blocks(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(N,) whether the mesh meets each open segment a -> b (N, 3); boxes are not
        tested. Needs :attr:`has_mesh`."""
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
            inner = (t > MESH_END_EPS * L) & (t < (1.0 - MESH_END_EPS) * L)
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


_EMPTY = None


def _empty() -> "Occluders":
    global _EMPTY
    if _EMPTY is None:
        _EMPTY = Occluders(np.zeros((0, 3)), np.zeros((0, 3)))
    return _EMPTY


def lit_exposure(occluders: Occluders | None, lights: Sequence[Spotlight], points,
                 extra_min=None, extra_max=None, skip_extra=None) -> np.ndarray:
    """Occluded irradiance: sum over lights of ``exposure * visibility``.

    Parameters
    ----------
    occluders : Occluders or None
    lights : sequence of Spotlight
    points : array_like, shape (N, 3)
    extra_min, extra_max : array_like, shape (E, 3), optional
        Dynamic boxes (bodies) that block every light for this call, on top of the
        static occluders.
    skip_extra : sequence of int, length len(lights), optional
        For each light, the index of one extra box it ignores (-1: none), e.g. the
        body of the guard carrying it.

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
    emin = emax = None
    if extra_min is not None or extra_max is not None:
        emin, emax = _extra_boxes(extra_min, extra_max)
        if occluders is None:
            occluders = _empty()
    if skip_extra is not None and len(skip_extra) != len(lights):
        raise ValueError(f"skip_extra has {len(skip_extra)} entries for {len(lights)} lights")
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    for k, light in enumerate(lights):
        gap = np.maximum(np.maximum(lo - light.position, light.position - hi), 0.0)
        if float(np.sqrt(gap @ gap)) >= light.range:  # distance falloff is 0 at range
            continue
        e = exposure(light, pts)
        lit = np.nonzero(e > 0)[0]
        if len(lit) == 0:
            continue
        if occluders is not None:
            sk = None if skip_extra is None else int(skip_extra[k])
            e[lit] *= occluders.segment_visible(pts[lit], light.position, emin, emax, sk)
        total += e
    return total

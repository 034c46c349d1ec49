"""The floor outline of a mesh: its convex hull on the floor over a band of heights.

A walker meets the part of a mesh between the floor and the blocking height, so the
outline is taken of that part only: every triangle is cut to the band
``low <= y <= high`` (its vertices inside the band and the points where its edges cross
``y = low`` and ``y = high``) and the convex hull of those points, projected on the floor
(x, z), is the outline. A slab turned 45 degrees gets its own diamond, not the square of
its bounds; a table's top above the band does not widen the outline of its legs (their
hull does: the outline is convex, so the gap between the legs counts as blocked).

:func:`band_outline` returns None when nothing of the mesh lies in the band (it is all
above or below it). An outline with no floor area (a vertical quad seen edge on, a
pole) is widened to :data:`MIN_THICKNESS` so that it still has an inside for collision.
"""

from __future__ import annotations

import numpy as np

MIN_THICKNESS = 1e-3
"""Width (m) given to an outline with no floor area (a mesh seen edge on from above)."""


def band_points(vertices, faces, low: float, high: float) -> np.ndarray:
    """Floor points (N, 2) of the mesh's surface between heights ``low`` and ``high``.

    The vertices with ``low <= y <= high`` and, for every triangle edge that crosses
    ``y = low`` or ``y = high``, the crossing point: the hull of these is the hull of
    the surface cut to the band.
    """
    v = np.asarray(vertices, float).reshape(-1, 3)
    f = np.asarray(faces, np.int64).reshape(-1, 3)
    y = v[:, 1]
    pts = [v[(y >= low) & (y <= high)][:, [0, 2]]]
    if len(f):
        a = f.reshape(-1)
        b = f[:, [1, 2, 0]].reshape(-1)
        a, b = v[a], v[b]
        for h in (low, high):
            cross = (a[:, 1] - h) * (b[:, 1] - h) < 0      # strictly on both sides
            pa, pb = a[cross], b[cross]
            t = (h - pa[:, 1]) / (pb[:, 1] - pa[:, 1])
            q = pa + t[:, None] * (pb - pa)
            pts.append(q[:, [0, 2]])
    return np.vstack(pts)


def convex_outline(points) -> np.ndarray | None:
    """Counter-clockwise convex hull (K, 2), K >= 3, of floor points (N, 2).

    Collinear or coincident points (no floor area) give a thin rectangle
    :data:`MIN_THICKNESS` wide around the segment (a square around the point); no
    points give None.
    """
    from scipy.spatial import ConvexHull, QhullError

    pts = np.unique(np.asarray(points, float).reshape(-1, 2), axis=0)
    if len(pts) == 0:
        return None
    if len(pts) >= 3:
        try:
            hull = ConvexHull(pts)
        except QhullError:   # all on one line
            hull = None
        if hull is not None and hull.volume > 0.0:
            return pts[hull.vertices]   # scipy's 2-D hulls are counter-clockwise
    return _sliver(pts)


def _sliver(pts: np.ndarray) -> np.ndarray:
    """A thin counter-clockwise rectangle around collinear points (N, 2)."""
    w = 0.5 * MIN_THICKNESS
    c = pts.mean(axis=0)
    span = pts - c
    k = int(np.argmax(np.hypot(span[:, 0], span[:, 1])))
    d = float(np.hypot(*span[k]))
    u = span[k] / d if d > 0 else np.array([1.0, 0.0])
    t = span @ u
    a, b = c + t.min() * u - w * u, c + t.max() * u + w * u
    n = np.array([-u[1], u[0]])                # left of u: counter-clockwise order
    return np.array([a - w * n, b - w * n, b + w * n, a + w * n])


def band_outline(vertices, faces, low: float, high: float) -> np.ndarray | None:
    """The counter-clockwise floor outline (K, 2) of a mesh between two heights, or
    None when no part of it lies in the band (:func:`band_points`, :func:`convex_outline`)."""
    return convex_outline(band_points(vertices, faces, low, high))

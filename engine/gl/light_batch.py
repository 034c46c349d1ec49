"""The visible spotlights as one uniform buffer, for the one-pass lighting in the resolve.

With ``RenderSettings.lighting == "one_pass"`` the resolve shades every pixel with up to
:data:`LIGHT_SLOTS` spotlights in one full-screen pass that reads the G-buffer once
(``shaders/resolve.frag`` with ``LIGHTS_INLINE``), instead of drawing each light's cone
volume into the ``direct`` target and reading that back. The lights travel in one std140
uniform block (:func:`pack_lights`). Each light's lit volume covers a screen rectangle
(:func:`screen_rect`); the screen's :data:`TILE`-pixel tiles are grouped by the set of
lights whose rectangles reach them (:func:`tile_groups`), and each group is one draw of
its tiles by a program compiled for exactly that many lights, with those lights' block:
a pixel pays only for the lights that can reach its tile, every pixel is drawn once,
and no shader branches on the light count (llvmpipe would run both sides). Lights beyond the slots (a crowded level) are still
drawn by the spotlight pass, into ``direct``, which the resolve then adds.
"""

from __future__ import annotations

import numpy as np

from umbra.engine.frame import cross3

LIGHT_SLOTS = 8      # lights per batch: 8 shadow samplers + 5 G-buffer/effects inputs <= 16 units
TILE = 32            # pixels: the one-pass lighting groups screen tiles by the lights reaching them
FIELDS = ("pos", "axis", "color", "rect", "misc")   # the vec4 arrays of the block, in order
BLOCK_BYTES = LIGHT_SLOTS * (16 * len(FIELDS) + 64)  # + one mat4 per light


def spot_bounding_sphere(light) -> tuple[np.ndarray, float]:
    """Smallest sphere around a spotlight's lit volume (cone of half-angle a cut by ball R).

    For a <= 45 degrees the sphere through the apex and the rim circle, centre R / (2 cos a)
    along the axis; wider cones are bounded by the rim circle's own sphere.

    Parameters
    ----------
    light : Spotlight
        Supplies position, direction (normalised here), outer angle and range.

    Returns
    -------
    centre : ndarray, shape (3,)
        World position, metres.
    radius : float
        Metres.
    """
    p = np.asarray(light.position, float)
    axis = np.asarray(light.direction, float)
    axis = axis / np.linalg.norm(axis)
    a, r = float(light.outer_angle), float(light.range)
    if a <= np.pi / 4:
        c = r / (2.0 * np.cos(a))
        return p + axis * c, c
    return p + axis * (r * np.cos(a)), r * np.sin(a)


def cone_hull_view(light, view_matrix: np.ndarray, sides: int = 12) -> np.ndarray:
    """View-space points whose convex hull holds a spotlight's lit volume.

    The apex and a ``sides``-gon around the base of the cone of height ``range`` and
    radius ``range tan(outer)`` (the deferred pass's bounding cone), its corners pushed
    out by ``1 / cos(pi / sides)`` so the polygon contains the circle. For outer angles
    up to 45 degrees (the game's lamps) that cone contains the lit volume (the cone cut
    by the range ball); wider ones return the bounding sphere's box corners.
    """
    a, r = float(light.outer_angle), float(light.range)
    v = np.asarray(view_matrix, float)
    if a > np.pi / 4:
        c, rad = spot_bounding_sphere(light)
        pts = c + rad * np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
    else:
        p = np.asarray(light.position, float)
        axis = np.asarray(light.direction, float)
        axis = axis / np.linalg.norm(axis)
        h = np.array([0.0, 1.0, 0.0]) if abs(axis[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
        u = cross3(h, axis)
        u /= np.linalg.norm(u)
        w = cross3(axis, u)
        t = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
        rad = r * np.tan(a) / np.cos(np.pi / sides)
        rim = p + axis * r + rad * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * w)
        pts = np.vstack([p, rim])
    return pts @ v[:3, :3].T + v[:3, 3]


def hull_rect(points_view: np.ndarray, proj: np.ndarray, size, near: float) -> np.ndarray:
    """Pixel rectangle (x0, y0, x1, y1) holding the image of view-space ``points``' hull:
    their projections' bounds, clamped to the view; the whole view when a point is not
    in front of the near plane."""
    w, h = size
    full = np.array([0.0, 0.0, float(w), float(h)], np.float32)
    pts = np.asarray(points_view, float)
    if np.any(pts[:, 2] > -near):
        return full
    clip = np.c_[pts, np.ones(len(pts))] @ np.asarray(proj, float).T
    ndc = clip[:, :2] / clip[:, 3:4]
    lo = (ndc.min(axis=0) * 0.5 + 0.5) * (w, h)
    hi = (ndc.max(axis=0) * 0.5 + 0.5) * (w, h)
    rect = np.array([np.floor(lo[0]), np.floor(lo[1]), np.ceil(hi[0]), np.ceil(hi[1])])
    return np.clip(rect, 0.0, [w, h, w, h]).astype(np.float32)


def screen_rect(centre_view: np.ndarray, radius: float, proj: np.ndarray, size, near: float) -> np.ndarray:
    """Pixel rectangle (x0, y0, x1, y1) that holds a view-space sphere's image.

    Parameters
    ----------
    centre_view : ndarray, shape (3,)
        The sphere's centre in view space (the camera looks down -z).
    radius : float
    proj : ndarray, shape (4, 4)
        The camera's projection.
    size : (int, int)
        The view in pixels.
    near : float
        The near plane's distance.

    Returns
    -------
    ndarray, shape (4,), float32
        Conservative: the bounds of the projected corners of the sphere's view-space
        box, clamped to the view (gl_FragCoord units: pixel centres at +0.5); the whole
        view when the box reaches the near plane.
    """
    w, h = size
    c = np.asarray(centre_view, float)
    full = np.array([0.0, 0.0, float(w), float(h)], np.float32)
    if c[2] + radius > -near:
        return full
    corners = c + radius * np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
    clip = np.c_[corners, np.ones(8)] @ np.asarray(proj, float).T
    ndc = clip[:, :2] / clip[:, 3:4]
    lo = (ndc.min(axis=0) * 0.5 + 0.5) * (w, h)
    hi = (ndc.max(axis=0) * 0.5 + 0.5) * (w, h)
    rect = np.array([np.floor(lo[0]), np.floor(lo[1]), np.ceil(hi[0]), np.ceil(hi[1])])
    return np.clip(rect, 0.0, [w, h, w, h]).astype(np.float32)


def tile_groups(rects: np.ndarray, size) -> list[tuple[tuple[int, ...], np.ndarray]]:
    """Screen tiles grouped by the lights whose rectangles reach them.

    Parameters
    ----------
    rects : ndarray, shape (L, 4)
        Each light's (x0, y0, x1, y1) from :func:`screen_rect` (L <= :data:`LIGHT_SLOTS`).
    size : (int, int)
        The view in pixels.

    Returns
    -------
    list of (lights, vertices)
        One entry per distinct set of lights, every tile of the view in exactly one:
        the indices of the lights (ascending) and float32 (6 K, 2) triangle corners in
        pixels (origin bottom left) of its K tiles, clipped to the view.
    """
    w, h = (int(v) for v in size)
    nx, ny = -(-w // TILE), -(-h // TILE)
    x0 = np.arange(nx) * TILE
    y0 = np.arange(ny) * TILE
    mask = np.zeros((ny, nx), np.int64)
    for i, (a, b, c, d) in enumerate(np.asarray(rects, float).reshape(-1, 4)):
        cx = (x0 < c) & (x0 + TILE > a)
        cy = (y0 < d) & (y0 + TILE > b)
        mask |= (cy[:, None] & cx[None, :]).astype(np.int64) << i
    out = []
    corners = np.array([[0, 0], [1, 0], [0, 1], [0, 1], [1, 0], [1, 1]], np.float32) * TILE
    for m in np.unique(mask):
        ty, tx = np.nonzero(mask == m)
        base = np.stack([tx * TILE, ty * TILE], axis=1).astype(np.float32)
        verts = np.minimum((base[:, None, :] + corners[None]).reshape(-1, 2), np.float32([w, h]))
        out.append((tuple(int(i) for i in range(LIGHT_SLOTS) if (int(m) >> i) & 1), verts))
    return out


def texel_angle(lv, default_size: int) -> float:
    """Shadow-map texel size at distance 1 from light ``lv``'s apex (as the spotlight pass)."""
    fov = 2.0 * np.arctan(1.0 / lv.proj[1, 1])
    return float(2.0 * np.tan(fov / 2.0) / (lv.shadow_size or default_size))


def light_rows(view, lights, default_size: int) -> tuple[np.ndarray, np.ndarray]:
    """Each light's fields of the ``Lights`` block (resolve.frag), once per frame.

    Parameters
    ----------
    view : ViewInfo
        The frame's camera (matrices, size, near plane).
    lights : sequence of LightView
        At most :data:`LIGHT_SLOTS`.
    default_size : int
        ``settings.shadow_size``: the map side of a light without its own.

    Returns
    -------
    vec : ndarray, shape (5, L, 4), float32
        Per light: view-space apex and range; axis and cos of the outer angle; colour
        and cos of the inner angle; screen rectangle (:func:`hull_rect` of
        :func:`cone_hull_view`); intensity,
        shadow texel angle, 0, 0.
    mats : ndarray, shape (L, 4, 4), float32
        View space -> the light's shadow clip space (its shadow camera's view_proj times
        the inverse view), transposed (column-major bytes).
    """
    if len(lights) > LIGHT_SLOTS:
        raise ValueError(f"at most {LIGHT_SLOTS} lights per batch, got {len(lights)}")
    vec = np.zeros((len(FIELDS), len(lights), 4), np.float32)
    mats = np.zeros((len(lights), 4, 4), np.float32)
    v = np.asarray(view.view, float)
    inv_view = np.asarray(view.inv_view, float)
    for i, lv in enumerate(lights):
        light = lv.light
        vec[0, i] = (*lv.position_view, float(light.range))
        vec[1, i] = (*lv.axis_view, float(np.cos(light.outer_angle)))
        vec[2, i] = (*np.asarray(light.color, float), float(np.cos(light.inner_angle)))
        vec[3, i] = hull_rect(cone_hull_view(light, v), view.proj, view.size, view.near)
        vec[4, i] = (float(light.intensity), texel_angle(lv, default_size), 0.0, 0.0)
        mats[i] = (np.asarray(lv.view_proj, float) @ inv_view).T
    return vec, mats


def pack_block(vec: np.ndarray, mats: np.ndarray, which, stride: int = BLOCK_BYTES) -> bytes:
    """std140 bytes of the ``Lights`` block holding lights ``which`` (indices into the
    rows of :func:`light_rows`) in its first slots, zero-padded to ``stride`` bytes."""
    idx = list(which)
    v = np.zeros((len(FIELDS), LIGHT_SLOTS, 4), np.float32)
    m = np.zeros((LIGHT_SLOTS, 4, 4), np.float32)
    v[:, :len(idx)] = vec[:, idx]
    m[:len(idx)] = mats[idx]
    raw = v.tobytes() + m.tobytes()
    return raw + bytes(stride - len(raw))

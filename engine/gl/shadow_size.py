"""How many shadow-map texels a moving light needs: about what its lit volume covers on screen.

A static lamp's map is drawn once and cached (``engine/gl/passes/shadow.py``), so it
keeps ``RenderSettings.shadow_size``. A light that moves (a guard's hand lamp) is
re-drawn every frame, and on a software rasteriser a 1024^2 depth map costs more than
a small view itself. Its shadow is seen through the screen, so a map whose side is
about the lit volume's diameter on screen gives about one texel per pixel; more texels
only cost time. :func:`fitted_shadow_size` rounds that diameter up to a power of two
(so small camera moves do not change the size and re-render the map), between
:data:`MIN_SHADOW_SIZE` and the preset's ``shadow_size``.
"""

from __future__ import annotations

import math

import numpy as np

MIN_SHADOW_SIZE = 128     # texels: below this the beams' shadows visibly step
MOVING_FRAMES = 30        # a light that moved within this many frames counts as moving


def screen_diameter(centre, radius: float, eye, fov_y: float, height: int) -> float:
    """Pixels across a sphere's image (the whole sphere, on or off screen).

    Parameters
    ----------
    centre : array_like, shape (3,)
        World position of the sphere's centre.
    radius : float
        Metres.
    eye : array_like, shape (3,)
        The camera's position.
    fov_y : float
        The camera's vertical field of view, radians.
    height : int
        The view's height in pixels.

    Returns
    -------
    float
        ``2 f R / sqrt(d^2 - R^2)`` with f the focal length in pixels and d the distance
        to the centre (the tangent of the sphere's angular radius); ``inf`` when the eye
        is inside the sphere.
    """
    d2 = float(np.sum((np.asarray(centre, float) - np.asarray(eye, float)) ** 2))
    r2 = float(radius) ** 2
    if d2 <= r2:
        return math.inf
    focal = 0.5 * float(height) / math.tan(0.5 * float(fov_y))
    return 2.0 * focal * float(radius) / math.sqrt(d2 - r2)


def fitted_shadow_size(diameter_px: float, fit: float, max_size: int) -> int:
    """Power-of-two map side for a light ``diameter_px`` across on screen.

    Parameters
    ----------
    diameter_px : float
        From :func:`screen_diameter` (``inf``: the camera is in the light).
    fit : float
        Texels per screen pixel across the lit volume (``RenderSettings.shadow_fit``).
    max_size : int
        The preset's ``shadow_size`` (also the answer for an infinite diameter).

    Returns
    -------
    int
        ``2^ceil(log2(fit * diameter))`` clamped to ``[MIN_SHADOW_SIZE, max_size]``
        (``max_size`` if that is smaller than the minimum).
    """
    want = float(fit) * float(diameter_px)
    if not math.isfinite(want) or want >= max_size:
        return int(max_size)
    side = 1 << max(0, math.ceil(math.log2(max(want, 1.0))))
    return int(min(max_size, max(MIN_SHADOW_SIZE, side)))

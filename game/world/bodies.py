"""Bodies as boxes: the guards' (and the player's) axis-aligned body boxes.

One definition for the renderer and the game: :mod:`umbra.game.view.scene` draws exactly
these boxes (so they cast the shadows seen on screen) and :mod:`umbra.game.world.detection`
passes the guards' boxes to :mod:`umbra.engine.occlusion` as dynamic occluders (so the same
bodies block lamp light and guard sight there). No GL here.
"""

from __future__ import annotations

import numpy as np

GUARD_SIZE = (0.55, 1.8, 0.55)
"""A guard's body box (x, y, z extents), metres, centred on its floor position."""


def body_boxes(pos_xz, size) -> tuple[np.ndarray, np.ndarray]:
    """Body boxes standing on the floor at floor positions ``pos_xz`` (N, 2).

    Parameters
    ----------
    pos_xz : array_like, shape (N, 2)
        Floor positions (x, z), metres.
    size : sequence of 3 floats
        Box extents (x, y, z), metres; the box spans y = 0 .. size[1].

    Returns
    -------
    box_min, box_max : ndarray, shape (N, 3)
    """
    p = np.asarray(pos_xz, float).reshape(-1, 2)
    half = np.array([size[0] / 2, 0.0, size[2] / 2])
    base = np.column_stack([p[:, 0], np.zeros(len(p)), p[:, 1]])
    return base - half, base + half + np.array([0.0, size[1], 0.0])


def guard_bodies(guard_pos) -> tuple[np.ndarray, np.ndarray]:
    """The guards' body boxes (G, 3) min / max at floor positions ``guard_pos`` (G, 2)."""
    return body_boxes(guard_pos, GUARD_SIZE)

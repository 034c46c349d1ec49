"""The frame description: everything the renderer needs to draw one frame.

Built by the game layer from its state (``umbra.game.view.scene``); read by ``umbra.engine.gl``, which
never changes game state. Pure data, no GL.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from umbra.engine.cone import Spotlight


def cross3(a, b) -> np.ndarray:
    """The cross product of two 3-vectors, in numpy's own float operations and order
    (the same bits as ``np.cross``, which costs ~20 us a call on 3-vectors: the renderer
    builds a few cameras per light per frame)."""
    a0, a1, a2 = (float(v) for v in a)
    b0, b1, b2 = (float(v) for v in b)
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


@dataclass(frozen=True)
class Camera:
    """A perspective camera looking from ``eye`` at ``target`` (world metres, y up)."""

    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov_y: float = 60.0   # degrees, vertical
    near: float = 0.05
    far: float = 200.0

    def view_matrix(self) -> np.ndarray:
        """World-to-view 4x4 matrix (column vectors: x_view = V @ x_world)."""
        eye = np.asarray(self.eye, float)
        f = np.asarray(self.target, float) - eye
        n = np.linalg.norm(f)
        f = f / n if n > 0 else np.array([0.0, 0.0, -1.0])
        up = np.asarray(self.up, float)
        s = cross3(f, up)
        if np.linalg.norm(s) < 1e-9:  # looking straight along up: pick another up
            s = cross3(f, np.array([0.0, 0.0, -1.0]))
        s /= np.linalg.norm(s)
        u = cross3(s, f)
        m = np.eye(4)
        m[0, :3], m[1, :3], m[2, :3] = s, u, -f
        m[:3, 3] = -m[:3, :3] @ eye
        return m

    def projection_matrix(self, aspect: float) -> np.ndarray:
        """OpenGL perspective projection (column vectors)."""
        t = 1.0 / np.tan(np.radians(self.fov_y) / 2)
        n, f = self.near, self.far
        m = np.zeros((4, 4))
        m[0, 0] = t / aspect
        m[1, 1] = t
        m[2, 2] = (f + n) / (n - f)
        m[2, 3] = 2 * f * n / (n - f)
        m[3, 2] = -1.0
        return m


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangle mesh in world coordinates. ``key`` identifies it for GPU caching."""

    key: str
    vertices: np.ndarray  # (V, 3) float
    faces: np.ndarray     # (F, 3) int
    color: tuple[float, float, float] = (0.7, 0.7, 0.7)


@dataclass(frozen=True, eq=False)
class FrameDescription:
    """One frame to draw.

    Attributes
    ----------
    camera : Camera
    box_min, box_max : (B, 3) arrays
        Axis-aligned boxes: static level geometry and dynamic bodies (guards, player)
        alike; the renderer draws them instanced.
    box_color : (B, 3) array
    meshes : tuple of Mesh
        Static triangle meshes (cached on the GPU by ``key``).
    spotlights : tuple of Spotlight
        Every light of the frame; the renderer culls the ones that cannot reach the view.
    ambient : float
        Ambient light level, multiplied by AO in the resolve.
    floor_min, floor_max : (2,) arrays
        The floor rectangle (x, z) at y = 0.
    floor_color : (3,) array
    time : float
        Seconds of game time (drives the volumetric noise).
    cut : bool
        True when this frame does not continue the previous one (a level (re)load, a
        restart, a teleport): the renderer drops its temporal history. Large camera
        jumps are detected without it.
    camera_hidden : (B,) bool array or None
        Boxes left out of the camera's view (the G-buffer) but kept everywhere else:
        they still cast shadows and block beams (a roof the player walks under, cut
        away so the camera sees the player). None: every box is drawn.
    """

    camera: Camera
    box_min: np.ndarray
    box_max: np.ndarray
    box_color: np.ndarray
    spotlights: tuple[Spotlight, ...] = ()
    meshes: tuple[Mesh, ...] = ()
    ambient: float = 0.1
    floor_min: np.ndarray = field(default_factory=lambda: np.array([-10.0, -10.0]))
    floor_max: np.ndarray = field(default_factory=lambda: np.array([10.0, 10.0]))
    floor_color: np.ndarray = field(default_factory=lambda: np.array([0.5, 0.5, 0.5]))
    time: float = 0.0
    cut: bool = False
    camera_hidden: np.ndarray | None = None

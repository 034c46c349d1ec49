"""The player: inputs, stances, movement with collision, and the body's sample points.

Collision treats the player as a disc of radius ``tuning.player_radius`` on the floor,
every blocking box as its axis-aligned floor rectangle and every blocking mesh as its
convex floor polygon (:mod:`umbra.game.world.mesh_walls`): the same footprints the walk
grid uses (:func:`umbra.game.level.walkgrid.level_footprints`). A move
is cut into substeps of at most half the radius; since the disc starts each substep
clear of every footprint, its centre can never enter one, so the push-out always goes
back the way it came and nothing is tunnelled through at any speed. The number of
substeps is capped (:data:`MAX_SUBSTEPS`): a move longer than that many half radii is
shortened to it (the disc travels less far that step) rather than taken in longer
substeps, so an absurd speed or a tiny radius costs bounded time and still never
tunnels. Levels cannot reach the cap (the loader bounds speeds and the radius).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from umbra.game.world.mesh_walls import NO_MESH_WALLS, MeshWalls, deepest_mesh

STANCE_WALK, STANCE_SNEAK, STANCE_SPRINT = 0, 1, 2
STANCE_NAMES = ("walk", "sneak", "sprint")

MAX_SUBSTEPS = 64
"""Most collision substeps per :func:`move` (each at most half the radius). Loader bounds
(speed <= 20 m/s, radius >= 0.05 m) need at most 14 at 60 Hz."""


INPUT_COLUMNS = 5
"""Columns of an input row: ``[move_x, move_z, sprint, sneak, use]``. Rows of 4 (saved
before the use column) are read with use = 0 (:func:`input_rows`)."""


@dataclass(frozen=True)
class Inputs:
    """One step's player input.

    Attributes
    ----------
    move_x, move_z : float
        Desired walking direction in world floor axes, each in [-1, 1]; the vector is
        clipped to the unit disc (diagonals are not faster). The window turns keys into
        world axes relative to its camera.
    sprint, sneak : bool
        Stance requests; sneak wins when both are held.
    use : bool
        The use key (works the lamp switch in reach once per press:
        :mod:`umbra.game.world.lamps`).
    """

    move_x: float = 0.0
    move_z: float = 0.0
    sprint: bool = False
    sneak: bool = False
    use: bool = False

    @classmethod
    def from_array(cls, a) -> "Inputs":
        """From ``[move_x, move_z, sprint, sneak, use]`` (the array form used by
        rollouts; a row of 4 has use = 0)."""
        a = np.asarray(a, float).ravel()
        return cls(float(a[0]), float(a[1]), bool(a[2] > 0.5), bool(a[3] > 0.5),
                   bool(len(a) > 4 and a[4] > 0.5))

    def to_array(self) -> np.ndarray:
        return np.array([self.move_x, self.move_z, float(self.sprint), float(self.sneak),
                         float(self.use)])

    @property
    def stance(self) -> int:
        if self.sneak:
            return STANCE_SNEAK
        return STANCE_SPRINT if self.sprint else STANCE_WALK


def input_rows(rows) -> np.ndarray:
    """(T, 5) float rows from (T, 4) or (T, 5) ones (a missing use column is 0)."""
    a = np.asarray(rows, float)
    if a.ndim == 2 and a.shape[1] == INPUT_COLUMNS - 1:
        a = np.concatenate([a, np.zeros((len(a), 1))], axis=1)
    return a


IDLE = Inputs()


def desired_velocity(inputs: Inputs, tuning) -> np.ndarray:
    """Floor velocity (2,) the inputs ask for, at the stance's speed."""
    m = np.clip(np.array([inputs.move_x, inputs.move_z], float), -1.0, 1.0)
    n = float(np.hypot(*m))
    if n > 1.0:
        m /= n
    speed = (tuning.walk_speed, tuning.sneak_speed, tuning.sprint_speed)[inputs.stance]
    return m * speed


def colliders(level) -> tuple[np.ndarray, np.ndarray, MeshWalls]:
    """What the player's disc collides with: the blocking boxes' floor rectangles (R, 2)
    min / max, and the blocking meshes' floor polygons.

    They are the walk grid's own footprints (:func:`umbra.game.level.walkgrid.level_footprints`:
    boxes by their rectangles, meshes by their convex hull over the blocking band, the
    very polygon arrays), so nothing the walk grid calls free is ever pushed by collision.
    """
    from umbra.game.level.walkgrid import level_footprints

    fps = level_footprints(level)
    boxes = [f for f in fps if f.kind == "box"]
    mins = [f.bounds[0] for f in boxes]
    maxs = [f.bounds[1] for f in boxes]
    return (np.array(mins, float).reshape(-1, 2), np.array(maxs, float).reshape(-1, 2),
            MeshWalls.of([f.polygon for f in fps if f.kind == "mesh"]))


def push_out(pos: np.ndarray, radius: float, rmin: np.ndarray, rmax: np.ndarray,
             iterations: int = 4, meshes: MeshWalls = NO_MESH_WALLS) -> np.ndarray:
    """Move a disc centre (2,) out of every rectangle and mesh polygon it overlaps
    (deepest first; rectangles before polygons on a tie).

    Only the deepest overlap is resolved per iteration: where two boxes meet in one flat
    wall both report the same push, and adding them would shove the disc off the wall.
    Polygons follow :func:`umbra.game.world.mesh_walls.deepest_mesh`.
    """
    p = np.array(pos, float)
    if len(rmin) == 0 and len(meshes) == 0:
        return p
    for _ in range(iterations):
        k, best = -1, -np.inf
        if len(rmin):
            closest = np.clip(p, rmin, rmax)                 # (B, 2)
            delta = p - closest
            dist = np.hypot(delta[:, 0], delta[:, 1])
            depth = np.where(dist > 0, radius - dist, np.inf)  # centre inside: deepest
            k = int(np.argmax(depth))
            best = depth[k]
        mesh_depth, push = deepest_mesh(p, radius, meshes)
        if mesh_depth > best:
            if not mesh_depth > 1e-12:
                break
            p += push
            continue
        if best <= 1e-12:
            break
        if dist[k] > 0:
            p += delta[k] / dist[k] * depth[k]
        else:  # centre inside the rectangle (spawned there): leave by the nearest side
            gaps = np.array([p[0] - rmin[k, 0], rmax[k, 0] - p[0], p[1] - rmin[k, 1], rmax[k, 1] - p[1]])
            side = int(np.argmin(gaps))
            axis, sign = side // 2, (-1.0, 1.0)[side % 2]
            p[axis] += sign * (gaps[side] + radius)
    return p


def move(pos, velocity, dt: float, radius: float, rmin, rmax, world_min, world_max,
         meshes: MeshWalls = NO_MESH_WALLS):
    """Move a disc by ``velocity * dt`` with sliding collision.

    The displacement is split into sub-steps of at most half the radius; each is clipped
    to the world rectangle shrunk by ``radius`` and then pushed out of the rectangles
    (:func:`push_out`). At most :data:`MAX_SUBSTEPS` sub-steps are taken: a longer
    displacement is shortened to ``MAX_SUBSTEPS * radius / 2`` (same direction).

    Parameters
    ----------
    pos : array_like, shape (2,)
        Centre (x, z), metres.
    velocity : array_like, shape (2,)
        Metres per second.
    dt : float
        Seconds.
    radius : float
        Disc radius, metres (> 0).
    rmin, rmax : ndarray, shape (R, 2)
        Corners of the floor rectangles the disc collides with (:func:`colliders`).
    world_min, world_max : array_like, shape (2,)
        The world's floor rectangle.
    meshes : MeshWalls
        The floor polygons of the meshes the disc collides with (:func:`colliders`).

    Returns
    -------
    pos : (2,) array
        New centre.
    velocity : (2,) array
        The velocity actually achieved (displacement / dt), i.e. with the components
        into walls removed; zeros when ``dt <= 0``.
    """
    p0 = np.asarray(pos, float)
    v = np.asarray(velocity, float)
    lo = np.asarray(world_min, float) + radius
    hi = np.asarray(world_max, float) + (-radius)
    if not radius > 0:
        raise ValueError(f"radius must be > 0, got {radius}")
    dist = float(np.hypot(*v)) * dt
    if not np.isfinite(dist):
        raise ValueError(f"velocity * dt must be finite, got {v} * {dt}")
    sub = 0.5 * radius
    n = max(1, int(np.ceil(dist / sub))) if dist <= MAX_SUBSTEPS * sub else MAX_SUBSTEPS
    step = v * (dt / n)
    if n == MAX_SUBSTEPS and dist > n * sub:   # shorten, never lengthen a substep
        step = step * (n * sub / dist)
    p = p0.copy()
    for _ in range(n):  # n is 1 at walking speeds; more only for absurd speeds
        p = push_out(np.clip(p + step, lo, hi), radius, rmin, rmax, meshes=meshes)
    return p, (p - p0) / dt if dt > 0 else np.zeros(2)


def sample_points(pos, stance: int, tuning) -> np.ndarray:
    """The player's sample points (P, 3) for exposure and sight.

    Standing (walk, sprint): feet, centre (half height) and head (0.1 m below the top).
    Sneaking: feet and a crouched centre only, lower and fewer, so less of the body can
    be caught by a beam. The feet point is on the floor itself (y = 0): the very surface
    point the renderer lights, so the GPU light probe and the game agree on it exactly.

    Parameters
    ----------
    pos : array_like, shape (2,)
        Floor position (x, z), metres.
    stance : int
        ``STANCE_WALK``, ``STANCE_SPRINT`` or ``STANCE_SNEAK``.
    tuning : Tuning
        Supplies ``player_height`` and ``sneak_height`` (metres).

    Returns
    -------
    ndarray, shape (P, 3)
        World points (x, y, z), P = 3 standing (y = 0, h/2, h - 0.1) and P = 2 sneaking
        (y = 0, sneak_height / 2). Index 1 is the body centre.
    """
    x, z = float(pos[0]), float(pos[1])
    if stance == STANCE_SNEAK:
        hs = (0.0, 0.5 * tuning.sneak_height)
    else:
        h = tuning.player_height
        hs = (0.0, 0.5 * h, h - 0.1)
    return np.array([[x, y, z] for y in hs])


def body_height(stance: int, tuning) -> float:
    """Drawn body height for a stance."""
    return tuning.sneak_height if stance == STANCE_SNEAK else tuning.player_height

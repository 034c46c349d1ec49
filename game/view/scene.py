"""Game state -> :class:`umbra.engine.frame.FrameDescription` (what the renderer draws).

The renderer never sees game objects; this module is the only bridge.
"""

from __future__ import annotations

import hashlib
import weakref

import numpy as np

from umbra.engine.cone import Spotlight
from umbra.engine.frame import Camera, FrameDescription, Mesh
from umbra.game.level.model import Level
from umbra.game.view.camera import cutaway
from umbra.game.world.bodies import GUARD_SIZE, body_boxes
from umbra.game.world.lights import level_lights
from umbra.game.world.patrol import Route
from umbra.game.world.switches import lamps_on_of

GUARD_COLOR = (0.55, 0.12, 0.1)
PLAYER_COLOR = (0.15, 0.35, 0.6)
EXIT_COLOR = (0.2, 0.85, 0.35)

FLOOR_MARGIN = 40.0
"""Metres the drawn floor extends beyond the world rectangle on every side."""

EXIT_MARKER_HEIGHT = 0.02
"""Height (m) of the exit's floor marker: a flat box over the exit rectangle."""

EXIT_BEACON_ANGLE = 8.0
"""Half-angle (degrees) of the exit's light column: a spotlight on the exit's centre
pointing straight up, so its volumetric beam shows the way from afar."""

EXIT_BEACON_INTENSITY = 40.0

SWITCH_PLATE_SIZE = (0.36, 0.03, 0.36)
"""Width, height and depth (m) of a switch's floor plate. As flat as the exit marker, so
the shadow it casts on screen is one no sample point of the player is in (detection
does not know the plates)."""

SWITCH_ON_COLOR = (0.95, 0.78, 0.3)
SWITCH_OFF_COLOR = (0.16, 0.18, 0.24)


_MESH_KEYS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def mesh_key(level: Level, mesh) -> str:
    """The GPU cache key of a placed mesh: level path, name and a digest of its content.

    The renderer caches uploaded meshes, their bounds and the shadow maps that see
    them by ``Mesh.key``; the digest (world vertices, faces, colour) changes whenever
    a reload moves, rotates, scales, reshapes or recolours the mesh, so every cache
    derived from the old one misses and the kept renderer draws what a fresh one would.
    """
    got = _MESH_KEYS.get(mesh)
    if got is None:
        h = hashlib.blake2b(digest_size=12)
        for a in (np.ascontiguousarray(mesh.vertices, np.float64),
                  np.ascontiguousarray(mesh.faces, np.int64),
                  np.ascontiguousarray(mesh.color, np.float64)):
            h.update(str(a.shape).encode())
            h.update(a.tobytes())
        got = f"{level.path}:{mesh.name}:{h.hexdigest()}"
        _MESH_KEYS[mesh] = got
    return got


def exit_marker(level: Level) -> tuple[np.ndarray, np.ndarray]:
    """(1, 3) min / max of the exit's floor marker box, inset 5 cm from the zone's edge."""
    lo, hi = np.asarray(level.exit_min, float), np.asarray(level.exit_max, float)
    inset = np.minimum(0.05, (hi - lo) / 4)
    return (np.array([[lo[0] + inset[0], 0.0, lo[1] + inset[1]]]),
            np.array([[hi[0] - inset[0], EXIT_MARKER_HEIGHT, hi[1] - inset[1]]]))


def exit_beacon(level: Level) -> Spotlight:
    """The exit's light column: apex on the marker at the exit's centre, pointing up.

    It is drawn only (not part of :func:`umbra.game.world.lights.level_lights`): its lit
    volume is a narrow upward cone over the exit, so no sample point of a player outside
    the exit can be in it (a test checks this on every shipped level) and detection,
    which ignores it, still agrees with the picture everywhere the game is played.
    """
    c = (np.asarray(level.exit_min, float) + np.asarray(level.exit_max, float)) / 2
    half = (np.asarray(level.exit_max, float) - np.asarray(level.exit_min, float)) / 2
    # Narrow enough that the column stays inside the exit up to the tallest body.
    reach = max(1e-3, float(half.min()) - 0.05)
    angle = float(min(np.radians(EXIT_BEACON_ANGLE), np.arctan2(reach, 2.5)))
    return Spotlight(position=(float(c[0]), EXIT_MARKER_HEIGHT + 1e-3, float(c[1])),
                     direction=(0.0, 1.0, 0.0), outer_angle=angle, inner_angle=0.6 * angle,
                     range=12.0, intensity=EXIT_BEACON_INTENSITY, color=EXIT_COLOR)


def switch_plates(level: Level, lamps_on) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(S, 3) min / max / colour of the switches' floor plates, in ``switch_lamps`` order.

    A plate is :data:`SWITCH_PLATE_SIZE` centred on the switch point, coloured
    :data:`SWITCH_ON_COLOR` while its lamp is lit and :data:`SWITCH_OFF_COLOR` while not."""
    pts = np.asarray(level.switch_points, float).reshape(-1, 2)
    lo, hi = body_boxes(pts, SWITCH_PLATE_SIZE)
    lit = np.asarray(lamps_on, bool)[level.switch_lamps]
    cols = np.where(lit[:, None], np.array(SWITCH_ON_COLOR), np.array(SWITCH_OFF_COLOR))
    return lo, hi, cols


def guard_poses_at(level: Level, time: float) -> tuple[np.ndarray, np.ndarray]:
    """Guards' (G, 2) positions and (G,) headings at ``time`` walking their patrols undisturbed."""
    pos = np.zeros((len(level.guards), 2))
    head = np.zeros(len(level.guards))
    for g, guard in enumerate(level.guards):
        p, h = Route.from_patrol(guard.patrol, guard.mode).pose(guard.speed * time)
        pos[g], head[g] = p, h
    return pos, head


def default_camera(level: Level, side: str = "south") -> Camera:
    """A camera above one edge of the level looking at the centre, framing the whole floor.

    ``side="south"`` (the default, ``umbra render``) stands at the max-z edge looking
    towards -z, so the frame shows the level the way round the top-down map does (x to
    the right, small z at the top). ``"north"`` is the opposite edge (the view the
    benchmarks were measured from, kept so their figures stay reproducible).
    """
    if side not in ("south", "north"):
        raise ValueError(f"side must be 'south' or 'north', got {side!r}")
    lo, hi = np.asarray(level.world_min, float), np.asarray(level.world_max, float)
    centre = (lo + hi) / 2
    extent = float(np.max(hi - lo))
    s = 1.0 if side == "south" else -1.0
    edge = hi[1] if side == "south" else lo[1]
    eye = (centre[0], 0.75 * extent, edge + s * 0.35 * extent)
    return Camera(eye=tuple(eye), target=(centre[0], 0.0, centre[1] - s * 0.05 * extent),
                  fov_y=55.0, far=max(200.0, 4 * extent))


def _hidden_over(level: Level, camera: Camera, pmin, pmax, n_boxes: int):
    """Roof beams and gantries between the camera and the player's body [pmin, pmax]
    (1, 3) are cut out of the view (their shadows stay): the player is seen walking
    under them. The (n_boxes,) mask, or None when nothing is cut."""
    mid = (pmin[0] + pmax[0]) / 2
    points = np.array([[mid[0], pmin[0, 1] + 0.1, mid[2]], mid,
                       [mid[0], pmax[0, 1] - 0.05, mid[2]]])
    cut = cutaway(level.box_min, level.box_max, camera.eye, points)
    if not cut.any():
        return None
    hidden = np.zeros(n_boxes, bool)
    hidden[:len(cut)] = cut
    return hidden


def _frame_boxes(level: Level, guard_pos, player_xz, player_height, show_exit: bool, on):
    """The frame's boxes in order (level, exit marker, guards, player, switch plates) as
    lists of (n, 3) min / max / colour arrays, and the player's box (or None)."""
    mins, maxs = [level.box_min], [level.box_max]
    cols = [np.array([b.color for b in level.boxes]).reshape(-1, 3)]
    if show_exit:
        emin, emax = exit_marker(level)
        mins.append(emin), maxs.append(emax), cols.append(np.array([EXIT_COLOR]))
    if len(level.guards):
        gmin, gmax = body_boxes(np.asarray(guard_pos, float).reshape(-1, 2), GUARD_SIZE)
        mins.append(gmin), maxs.append(gmax), cols.append(np.tile(GUARD_COLOR, (len(gmin), 1)))
    player_box = None
    if player_xz is not None:
        # The body drawn is the body that collides: both come from the level's tuning.
        r = level.tuning.player_radius
        h = level.tuning.player_height if player_height is None else player_height
        player_box = body_boxes(np.asarray(player_xz, float).reshape(1, 2), (2 * r, h, 2 * r))
        mins.append(player_box[0]), maxs.append(player_box[1])
        cols.append(np.array([PLAYER_COLOR]))
    if len(level.switch_lamps):
        smin, smax, scol = switch_plates(level, on)
        mins.append(smin), maxs.append(smax), cols.append(scol)
    return mins, maxs, cols, player_box


def build_frame(level: Level, camera: Camera, time: float,
                guard_pos: np.ndarray | None = None, guard_heading: np.ndarray | None = None,
                guard_yaw: np.ndarray | None = None, player_xz=None,
                player_height: float | None = None, show_exit: bool = True,
                lamps_on: np.ndarray | None = None) -> FrameDescription:
    """Describe one frame of ``level``.

    Guards default to their undisturbed patrol poses at ``time``; ``player_xz`` (2,)
    adds the player's body (omitted when None, e.g. for level previews).

    Parameters
    ----------
    level : Level
    camera : Camera
    time : float
        Seconds since the episode start: sets the default guard poses and sweeps and
        is passed on as ``FrameDescription.time``.
    guard_pos : ndarray, shape (G, 2), optional
        Guards' floor positions (x, z), metres. Used only together with
        ``guard_heading``; if either is None both come from :func:`guard_poses_at`.
    guard_heading : ndarray, shape (G,), optional
        Headings in radians (0 = +x, towards +z as it grows).
    guard_yaw : ndarray, shape (G,), optional
        Sweep offsets of the guards' lights (radians); None follows
        :func:`umbra.game.world.lights.sweep_offset`.
    player_xz : array_like, shape (2,), optional
        The player's floor position; None draws no player.
    player_height : float, optional
        Height of the player's body box, metres (default: ``level.tuning.player_height``;
        the world passes its stance's height).

    show_exit : bool
        Draw the exit: its floor marker (a box after the level's boxes) and its light
        column (:func:`exit_beacon`, after the level's lights).
    lamps_on : ndarray, shape (L,), bool, optional
        Which lamps are lit (default: ``level.lamps_on_at_start``). A lamp that is off
        is not in the frame's lights at all, so it has no lit floor, no beam and no
        shadow map in this very frame, and the renderer's temporal passes reject their
        history where it shone last frame (as for a light that moved).

    Returns
    -------
    FrameDescription
        The level's boxes, the exit marker, then one :data:`GUARD_SIZE` body box per guard, then the
        player's box (``2 * tuning.player_radius`` square), then one plate per lamp switch
        (:func:`switch_plates`); the level's meshes; every lit light
        from :func:`umbra.game.world.lights.level_lights`; ambient, floor rectangle and colour;
        with a player, the overhead boxes that would hide it from ``camera``
        (:func:`umbra.game.view.camera.cutaway`) as ``camera_hidden``.
    """
    if guard_pos is None or guard_heading is None:
        guard_pos, guard_heading = guard_poses_at(level, time)
    on = level.lamps_on_at_start if lamps_on is None else np.asarray(lamps_on, bool)
    mins, maxs, cols, player_box = _frame_boxes(level, guard_pos, player_xz, player_height,
                                                show_exit, on)
    meshes = tuple(Mesh(key=mesh_key(level, m), vertices=m.vertices, faces=m.faces,
                        color=tuple(m.color)) for m in level.meshes)
    box_min, box_max = np.vstack(mins), np.vstack(maxs)
    hidden = None if player_xz is None else _hidden_over(level, camera, *player_box, len(box_min))
    return FrameDescription(
        camera=camera,
        box_min=box_min, box_max=box_max, box_color=np.vstack(cols),
        spotlights=level_lights(level, guard_pos, guard_heading, time, guard_yaw, on)
        + ((exit_beacon(level),) if show_exit else ()),
        meshes=meshes, ambient=level.ambient,
        # The floor runs on past the outer walls, so a camera looking over them sees
        # unlit ground, never the void.
        floor_min=np.asarray(level.world_min, float) - FLOOR_MARGIN,
        floor_max=np.asarray(level.world_max, float) + FLOOR_MARGIN,
        floor_color=np.asarray(level.floor_color, float), time=time, camera_hidden=hidden,
    )


def frame_of(world, camera) -> FrameDescription:
    """What the renderer draws for ``world`` (a :class:`umbra.game.world.World`) seen by ``camera``."""
    return build_frame(world.level, camera, world.time, world.guard_pos, world.guard_heading,
                       world.guard_yaw, world.player_pos, world.player_height,
                       lamps_on=lamps_on_of(world))

"""The play camera: follow the player, frame what is ahead, never look into the void.

The camera sits high behind the player (about 15-20 m of floor in view), looks a little
ahead in the direction of motion, and shifts its look point toward the nearest guard
that is aware of the player so that guard stays in frame (:func:`camera_focus`). Pure
numpy functions (no window, no GL), tested on their own.
"""

from __future__ import annotations

import numpy as np

from umbra.game.world.arena import per_arena

CAMERA_DISTANCE = 7.0      # m behind the player
CAMERA_HEIGHT = 9.0        # m above the floor: ~15-20 m of floor in view
CAMERA_LOOK_HEIGHT = 0.9   # m: the point looked at, above the player's feet
CAMERA_TURN_RATE = np.radians(90.0)   # Z / X
CAMERA_SMOOTHING = 8.0     # 1/s: exponential follow rate of the eye
CAMERA_FOV_Y = 60.0        # degrees
CAMERA_WALL_TOP = 2.5      # m: keep the top of the view below this height at the world's edge
CAMERA_MAX_TILT = 0.5      # extra pitch allowed, as a fraction of the half fov (player stays in view)
CAMERA_MIN_BACK = 1.5      # m: the eye stays at least this far behind the player at the edge
CAMERA_LOOK_AHEAD = 0.8    # s: the look point leads the player by its velocity times this
CAMERA_MAX_AHEAD = 3.0     # m: ... but by no more than this
CAMERA_FOCUS_RANGE = 14.0  # m: an aware guard this close (a guard sees no further by default) pulls the look point
CAMERA_FOCUS_SHARE = 0.5   # of the way from the player to that guard (the midpoint: both in frame)
CAMERA_MAX_FOCUS = 7.0     # m: at most this far
CAMERA_CUTAWAY_ABOVE = 2.0  # m: a box whose bottom is this high (a roof beam, a gantry) is
                            # walked under: the camera looks through it (:func:`cutaway`)


def camera_focus(world) -> tuple[np.ndarray, np.ndarray | None]:
    """Look-ahead (2,) and the floor point (2,) of the nearest aware guard (or None).

    The look-ahead is the player's velocity times :data:`CAMERA_LOOK_AHEAD`, at most
    :data:`CAMERA_MAX_AHEAD` long. A guard is aware when its meter is above zero or it
    is not patrolling; the nearest one within :data:`CAMERA_FOCUS_RANGE` is returned.
    """
    v = np.asarray(world.player_vel, float) * CAMERA_LOOK_AHEAD
    n = float(np.hypot(*v))
    if n > CAMERA_MAX_AHEAD:
        v *= CAMERA_MAX_AHEAD / n
    focus = None
    if len(world.guard_pos):
        aware = (np.asarray(world.guard_meter) > 0) | (np.asarray(world.guard_state) != 0)
        d = np.hypot(*(np.asarray(world.guard_pos, float) - world.player_pos).T)
        d = np.where(aware, d, np.inf)
        g = int(np.argmin(d))
        if d[g] <= CAMERA_FOCUS_RANGE:
            focus = np.asarray(world.guard_pos[g], float).copy()
    return v, focus


def look_point(player_xz, ahead=None, focus=None) -> np.ndarray:
    """Floor point (2,) the camera centres on: the player, led by ``ahead`` and pulled
    :data:`CAMERA_FOCUS_SHARE` of the way toward ``focus`` (at most
    :data:`CAMERA_MAX_FOCUS` m)."""
    p = np.asarray(player_xz, float).copy()
    if ahead is not None:
        p = p + np.asarray(ahead, float)
    if focus is not None:
        d = (np.asarray(focus, float) - np.asarray(player_xz, float)) * CAMERA_FOCUS_SHARE
        n = float(np.hypot(*d))
        if n > CAMERA_MAX_FOCUS:
            d *= CAMERA_MAX_FOCUS / n
        p = p + d
    return p


def clear_look_point(occluders, player_xz, lp, samples: int = 12) -> np.ndarray:
    """``lp`` pulled back toward the player to the last point the player's look height
    sees: a look point inside a wall or behind one (the midpoint to an aware guard in
    the next room) would leave the eye pulled into that wall and the player out of view.

    Parameters
    ----------
    occluders : umbra.engine.occlusion occluders or None
    player_xz, lp : (2,) arrays
        The player's floor point and the wanted look point.
    """
    lp = np.asarray(lp, float)
    if occluders is None:
        return lp
    p = np.asarray(player_xz, float)
    t = np.linspace(0.0, 1.0, samples + 1)[1:]
    pts = p + t[:, None] * (lp - p)
    a = np.broadcast_to(look_target(p), (samples, 3))
    b = np.column_stack([pts[:, 0], np.full(samples, CAMERA_LOOK_HEIGHT), pts[:, 1]])
    vis = np.asarray(occluders.segment_visible(a, b)) > 0
    if vis.all():
        return lp
    first = int(np.argmin(vis))
    return p.copy() if first == 0 else p + 0.9 * t[first - 1] * (lp - p)


# -- camera -----------------------------------------------------------------------------
def desired_eye(player_xz, yaw: float, distance: float = CAMERA_DISTANCE,
                height: float = CAMERA_HEIGHT) -> np.ndarray:
    """Where the camera wants to be: ``distance`` behind the player along ``yaw``, up high."""
    p = np.asarray(player_xz, float)
    return np.array([p[0] - distance * np.cos(yaw), height, p[1] - distance * np.sin(yaw)])


def look_target(player_xz) -> np.ndarray:
    p = np.asarray(player_xz, float)
    return np.array([p[0], CAMERA_LOOK_HEIGHT, p[1]])


def overhead(box_min) -> np.ndarray:
    """(B,) bool: the boxes (min corners (B, 3)) the player walks under."""
    return np.asarray(box_min, float).reshape(-1, 3)[:, 1] >= CAMERA_CUTAWAY_ABOVE


def cutaway(box_min, box_max, eye, targets) -> np.ndarray:
    """Overhead boxes (:func:`overhead`) between the camera and the player: the ones the
    camera's view does not draw.

    A camera high behind the player would otherwise see only the top of a roof beam or a
    gantry while the player walks under it. The boxes still cast their shadows and
    still block every beam and sight line (the renderer's shadow pass and the game keep
    them): only the view's G-buffer leaves them out.

    Parameters
    ----------
    box_min, box_max : (B, 3) arrays
    eye : (3,) array
        The camera's position.
    targets : (K, 3) array
        Points that must stay in view (the player's feet, middle and head).

    Returns
    -------
    (B,) bool
        Overhead boxes that a segment from ``eye`` to a target enters.
    """
    from umbra.engine.broadphase import slab_enter

    bmin = np.asarray(box_min, float).reshape(-1, 3)
    bmax = np.asarray(box_max, float).reshape(-1, 3)
    up = overhead(bmin)
    out = np.zeros(len(bmin), bool)
    if up.any():
        t = np.asarray(targets, float).reshape(-1, 3)
        o = np.broadcast_to(np.asarray(eye, float), t.shape)
        un, uf = slab_enter(o[:, None, :], t[:, None, :], bmin[up][None], bmax[up][None])
        out[up] = (un < uf).any(axis=0)
    return out


def _camera_occluders(arena):
    """The arena's occluders without its overhead boxes (the camera looks through them)."""
    occ = arena.occluders
    low = ~overhead(occ.box_min)
    return occ if low.all() else occ.only_boxes(low)


camera_occluders = per_arena(_camera_occluders)
"""What the camera collides with in an arena: its occluders less the overhead boxes
(:func:`cutaway` leaves those out of the view), built once per arena."""


CAMERA_RAISE = (0.0, 1.5, 3.0, 5.0)   # m: extra eye heights tried when a box is in the way


def unblocked_eye(occluders, target, eye, samples: int = 24, keep: float = 0.9) -> np.ndarray:
    """An eye position from which ``target`` is visible, as close to ``eye`` as possible.

    First the eye is raised (looking down over a wall keeps the view wide); if every
    raised candidate is blocked, the highest one is pulled in toward ``target`` until
    the segment is clear: to ``keep`` of the way to the first blocked sample, so the near
    plane does not clip into the wall that blocked it. All candidates and samples go
    through one batched segment test.
    """
    target = np.asarray(target, float)
    eye = np.asarray(eye, float)
    if occluders is None:
        return eye
    cands = eye[None, :] + np.outer(CAMERA_RAISE, (0.0, 1.0, 0.0))           # (C, 3)
    t = np.linspace(0.0, 1.0, samples + 1)[1:]                                # (S,)
    pts = target + t[None, :, None] * (cands - target)[:, None, :]            # (C, S, 3)
    flat = pts.reshape(-1, 3)
    vis = (np.asarray(occluders.segment_visible(np.broadcast_to(target, flat.shape), flat)) > 0)
    vis = vis.reshape(len(cands), samples)
    clear = vis.all(axis=1)
    if clear.any():
        return cands[int(np.argmax(clear))]
    last = vis[-1]
    first = int(np.argmin(last))            # first blocked sample of the highest eye
    t_ok = t[first - 1] if first > 0 else 0.05
    return target + max(t_ok * keep, 0.05) * (cands[-1] - target)


def start_yaw(level) -> float:
    """Initial camera yaw: from the player's start toward the exit, so W heads that way."""
    d = (np.asarray(level.exit_min, float) + np.asarray(level.exit_max, float)) / 2 \
        - np.asarray(level.player_start, float)
    return float(np.arctan2(d[1], d[0])) if np.hypot(*d) > 1e-9 else np.pi / 2


def follow_camera(occluders, player_xz, yaw: float, prev=None, dt: float = 1 / 60,
                  bounds=None, ahead=None, focus=None):
    """The third-person camera for this frame.

    The wanted eye (behind and above, :func:`desired_eye`) is smoothed over time, then
    made collision-free (:func:`unblocked_eye`). The collision-free eye is smoothed too,
    except that a smoothed eye that would be blocked is not used: the camera snaps in
    front of a wall at once rather than lagging through it.

    Parameters
    ----------
    prev : tuple or None
        The state returned by the previous call (None on the first frame or a cut).
    bounds : ((2,), (2,)) or None
        The floor rectangle; the wanted eye is kept above it.
    ahead, focus : (2,) arrays or None
        Look-ahead and the aware guard to keep in frame (:func:`camera_focus`); the
        camera follows :func:`look_point` instead of the player itself, kept inside
        ``bounds``.

    Returns
    -------
    camera : umbra.engine.frame.Camera
    state : tuple
        Pass back as ``prev`` next frame.
    """
    from umbra.engine.frame import Camera

    player_xz = np.asarray(player_xz, float)
    if ahead is not None or focus is not None:
        lp = look_point(player_xz, ahead, focus)
        if bounds is not None:
            lp = np.clip(lp, np.asarray(bounds[0], float) + 0.5, np.asarray(bounds[1], float) - 0.5)
        if prev is not None and len(prev) > 2:   # the look point glides, it does not jump
            a0 = 1.0 - np.exp(-CAMERA_SMOOTHING * 0.5 * dt)
            lp = prev[2] + a0 * (lp - prev[2])
        player_xz = clear_look_point(occluders, player_xz, lp)
    want = desired_eye(player_xz, yaw)
    if bounds is not None:
        # Stay over the floor: behind the outer wall the view would be all wall. Pull
        # the eye in along the yaw (not clipping x and z apart, which at a corner turns
        # the view sideways, out over the wall), then clip what is left.
        lo, hi = np.asarray(bounds[0], float) + 0.3, np.asarray(bounds[1], float) - 0.3
        p = np.asarray(player_xz, float)
        back = -np.array([np.cos(yaw), np.sin(yaw)])
        d = min(CAMERA_DISTANCE, max(CAMERA_MIN_BACK, _ray_to_bounds(p, back, lo, hi)))
        want[[0, 2]] = np.clip(p + d * back, lo, hi)
    target = look_target(player_xz)
    a = 1.0 - np.exp(-CAMERA_SMOOTHING * dt)
    if prev is None:
        smooth = want
        eye = unblocked_eye(occluders, target, smooth)
    else:
        smooth = prev[0] + a * (want - prev[0])
        free = unblocked_eye(occluders, target, smooth)
        eye = prev[1] + a * (free - prev[1])
        if occluders is not None and not occluders.segment_visible(target[None], eye[None])[0] > 0:
            eye = free
    if bounds is not None:
        target = _tilt_into_level(eye, target, bounds)
    cam = Camera(eye=tuple(float(v) for v in eye), target=tuple(float(v) for v in target),
                 fov_y=CAMERA_FOV_Y, near=0.05, far=200.0)
    return cam, (smooth, eye, np.asarray(player_xz, float).copy())


def _ray_to_bounds(p, d, lo, hi) -> float:
    """Distance from floor point ``p`` (inside) along unit ``d`` to the rectangle's edge."""
    t = np.inf
    for k in range(2):
        if d[k] > 1e-9:
            t = min(t, (hi[k] - p[k]) / d[k])
        elif d[k] < -1e-9:
            t = min(t, (lo[k] - p[k]) / d[k])
    return float(max(t, 0.0))


def _tilt_into_level(eye, target, bounds, aspect: float = 16 / 9) -> np.ndarray:
    """Pitch the view down so its top edge meets the floor or the outer walls, not the
    black void beyond them.

    The top ray of the view (centre and both top corners' directions on the floor) is
    kept below :data:`CAMERA_WALL_TOP` where it crosses the world's edge; the pitch is
    raised by at most :data:`CAMERA_MAX_TILT` of the half fov, so the looked-at player
    stays in the picture. Returns the new look target (same distance from the eye).
    """
    eye = np.asarray(eye, float)
    target = np.asarray(target, float)
    v = target - eye
    L = float(np.linalg.norm(v))
    f = np.array([v[0], v[2]])
    fn = float(np.hypot(*f))
    if L < 1e-9 or fn < 1e-9:
        return target
    f /= fn
    lo, hi = np.asarray(bounds[0], float), np.asarray(bounds[1], float)
    pitch = float(np.arctan2(-v[1], fn))          # down is positive
    half = np.radians(CAMERA_FOV_Y) / 2
    half_w = np.arctan(np.tan(half) * aspect)
    p = np.clip(eye[[0, 2]], lo, hi)
    D = np.inf
    for a in (-0.6 * half_w, 0.0, 0.6 * half_w):   # mostly the middle of the top edge
        c, s = np.cos(a), np.sin(a)
        D = min(D, _ray_to_bounds(p, np.array([c * f[0] - s * f[1], s * f[0] + c * f[1]]), lo, hi))
    rise = eye[1] - CAMERA_WALL_TOP
    if rise <= 0 or not np.isfinite(D):
        return target
    need = half + float(np.arctan2(rise, max(D, 1e-3)))
    new = min(max(pitch, need), pitch + CAMERA_MAX_TILT * half, np.radians(89.0))
    if new <= pitch:
        return target
    return eye + L * np.array([np.cos(new) * f[0], -np.sin(new), np.cos(new) * f[1]])


def project(points, camera, size) -> tuple[np.ndarray, np.ndarray]:
    """Screen pixels (N, 2) (origin top-left) of world points (N, 3), and whether each is
    in front of the camera."""
    w, h = size
    vp = camera.projection_matrix(w / h) @ camera.view_matrix()
    p = np.column_stack([np.asarray(points, float).reshape(-1, 3), np.ones(len(np.atleast_2d(points)))])
    clip = p @ vp.T
    front = clip[:, 3] > 1e-6
    ndc = clip[:, :2] / np.where(front, clip[:, 3], 1.0)[:, None]
    px = np.column_stack([(ndc[:, 0] + 1) * 0.5 * w, (1 - ndc[:, 1]) * 0.5 * h])
    return px, front

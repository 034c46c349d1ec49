"""The game window: pygame + an OpenGL 4.3+ core context, the renderer, camera and HUD.

Only this module of :mod:`game` touches pygame, moderngl or :mod:`engine.gl`, and only
inside functions, so ``import game.play`` (and everything else in ``game``) works where
no OpenGL or display exists. The pure parts (camera, key mapping, scripts, projection)
are plain numpy functions at module level and are tested without a window.

The loop::

    events (window + scripted) -> Inputs -> step() k times (FixedClock) -> camera
      -> World.frame_description -> Renderer.render -> blit view -> HUD overlay -> flip

With ``--script`` or ``--frames`` the loop runs in lock step (exactly one fixed step
per drawn frame), so a scripted run does the same thing on any machine at any frame
rate; interactive play uses the real-time accumulator.

With ``--replay`` (:attr:`PlayOptions.replay`, rows from ``umbra sim --save-inputs``)
the movement comes from the file instead of the keys: exactly
:attr:`PlayOptions.steps_per_frame` rows are stepped per drawn frame (4 from the
command line), never wall time, with the same ``game.world.step`` and ``dt`` as
:func:`game.sim.replay_inputs`, so the window's world is bit-identical to the headless
one. The keys still turn the camera, pause, restart the replay and take screenshots.
"""

from __future__ import annotations

import difflib
import json
import os
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from game.clock import FixedClock
from game.player import Inputs

# -- keys -------------------------------------------------------------------------------
FORWARD_KEYS = ("w", "up")
BACK_KEYS = ("s", "down")
LEFT_KEYS = ("a", "left")
RIGHT_KEYS = ("d", "right")
SPRINT_KEYS = ("left shift", "right shift")
SNEAK_KEYS = ("left ctrl", "right ctrl", "c")
ROTATE_LEFT_KEYS = ("q",)
ROTATE_RIGHT_KEYS = ("e",)
KEY_ALIASES = {"shift": "left shift", "lshift": "left shift", "rshift": "right shift",
               "ctrl": "left ctrl", "lctrl": "left ctrl", "rctrl": "right ctrl",
               "esc": "escape", "space": "space", "enter": "return"}
# Keys with an action (key_down); space / return only resume from pause, like any key.
ACTION_KEYS = ("escape", "r", "f5", "f1", "f12", "space", "return")
# The key names a script may use (after canonical_key).
SCRIPT_KEYS = frozenset(FORWARD_KEYS + BACK_KEYS + LEFT_KEYS + RIGHT_KEYS + SPRINT_KEYS
                        + SNEAK_KEYS + ROTATE_LEFT_KEYS + ROTATE_RIGHT_KEYS + ACTION_KEYS)

DEBUG_VIEWS = ("final", "ao", "volumetric", "direct", "albedo", "normal", "depth")
# How the HUD program shows each debug view: (mode, scale), see shaders/hud.frag.
VIEW_DISPLAY = {"ao": (1, 1.0), "depth": (1, 1.0 / 40.0), "normal": (2, 1.0),
                "direct": (3, 1.0), "volumetric": (3, 4.0), "albedo": (0, 1.0)}
CAMERA_DISTANCE = 5.5      # m behind the player
CAMERA_HEIGHT = 5.0        # m above the floor
CAMERA_LOOK_HEIGHT = 0.9   # m: the point looked at, above the player's feet
CAMERA_TURN_RATE = np.radians(90.0)   # Q / E
CAMERA_SMOOTHING = 8.0     # 1/s: exponential follow rate of the eye
CAMERA_FOV_Y = 60.0        # degrees
CAMERA_WALL_TOP = 2.5      # m: keep the top of the view below this height at the world's edge
CAMERA_MAX_TILT = 0.5      # extra pitch allowed, as a fraction of the half fov (player stays in view)
CAMERA_MIN_BACK = 1.5      # m: the eye stays at least this far behind the player at the edge


def canonical_key(name: str) -> str:
    """Lower-case pygame key name, with a few short aliases (``shift``, ``ctrl``, ``esc``)."""
    n = str(name).strip().lower()
    return KEY_ALIASES.get(n, n)


def inputs_from_keys(held, camera_yaw: float) -> Inputs:
    """Map held key names to :class:`Inputs`, moving relative to the camera's facing.

    ``camera_yaw`` is the floor angle the camera looks along (``atan2(dz, dx)``); W
    walks that way, D to its right (right-handed, y up: right = forward x up).
    """
    held = set(held)
    fwd = float(any(k in held for k in FORWARD_KEYS)) - float(any(k in held for k in BACK_KEYS))
    right = float(any(k in held for k in RIGHT_KEYS)) - float(any(k in held for k in LEFT_KEYS))
    f = np.array([np.cos(camera_yaw), np.sin(camera_yaw)])
    r = np.array([-np.sin(camera_yaw), np.cos(camera_yaw)])
    m = fwd * f + right * r
    n = float(np.hypot(*m))
    if n > 1.0:
        m /= n
    return Inputs(float(m[0]), float(m[1]), sprint=any(k in held for k in SPRINT_KEYS),
                  sneak=any(k in held for k in SNEAK_KEYS))


# -- scripts ----------------------------------------------------------------------------
@dataclass(frozen=True)
class KeyEvent:
    """A scripted key event: at drawn frame ``frame`` key ``key`` goes down or up."""

    frame: int
    key: str
    down: bool


def parse_script(data) -> list[KeyEvent]:
    """Scripted key events from JSON data.

    Accepts a list (or ``{"events": [...]}``) whose items are ``[frame, key, "down"|"up"]``
    or ``{"frame": F, "key": K, "down": true}``. Returned sorted by frame (stable).
    Frames are JSON integers (not 1.7, not true); keys are those in :data:`SCRIPT_KEYS`
    (the keys the game reacts to) or their :data:`KEY_ALIASES`.

    Raises
    ------
    ValueError
        On a malformed event (the CLI reports it as a one-line user error).
    """
    if isinstance(data, dict):
        data = data.get("events")
    if not isinstance(data, list):
        raise ValueError("a script is a JSON list of [frame, key, 'down'|'up'] events")
    out = []
    for i, ev in enumerate(data):
        try:
            if isinstance(ev, dict):
                frame, key, down = ev["frame"], ev["key"], ev.get("down", True)
            elif isinstance(ev, list):
                frame, key, down = ev
            else:
                raise TypeError
            if isinstance(down, str) and down.lower() in ("down", "up"):
                down = down.lower() == "down"
            # bool is an int in Python: true / false are not frame numbers.
            if (not isinstance(frame, int) or isinstance(frame, bool) or frame < 0
                    or not isinstance(key, str) or not key.strip() or not isinstance(down, bool)):
                raise ValueError
        except (ValueError, TypeError, KeyError):
            raise ValueError(f"script event {i}: expected [frame >= 0 (an integer), key, "
                             f"'down'|'up'], got {ev!r}") from None
        name = canonical_key(key)
        if name not in SCRIPT_KEYS:
            raise ValueError(f"script event {i}: unknown key {key!r}{_did_you_mean(name)}; "
                             f"valid keys: {', '.join(_valid_key_names())}")
        out.append(KeyEvent(frame, name, down))
    return sorted(out, key=lambda e: e.frame)


def _valid_key_names() -> list[str]:
    return sorted(SCRIPT_KEYS | {a for a, k in KEY_ALIASES.items() if k in SCRIPT_KEYS})


def _did_you_mean(name: str) -> str:
    close = difflib.get_close_matches(name, _valid_key_names(), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def load_script(path) -> list[KeyEvent]:
    """Read a script file (JSON, see :func:`parse_script`)."""
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except OSError as exc:
        raise ValueError(f"cannot read script {p}: {exc.strerror or exc}") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"script {p} is not valid JSON: {exc}") from None
    return parse_script(data)


# -- camera -----------------------------------------------------------------------------
def desired_eye(player_xz, yaw: float, distance: float = CAMERA_DISTANCE,
                height: float = CAMERA_HEIGHT) -> np.ndarray:
    """Where the camera wants to be: ``distance`` behind the player along ``yaw``, up high."""
    p = np.asarray(player_xz, float)
    return np.array([p[0] - distance * np.cos(yaw), height, p[1] - distance * np.sin(yaw)])


def look_target(player_xz) -> np.ndarray:
    p = np.asarray(player_xz, float)
    return np.array([p[0], CAMERA_LOOK_HEIGHT, p[1]])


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
                  bounds=None):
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

    Returns
    -------
    camera : engine.frame.Camera
    state : tuple
        Pass back as ``prev`` next frame.
    """
    from engine.frame import Camera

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
    return cam, (smooth, eye)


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


# -- HUD --------------------------------------------------------------------------------
# The light meter bar (bottom left): x from the left edge, gap from the bottom edge to
# the bar's top, width, height, in window pixels.
METER_X, METER_BOTTOM, METER_W, METER_H = 20, 44, 240, 18


def meter_bar_rect(size) -> tuple[int, int, int, int]:
    """(x, y, w, h) of the light meter bar (origin top-left) in a window of ``size``."""
    return METER_X, int(size[1]) - METER_BOTTOM, METER_W, METER_H


def meter_lit_width(frac: float) -> int:
    """Pixels of the meter bar filled at meter fraction ``frac``."""
    return round(METER_W * frac)


METER_COLOURS = ((0.35, (90, 200, 90)), (0.7, (230, 200, 60)), (1.01, (230, 70, 50)))


def _meter_colour(frac: float):
    for lim, col in METER_COLOURS:
        if frac < lim:
            return col
    return METER_COLOURS[-1][1]


def light_meter_fraction(exposure: float, tuning) -> float:
    """Fill of the HUD light bar: 0 in the dark, half at ``see_threshold``, full at
    1.0 above it (where the fill rate saturates)."""
    t = tuning.see_threshold
    if exposure <= t:
        return 0.5 * exposure / t if t > 0 else 0.0
    return float(min(1.0, 0.5 + 0.5 * (exposure - t)))


def _blit_backed(surface, text, pos) -> None:
    """Blit rendered text on a translucent dark plate, readable over any debug view."""
    import pygame

    x, y = pos
    pygame.draw.rect(surface, (0, 0, 0, 140), (x - 6, y - 2, text.get_width() + 12,
                                               text.get_height() + 4), border_radius=4)
    surface.blit(text, pos)


def draw_hud(surface, fonts, world, camera, size, *, view: str, message: str | None,
             error: str | None, paused: bool, fps: float | None, extra: str | None = None) -> None:
    """Draw the HUD into a pygame Surface with per-pixel alpha (cleared first)."""
    import pygame

    w, h = size
    surface.fill((0, 0, 0, 0))
    small, big = fonts
    T = world.tuning

    # Light meter (bottom left): the player's exposure, with the see-threshold tick.
    frac = light_meter_fraction(world.exposure, T)
    bx, by, bw, bh = meter_bar_rect(size)
    pygame.draw.rect(surface, (0, 0, 0, 150), (bx - 4, by - 24, bw + 8, bh + 30), border_radius=4)
    pygame.draw.rect(surface, (40, 40, 40, 220), (bx, by, bw, bh))
    lit = meter_lit_width(frac)
    col = (int(60 + 195 * frac), int(60 + 170 * frac), int(40 + 60 * frac), 240)
    pygame.draw.rect(surface, col, (bx, by, lit, bh))
    pygame.draw.line(surface, (255, 80, 60, 255), (bx + bw // 2, by - 3), (bx + bw // 2, by + bh + 3), 2)
    label = f"light {world.exposure:.2f}   {world.stance_name}" + ("  (noise!)" if world.player_noise else "")
    surface.blit(small.render(label, True, (230, 230, 230)), (bx, by - 21))

    # Guards' awareness above their heads.
    G = len(world.guard_pos)
    if G:
        heads = np.column_stack([world.guard_pos[:, 0], np.full(G, 2.15), world.guard_pos[:, 1]])
        px, front = project(heads, camera, size)
        for g in range(G):
            if not front[g] or not (-50 <= px[g, 0] <= w + 50 and -50 <= px[g, 1] <= h + 50):
                continue
            a = float(world.awareness[g])
            x, y = int(px[g, 0]), int(px[g, 1])
            pygame.draw.rect(surface, (0, 0, 0, 170), (x - 26, y - 8, 52, 10))
            pygame.draw.rect(surface, (200, 200, 200, 140), (x - 27, y - 9, 54, 12), 1)
            pygame.draw.rect(surface, (*_meter_colour(a), 255), (x - 25, y - 7, int(50 * a), 8))
            state = world.guard_state_names[g]
            if state != "patrol":
                mark = {"suspicious": "?", "alert": "!", "returning": "..."}[state]
                t = big.render(mark, True, _meter_colour(a if state != "alert" else 1.0))
                surface.blit(t, (x - t.get_width() // 2, y - 12 - t.get_height()))

    # Timer and view (top right / top left).
    mins, secs = divmod(world.time, 60.0)
    t = small.render(f"{int(mins):02d}:{secs:04.1f}", True, (240, 240, 240))
    _blit_backed(surface, t, (w - t.get_width() - 16, 12))
    info = f"{world.level.name}"
    if view != "final":
        info += f"   view: {view} (F1)"
    if fps is not None:
        info += f"   {fps:.0f} fps"
    _blit_backed(surface, small.render(info, True, (210, 210, 210)), (16, 12))
    if extra:
        _blit_backed(surface, small.render(extra, True, (190, 190, 190)), (16, 34))

    # Messages (centre).
    lines = []
    if world.status == "caught":
        lines = [("CAUGHT", (240, 80, 60)), ("R to restart, Esc to quit", (230, 230, 230))]
    elif world.status == "escaped":
        lines = [("ESCAPED", (120, 230, 120)),
                 (f"in {world.time:.1f} s - R to play again", (230, 230, 230))]
    elif paused:
        lines = [("PAUSED", (230, 230, 230)), ("Esc to quit, any other key to resume", (230, 230, 230))]
    if message and not lines:
        lines = [(message, (230, 230, 230))]
    y = h // 2 - 40
    for i, (text, colour) in enumerate(lines):
        font = big if i == 0 else small
        r = font.render(text, True, colour)
        box = pygame.Rect(w // 2 - r.get_width() // 2 - 10, y - 4, r.get_width() + 20, r.get_height() + 8)
        pygame.draw.rect(surface, (0, 0, 0, 160), box, border_radius=6)
        surface.blit(r, (w // 2 - r.get_width() // 2, y))
        y += r.get_height() + 14
    if error:
        for i, line in enumerate(error.splitlines()[:6]):
            r = small.render(line, True, (255, 120, 100))
            pygame.draw.rect(surface, (0, 0, 0, 190), (10, 40 + i * 20, r.get_width() + 12, 20))
            surface.blit(r, (16, 42 + i * 20))


# Substrings of GL_RENDERER that mean software rasterisation (Mesa).
SOFTWARE_GL = ("llvmpipe", "softpipe", "swrast")


class HudLayer:
    """The HUD as an alpha-blended textured quad (shaders/hud.vert, hud.frag)."""

    def __init__(self, ctx, size):
        import pygame

        from engine.gl.shaders import program

        self.ctx = ctx
        self.prog = program(ctx, "hud.vert", "hud.frag")
        self.vao = ctx.vertex_array(self.prog, [])
        self.texture = None
        self.surface = None
        self.fonts = (pygame.font.Font(None, 24), pygame.font.Font(None, 44))
        self.resize(size)

    def resize(self, size):
        import moderngl
        import pygame

        if self.texture is not None and self.texture.size == tuple(size):
            return
        if self.texture is not None:
            self.texture.release()
        self.size = tuple(int(v) for v in size)
        self.surface = pygame.Surface(self.size, pygame.SRCALPHA, 32)
        self.texture = self.ctx.texture(self.size, 4)
        self.texture.filter = (moderngl.NEAREST, moderngl.NEAREST)  # 1:1 pixels, no blur

    def _quad(self, texture, mode: int, scale: float = 1.0) -> None:
        import moderngl

        texture.use(location=0)
        self.prog["u_hud"].value = 0
        self.prog["u_mode"].value = mode
        self.prog["u_scale"].value = scale
        self.vao.render(moderngl.TRIANGLE_STRIP, vertices=4)

    def show_view(self, fbo, texture, name: str) -> None:
        """Draw a debug buffer full-screen, mapped for the eye (grey, normals, HDR)."""
        import moderngl

        fbo.use()
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
        mode, scale = VIEW_DISPLAY.get(name, (0, 1.0))
        self._quad(texture, mode, scale)

    def draw(self, fbo):
        import moderngl
        import pygame

        # Bottom row first: GL textures start at the bottom, Surfaces at the top.
        self.texture.write(pygame.image.tobytes(self.surface, "RGBA", True))
        fbo.use()
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        self.ctx.enable(moderngl.BLEND)
        self.ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        self._quad(self.texture, 0)
        self.ctx.disable(moderngl.BLEND)


# -- the session ------------------------------------------------------------------------
def reload_level(path, seed: int = 0):
    """Load the level file again for F5.

    Returns
    -------
    (arena, world, None) on success, or (None, None, message) when the file no longer
    loads (the caller keeps playing the old level and shows the message).
    """
    from game.level import load_level
    from game.level_loader import LevelError
    from game.world import Arena, new_world

    try:
        arena = Arena.from_level(load_level(path))
    except LevelError as exc:
        return None, None, "reload failed (still playing the old level):\n" + str(exc)
    except Exception as exc:  # a mesh file that fails to parse, etc.
        return None, None, f"reload failed (still playing the old level): {type(exc).__name__}: {exc}"
    return arena, new_world(arena, seed=seed), None



class NoDisplay(RuntimeError):
    """No window can be opened here (no display server, or no OpenGL 4.3 for it)."""


class PlayOutputError(RuntimeError):
    """The screenshot folder or the log cannot be written (the CLI reports it in one line)."""


def has_display() -> bool:
    """Whether a window system is reachable (X11 / Wayland on Linux; assumed elsewhere)."""
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


@dataclass
class PlayOptions:
    """What ``umbra play`` asked for."""

    level_path: Path
    quality: str = "medium"
    size: tuple[int, int] | None = None
    script: list = field(default_factory=list)
    frames: int | None = None
    screenshot_dir: Path = Path(".")
    log_path: Path | None = None
    seed: int = 0
    lockstep: bool = False
    view: str = "final"
    screenshot_at_end: bool = False
    replay: np.ndarray | None = None   # (T, 4) input rows (game.sim.load_inputs)
    steps_per_frame: int = 1           # rows stepped per drawn frame in replay mode
    exit_on_end: bool = False          # quit END_HOLD_FRAMES frames after the episode ends


END_HOLD_FRAMES = 12      # lock step: frames still drawn after the end (message, camera settles)
END_HOLD_SECONDS = 2.0    # real time: the same, interactively


def run(opts: PlayOptions) -> dict:
    """Open the window and play until quit (or ``opts.frames`` frames); returns the log.

    Raises
    ------
    NoDisplay
        When no window with an OpenGL 4.3+ core context can be opened.
    PlayOutputError
        When the screenshot folder cannot be made (before the window opens) or
        ``opts.log_path`` cannot be written after the session.
    game.level_loader.LevelError
        When the level does not load at start (later reloads report on screen).
    """
    if not has_display():
        raise NoDisplay("no display")
    from game.level import load_level
    from game.world import Arena, new_world, step

    level = load_level(opts.level_path)   # a bad level fails before any window opens
    try:  # an unusable screenshot folder too
        opts.screenshot_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise PlayOutputError(f"cannot create screenshot folder {opts.screenshot_dir}: "
                              f"{exc.strerror or exc}") from None

    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    import moderngl
    import pygame

    from engine.gl.renderer import standard_renderer
    from engine.gl.settings import PRESETS

    settings = PRESETS[opts.quality]
    size = opts.size or (settings.width, settings.height)
    settings = settings.with_(width=size[0], height=size[1])

    try:
        pygame.display.init()   # fails when $DISPLAY names no running server
        pygame.font.init()
        # The pipeline's shaders are GLSL 4.30 (engine.gl.context.REQUIRED_GL).
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MAJOR_VERSION, 4)
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MINOR_VERSION, 3)
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_PROFILE_MASK, pygame.GL_CONTEXT_PROFILE_CORE)
        pygame.display.gl_set_attribute(pygame.GL_DOUBLEBUFFER, 1)
        pygame.display.set_mode(size, pygame.OPENGL | pygame.DOUBLEBUF | pygame.RESIZABLE)
        pygame.display.set_caption(f"Umbra - {level.name}")
        from engine.gl.context import from_window

        ctx = from_window()
    except (pygame.error, moderngl.Error, RuntimeError) as exc:  # no GLX, too old a GL, ...
        pygame.quit()
        raise NoDisplay(f"cannot open an OpenGL 4.3 core window "
                        f"({str(exc).strip() or type(exc).__name__})") from None

    gl_renderer = ctx.info.get("GL_RENDERER", "")
    if opts.quality != "low" and any(k in gl_renderer.lower() for k in SOFTWARE_GL):
        # Software rasterisation runs the default preset at ~7 fps; say how to get ~17.
        print(f"umbra play: software OpenGL ({gl_renderer}); --quality low plays smoother",
              file=sys.stderr)
    renderer = standard_renderer(ctx, settings)
    hud = HudLayer(ctx, size)
    ctx.screen.viewport = (0, 0, *size)
    arena = Arena.from_level(level)
    world = new_world(arena, seed=opts.seed)
    clock = FixedClock()
    replay = None if opts.replay is None else np.asarray(opts.replay, float).reshape(-1, 4)
    per_frame = max(1, int(opts.steps_per_frame)) if replay is not None else 1
    lockstep = opts.lockstep or bool(opts.script) or opts.frames is not None or replay is not None
    replay_idx = 0
    end_at = None        # (frame, wall time) when the episode ended / the replay ran out
    script = list(opts.script)
    held: set[str] = set()
    yaw = start_yaw(level)
    prev_eye = None
    view_idx = DEBUG_VIEWS.index(opts.view) if opts.view in DEBUG_VIEWS else 0
    paused = False
    error = None
    message = None
    message_until = 0.0
    shots: list[str] = []
    frames_log: list[dict] = []
    frame_times: list[float] = []
    shot_counter = [0]

    def screenshot() -> str | None:
        nonlocal message, message_until
        w, h = size
        data = ctx.screen.read(viewport=(0, 0, w, h), components=3, alignment=1)
        img = pygame.image.frombytes(data, (w, h), "RGB", True)
        shot_counter[0] += 1
        path = opts.screenshot_dir / f"umbra-{world.level.path.stem}-{shot_counter[0]:03d}.png"
        try:
            pygame.image.save(img, str(path))
        except pygame.error as exc:  # e.g. the folder went away: say so, keep playing
            message = f"screenshot failed: {str(exc).strip()}"
            message_until = _time.perf_counter() + 3.0
            return None
        shots.append(str(path))
        return str(path)

    def reload():
        nonlocal arena, world, error, message, message_until, prev_eye, replay_idx, end_at
        new_arena, new_w, err = reload_level(arena.level.path, opts.seed)
        if err is not None:
            error = err
            return
        arena, world, error, prev_eye = new_arena, new_w, None, None
        replay_idx, end_at = 0, None
        message, message_until = "level reloaded", _time.perf_counter() + 2.0

    def key_down(name: str) -> bool:
        """Handle an action key; returns False to quit."""
        nonlocal world, paused, view_idx, prev_eye, yaw, replay_idx, end_at
        if paused:
            if name == "escape":
                return False
            paused = False
            return True
        if name == "escape":
            paused = True
        elif name == "r":
            world = new_world(arena, seed=opts.seed)
            prev_eye = None
            yaw = start_yaw(arena.level)
            replay_idx, end_at = 0, None
        elif name == "f5":
            reload()
        elif name == "f1":
            view_idx = (view_idx + 1) % len(DEBUG_VIEWS)
        elif name == "f12":
            pending_shot[0] = True
        return True

    pending_shot = [False]
    running = True
    n_frame = 0
    last = _time.perf_counter()
    fps_smooth = None
    while running:
        now = _time.perf_counter()
        elapsed, last = now - last, now
        for ev in pygame.event.get():
            if ev.type == pygame.QUIT:
                running = False
            elif ev.type == pygame.VIDEORESIZE:
                size = (max(ev.w, 1), max(ev.h, 1))
                renderer.resize(*size)
                hud.resize(size)
                ctx.screen.viewport = (0, 0, *size)
            elif ev.type in (pygame.KEYDOWN, pygame.KEYUP):
                name = canonical_key(pygame.key.name(ev.key))
                if ev.type == pygame.KEYDOWN:
                    held.add(name)
                    running = key_down(name) and running
                else:
                    held.discard(name)
        while script and script[0].frame <= n_frame:
            ev = script.pop(0)
            if ev.down:
                held.add(ev.key)
                running = key_down(ev.key) and running
            else:
                held.discard(ev.key)
        if not running:
            break

        # Increasing yaw turns the view to the right (d forward / d yaw = right).
        if any(k in held for k in ROTATE_LEFT_KEYS):
            yaw -= CAMERA_TURN_RATE * (clock.dt if lockstep else elapsed)
        if any(k in held for k in ROTATE_RIGHT_KEYS):
            yaw += CAMERA_TURN_RATE * (clock.dt if lockstep else elapsed)
        inputs = inputs_from_keys(held, yaw)
        if paused:
            pass
        elif replay is not None:
            # Exactly per_frame rows per drawn frame, whatever the frame took.
            for _ in range(per_frame):
                if world.status != "playing" or replay_idx >= len(replay):
                    break
                world = step(world, replay[replay_idx], clock.dt)
                clock.tick()
                replay_idx += 1
        else:
            n = clock.tick() if lockstep else clock.advance(elapsed)
            for _ in range(n):
                world = step(world, inputs, clock.dt)
        if end_at is None and (world.status != "playing"
                               or (replay is not None and replay_idx >= len(replay))):
            end_at = (n_frame, now)
        cam_dt = clock.dt * per_frame if lockstep else elapsed
        camera, prev_eye = follow_camera(arena.occluders, world.player_pos, yaw, prev_eye, cam_dt,
                                         bounds=(arena.level.world_min, arena.level.world_max))

        frame = world.frame_description(camera)
        renderer.render(frame)
        view = DEBUG_VIEWS[view_idx]
        available = renderer.view_names()
        shown = view if view in available else "final"
        ctx.screen.use()
        ctx.clear(0.0, 0.0, 0.0, 1.0)
        if shown == "final":
            renderer.blit(ctx.screen)
        else:
            hud.show_view(ctx.screen, renderer.targets.get(shown), shown)
        fps = None if fps_smooth is None else 1.0 / fps_smooth
        msg = message if _time.perf_counter() < message_until else None
        extra = None
        if replay is not None:
            extra = f"replay {replay_idx}/{len(replay)}  x{per_frame}"
            if world.status == "playing" and replay_idx >= len(replay):
                msg = msg or "replay ended (still playing)"
        draw_hud(hud.surface, hud.fonts, world, camera, size,
                 view=shown if shown == view else f"{view} (n/a)", message=msg, error=error,
                 paused=paused, fps=fps, extra=extra)
        hud.draw(ctx.screen)
        # Is this the last frame? (--frames, or --exit-on-end a little after the end.)
        last_frame = opts.frames is not None and n_frame + 1 >= opts.frames
        if opts.exit_on_end and end_at is not None and not paused:
            last_frame = last_frame or (n_frame - end_at[0] >= END_HOLD_FRAMES if lockstep
                                        else now - end_at[1] >= END_HOLD_SECONDS)
        if last_frame and opts.screenshot_at_end:
            pending_shot[0] = True   # read before the flip, like F12
        if pending_shot[0]:
            screenshot()
            pending_shot[0] = False
        pygame.display.flip()

        t_frame = _time.perf_counter() - now
        frame_times.append(t_frame)
        fps_smooth = t_frame if fps_smooth is None else 0.9 * fps_smooth + 0.1 * t_frame
        frames_log.append({"frame": n_frame, "step": world.frame, "player": [round(float(v), 5) for v in world.player_pos],
                           "exposure": round(float(world.exposure), 6),
                           "meter": round(float(light_meter_fraction(world.exposure, world.tuning)), 6),
                           "awareness": [round(float(a), 5) for a in world.awareness],
                           "states": list(world.guard_state_names), "status": world.status,
                           "yaw": round(float(yaw), 6),
                           "view": shown})
        n_frame += 1
        if last_frame:
            running = False

    steady = frame_times[min(10, len(frame_times) // 2):]
    log = {"level": str(arena.level.path), "quality": opts.quality, "size": list(size),
           "gl": ctx.info.get("GL_RENDERER", "?"), "gl_version": ctx.info.get("GL_VERSION", "?"),
           "frames": frames_log, "screenshots": shots, "status": world.status,
           # Full precision (JSON floats round-trip): compare with a headless run.
           "final": {"status": world.status, "frame": int(world.frame), "time": float(world.time),
                     "player": [float(v) for v in world.player_pos],
                     "guards": [[float(v) for v in p] for p in world.guard_pos],
                     "states": list(world.guard_state_names)},
           "replay": None if replay is None else {"rows": int(len(replay)), "played": int(replay_idx),
                                                  "steps_per_frame": per_frame},
           "fps": (len(steady) / sum(steady)) if steady and sum(steady) > 0 else None}
    renderer.release()
    pygame.quit()
    if opts.log_path is not None:
        try:
            opts.log_path.parent.mkdir(parents=True, exist_ok=True)
            opts.log_path.write_text(json.dumps(log))
        except OSError as exc:
            raise PlayOutputError(f"cannot write log {opts.log_path}: {exc.strerror or exc}") from None
    return log

"""The HUD: light meter, guard awareness, messages, and the overlay layer that draws it.

:func:`draw_hud` paints onto a pygame surface; :class:`HudLayer` brings it onto the
frame in GL (re-uploading and blending only the tiles that changed or hold anything:
:mod:`umbra.game.view.overlay`). pygame and moderngl are imported lazily.
"""

from __future__ import annotations

import math

import numpy as np

from umbra.game.view.camera import project
from umbra.game.world.switches import lamps_on_of, switch_in_reach

SIGHT_SAMPLES = 25          # rays across a guard's view cone for its floor outline
SIGHT_HEIGHT = 1.0          # m: the outline stops where a box blocks sight at this height

DEBUG_VIEWS = ("final", "ao", "volumetric", "direct", "albedo", "normal", "depth")
# How the HUD program shows each debug view: (mode, scale), see shaders/hud.frag.
VIEW_DISPLAY = {"ao": (1, 1.0), "depth": (1, 1.0 / 40.0), "normal": (2, 1.0),
                "direct": (3, 1.0), "volumetric": (3, 4.0), "albedo": (0, 1.0)}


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


def sight_outline(world, g: int, samples: int = SIGHT_SAMPLES) -> np.ndarray:
    """Floor outline (K, 2) of what guard ``g`` can see: its view cone (the carried light's
    cone widened by ``peripheral_margin``, sweep included) out to ``view_distance``, each
    ray cut where a box blocks sight at :data:`SIGHT_HEIGHT`. The first point is the
    guard; the polygon closes back to it."""
    from umbra.engine.occlusion import first_entry
    from umbra.game.world.lights import level_solids

    T = world.tuning
    light = world.lights()[len(world.level.lamps) + g]
    axis = np.asarray(light.direction, float)
    yaw = float(np.arctan2(axis[2], axis[0]))
    half = min(float(light.outer_angle) + np.radians(T.peripheral_margin), np.pi)
    ang = yaw + np.linspace(-half, half, samples)
    start = np.asarray(world.guard_pos[g], float)
    ends = start + T.view_distance * np.column_stack([np.cos(ang), np.sin(ang)])
    a = np.column_stack([np.full(samples, start[0]), np.full(samples, SIGHT_HEIGHT),
                         np.full(samples, start[1])])
    b = np.column_stack([ends[:, 0], np.full(samples, SIGHT_HEIGHT), ends[:, 1]])
    smin, smax = level_solids(world.level)
    u = first_entry(a, b, smin, smax)
    u = np.where(np.isfinite(u), u, 1.0)
    pts = start + u[:, None] * (ends - start)
    return np.vstack([start[None], pts, start[None]])


def offscreen_pointer(point, camera, size, margin: int = 40):
    """Where to draw an arrow to a world ``point`` (3,) that is off screen.

    Returns ``None`` when the point projects inside the window (less ``margin``),
    else ``(x, y, angle)``: a spot on the window's inner border, in the direction of the
    point from the centre, and that direction (radians, screen axes, y down).
    """
    w, h = size
    px, front = project(np.asarray(point, float)[None], camera, size)
    x, y = px[0]
    if front[0] and margin <= x <= w - margin and margin <= y <= h - margin:
        return None
    cx, cy = w / 2, h / 2
    dx, dy = x - cx, y - cy
    # Behind the camera project() leaves clip x, y undivided by the negative w, so
    # (dx, dy) still points the true way; straight behind means "down" (back).
    if not front[0] and abs(dx) + abs(dy) < 1e-6:
        dy = h
    ang = float(np.arctan2(dy, dx))
    sx = (w / 2 - margin) / max(abs(np.cos(ang)), 1e-9)
    sy = (h / 2 - margin) / max(abs(np.sin(ang)), 1e-9)
    r = min(sx, sy)
    return cx + r * np.cos(ang), cy + r * np.sin(ang), ang


def exit_pointer(exit_min, exit_max, player_pos, camera, size):
    """:func:`offscreen_pointer` to the exit zone's point nearest the player (floor
    ``player_pos``), or ``None`` while that point is on screen. Pointing at the zone's
    centre, the arrow could point away from the part of a large zone the player sees."""
    lo, hi = np.asarray(exit_min, float), np.asarray(exit_max, float)
    x, z = np.minimum(np.maximum(np.asarray(player_pos, float), lo), hi)
    return offscreen_pointer([x, 0.5, z], camera, size)


def use_prompt(world) -> str | None:
    """The use key's prompt while a lamp's switch is in reach: ``"E: switch off lamp"``
    (or ``on``) for the switch the use key would work
    (:func:`umbra.game.world.switches.switch_in_reach`); None when none is in reach or
    the episode is over."""
    if world.status != "playing":
        return None
    k = switch_in_reach(world.level, world.player_pos)
    if k < 0:
        return None
    return f"E: switch {'off' if lamps_on_of(world)[k] else 'on'} lamp"


def _draw_use_prompt(surface, small, world, size) -> None:
    """The use prompt (bottom centre), over a dark plate."""
    text = use_prompt(world)
    if text is None:
        return
    w, h = size
    t = small.render(text, True, (250, 235, 170))
    _blit_backed(surface, t, (w // 2 - t.get_width() // 2, h - 64))


def _blit_backed(surface, text, pos) -> None:
    """Blit rendered text on a translucent dark plate, readable over any debug view."""
    import pygame

    x, y = pos
    pygame.draw.rect(surface, (0, 0, 0, 140), (x - 6, y - 2, text.get_width() + 12,
                                               text.get_height() + 4), border_radius=4)
    surface.blit(text, pos)


def draw_hud(surface, fonts, world, camera, size, *, view: str, message: str | None,
             error: str | None, paused: bool, fps: float | None, extra: str | None = None,
             show_sight: bool = False, banner: bool = True, leave: str = "quit") -> None:
    """Draw the HUD into a pygame Surface with per-pixel alpha (cleared first).

    The light meter's number and bar are the same 0-1 value
    (:func:`light_meter_fraction`), with the detection threshold marked at 0.5; each
    guard on screen gets its awareness bar and a facing wedge at its feet;
    ``show_sight`` adds each guard's floor outline of what it can see
    (:func:`sight_outline`); an off-screen exit gets a pointer at the window's edge; a
    lamp's switch in reach gets the use key's prompt (:func:`use_prompt`); ``banner``
    False leaves out the CAUGHT / ESCAPED banner (the results screen's background);
    ``leave`` is what Esc does from the pause ("quit", or "go back to the menu" in the game).
    """
    surface.fill((0, 0, 0, 0))
    small, big = fonts
    _draw_meter(surface, small, world, size)
    if show_sight:
        _draw_sight(surface, world, camera, size)
    _draw_facing(surface, world, camera, size)
    bars = awareness_anchors(world, camera, size)
    # The exit's label keeps clear of the guards' bars (both matter when a guard is
    # near the window's edge on the exit's side).
    _draw_exit_pointer(surface, small, world, camera, size,
                       avoid=[awareness_rect(x, y, world.guard_state_names[g] != "patrol")
                              for g, x, y in bars])
    _draw_awareness(surface, big, world, bars)
    _draw_corner_text(surface, small, world, size, view, fps, extra)
    _draw_use_prompt(surface, small, world, size)
    _draw_messages(surface, fonts, world, size, message, error, paused, banner, leave)


def _draw_meter(surface, small, world, size) -> None:
    """Light meter (bottom left): the player's exposure, with the see-threshold tick."""
    import pygame

    T = world.tuning
    frac = light_meter_fraction(world.exposure, T)
    bx, by, bw, bh = meter_bar_rect(size)
    pygame.draw.rect(surface, (0, 0, 0, 150), (bx - 4, by - 24, bw + 8, bh + 30), border_radius=4)
    pygame.draw.rect(surface, (40, 40, 40, 220), (bx, by, bw, bh))
    lit = meter_lit_width(frac)
    col = (int(60 + 195 * frac), int(60 + 170 * frac), int(40 + 60 * frac), 240)
    pygame.draw.rect(surface, col, (bx, by, lit, bh))
    pygame.draw.line(surface, (255, 80, 60, 255), (bx + bw // 2, by - 3), (bx + bw // 2, by + bh + 3), 2)
    label = f"light {frac:.2f}   {world.stance_name}" + ("  (noise!)" if world.player_noise else "")
    surface.blit(small.render(label, True, (230, 230, 230)), (bx, by - 21))
    seen = small.render("| seen", True, (255, 120, 100))   # what the tick at 0.5 means
    surface.blit(seen, (bx + bw - seen.get_width(), by - 21))


def _draw_sight(surface, world, camera, size) -> None:
    """What each guard can see, as a faint outline on the floor (toggle: V)."""
    import pygame

    G = len(world.guard_pos)
    for g in range(G):
        poly = sight_outline(world, g)
        px, front = project(np.column_stack([poly[:, 0], np.full(len(poly), 0.03), poly[:, 1]]),
                            camera, size)
        if front.all():
            a = float(world.awareness[g])
            pygame.draw.lines(surface, (*_meter_colour(a), 120), False,
                              [(int(x), int(y)) for x, y in px], 2)


def _draw_facing(surface, world, camera, size) -> None:
    """Facing: a wedge on the floor in front of each guard."""
    import pygame

    G = len(world.guard_pos)
    if G:
        hd = np.asarray(world.guard_heading, float)
        fwd = np.column_stack([np.cos(hd), np.sin(hd)])
        side = np.column_stack([-fwd[:, 1], fwd[:, 0]])
        gp = np.asarray(world.guard_pos, float)
        tip, l, r = gp + 1.1 * fwd, gp + 0.45 * fwd + 0.3 * side, gp + 0.45 * fwd - 0.3 * side
        tri = np.stack([tip, l, r], axis=1).reshape(-1, 2)
        px, front = project(np.column_stack([tri[:, 0], np.full(len(tri), 0.03), tri[:, 1]]), camera, size)
        px, front = px.reshape(G, 3, 2), front.reshape(G, 3)
        for g in range(G):
            if front[g].all():
                pts = [(int(x), int(y)) for x, y in px[g]]
                pygame.draw.polygon(surface, (255, 235, 180, 200), pts)
                pygame.draw.polygon(surface, (60, 20, 10, 230), pts, 1)


def _draw_exit_pointer(surface, small, world, camera, size, avoid=()) -> None:
    """The exit: a pointer at the window's edge while it is off screen, its label placed
    clear of the rectangles ``avoid`` (:func:`place_label`)."""
    import pygame

    ex = (np.asarray(world.level.exit_min, float) + np.asarray(world.level.exit_max, float)) / 2
    ptr = exit_pointer(world.level.exit_min, world.level.exit_max, world.player_pos, camera, size)
    if ptr is not None:
        x, y, ang = ptr
        c, s_ = np.cos(ang), np.sin(ang)
        tri = [(x + 16 * c, y + 16 * s_), (x - 10 * c - 9 * s_, y - 10 * s_ + 9 * c),
               (x - 10 * c + 9 * s_, y - 10 * s_ - 9 * c)]
        pygame.draw.polygon(surface, (60, 220, 100, 235), [(int(a), int(b)) for a, b in tri])
        dist = float(np.hypot(*(ex - world.player_pos)))
        t = small.render(f"EXIT {dist:.0f} m", True, (150, 255, 170))
        _blit_backed(surface, t, place_label((x, y, ang), t.get_size(), size, avoid))


PLATE = 6   # px of dark plate around a label (_blit_backed)


def _overlaps(a, b) -> bool:
    return a[0] < b[0] + b[2] and b[0] < a[0] + a[2] and a[1] < b[1] + b[3] and b[1] < a[1] + a[3]


def place_label(pointer, text_size, size, avoid=()) -> tuple[int, int]:
    """Top-left corner of an off-screen pointer's label.

    Parameters
    ----------
    pointer : (x, y, angle)
        From :func:`offscreen_pointer`: the arrow's spot on the border and its direction.
    text_size : (w, h)
        The label's size in pixels.
    size : (w, h)
        The window.
    avoid : sequence of (x, y, w, h)
        Rectangles the label (with its plate) must not cover, such as guards' awareness
        bars.

    Returns
    -------
    (int, int)
        Inside the window: behind the arrow (towards the centre) where that is clear,
        else the nearest clear spot slid along the window's edge; behind the arrow if no
        spot within reach is clear.
    """
    x, y, ang = pointer
    tw, th = text_size
    w, h = size
    # plain floats (float64, the same operations as numpy's arrays of two: the same
    # spots), since this runs every frame the exit is off screen
    c, s_ = math.cos(ang), math.sin(ang)
    bx, by = x - 34 * c - tw / 2, y - 26 * s_ - th / 2
    sx, sy = -s_ * (th + 2 * PLATE), c * (th + 2 * PLATE)   # along the edge the arrow sits on
    spots = [(bx, by)] + [(bx + k * sign * sx, by + k * sign * sy)
                          for k in range(1, 7) for sign in (1, -1)]
    lo_x, hi_x, lo_y, hi_y = 4 + PLATE, w - tw - 4 - PLATE, 4, h - th - 4
    inside = [(int(min(max(px, lo_x), hi_x)), int(min(max(py, lo_y), hi_y))) for px, py in spots]
    for tx, ty in inside:
        plate = (tx - PLATE, ty - 2, tw + 2 * PLATE, th + 4)
        if not any(_overlaps(plate, r) for r in avoid):
            return tx, ty
    return inside[0]


def awareness_anchors(world, camera, size) -> list[tuple[int, int, int]]:
    """(guard, x, y) of every awareness bar on screen: the guard's head projected."""
    G = len(world.guard_pos)
    w, h = size
    if not G:
        return []
    heads = np.column_stack([world.guard_pos[:, 0], np.full(G, 2.15), world.guard_pos[:, 1]])
    px, front = project(heads, camera, size)
    return [(g, int(px[g, 0]), int(px[g, 1])) for g in range(G)
            if front[g] and -50 <= px[g, 0] <= w + 50 and -50 <= px[g, 1] <= h + 50]


def awareness_rect(x: int, y: int, marked: bool) -> tuple[int, int, int, int]:
    """The screen rectangle a bar at (x, y) covers, with the state mark above it when
    ``marked`` (a guard not patrolling)."""
    top = y - 9 - (34 if marked else 0)
    return (x - 27, top, 54, y + 3 - top)


def _draw_awareness(surface, big, world, anchors) -> None:
    """Guards' awareness bars and state marks above their heads (``anchors``:
    :func:`awareness_anchors`)."""
    import pygame

    for g, x, y in anchors:
        a = float(world.awareness[g])
        pygame.draw.rect(surface, (0, 0, 0, 170), (x - 26, y - 8, 52, 10))
        pygame.draw.rect(surface, (200, 200, 200, 140), (x - 27, y - 9, 54, 12), 1)
        pygame.draw.rect(surface, (*_meter_colour(a), 255), (x - 25, y - 7, int(50 * a), 8))
        state = world.guard_state_names[g]
        if state != "patrol":
            mark = {"suspicious": "?", "alert": "!", "returning": "..."}[state]
            t = big.render(mark, True, _meter_colour(a if state != "alert" else 1.0))
            surface.blit(t, (x - t.get_width() // 2, y - 12 - t.get_height()))


def _draw_corner_text(surface, small, world, size, view, fps, extra) -> None:
    """Timer (top right), level, view, fps and the replay line (top left)."""
    w, h = size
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


ERROR_LINES = 8   # lines of a reload error shown (after wrapping)
MESSAGE_TOP = 84  # px: a message's top, below the exit marker at the top edge


def _draw_messages(surface, fonts, world, size, message, error, paused, banner=True,
                   leave="quit") -> None:
    """Caught / escaped (``banner``) / paused or a message (centre), a reload error (top left)."""
    import pygame

    w, h = size
    small, big = fonts
    lines = []
    status = world.status if banner else None
    if status == "caught":
        lines = [("CAUGHT", (240, 80, 60)), (f"R to restart, Esc to {leave}", (230, 230, 230))]
    elif status == "escaped":
        lines = [("ESCAPED", (120, 230, 120)),
                 (f"in {world.time:.1f} s - R to play again", (230, 230, 230))]
    elif paused:
        lines = [("PAUSED", (230, 230, 230)),
                 (f"Esc to {leave}, any other key to resume", (230, 230, 230))]
        if message:   # said while paused (M's "sound off"): under the pause, not after it
            lines.append((message, (250, 235, 170)))
    wrap = None
    if message and not lines:
        # A briefing is a sentence: broken to the window's width (two lines of the big
        # font at most, else the small font) rather than cut at both edges.
        from umbra.game.view.levelmap import wrap_text

        wrap = wrap_text(big, message, w - 60)
        if len(wrap) > 2:
            wrap = wrap_text(small, message, w - 60)
        lines = [(part, (230, 230, 230)) for part in wrap]
    # The camera keeps the player at the centre: an end's banner sits below it, so the
    # caught run's sight line (guard to player) stays in view.
    # A message (a briefing as the level starts) and the pause sit above the player,
    # under the exit marker, so the player and the guards near it stay in view.
    y = int(h * 0.68) if world.status in ("caught", "escaped") else \
        max(MESSAGE_TOP, int(h * 0.16)) if wrap or paused else h // 2 - 40
    for i, (text, colour) in enumerate(lines):
        font = (big if len(wrap) <= 2 else small) if wrap else big if i == 0 else small
        r = font.render(text, True, colour)
        box = pygame.Rect(w // 2 - r.get_width() // 2 - 10, y - 4, r.get_width() + 20, r.get_height() + 8)
        pygame.draw.rect(surface, (0, 0, 0, 160), box, border_radius=6)
        surface.blit(r, (w // 2 - r.get_width() // 2, y))
        y += r.get_height() + 14
    if error:
        from umbra.game.view.levelmap import wrap_text

        # Wrapped to the window (a reload error names a file path and a field).
        wrapped = [part for line in error.splitlines() for part in wrap_text(small, line, w - 32)]
        for i, line in enumerate(wrapped[:ERROR_LINES]):
            r = small.render(line, True, (255, 120, 100))
            pygame.draw.rect(surface, (0, 0, 0, 190), (10, 40 + i * 20, r.get_width() + 12, 20))
            surface.blit(r, (16, 42 + i * 20))


class HudLayer:
    """The HUD Surface on screen, and the debug views (shaders/hud.vert, hud.frag).

    Parameters
    ----------
    ctx : moderngl.Context
    size : (int, int)
        Window size.
    tiled : bool
        True (the game): through :class:`umbra.game.view.overlay.TiledOverlay`, which
        re-uploads only the tiles whose pixels changed and blends only the tiles that
        hold anything. False: the whole Surface converted, uploaded and blended at
        window size every frame (the path before; ``bench/frame.py fixed`` compares).
    direct : bool
        With ``tiled``: the Surface is whole tiles large and read in place
        (``TiledOverlay(direct=True)``); False copies it each frame (the way before).
    """

    def __init__(self, ctx, size, tiled: bool = True, direct: bool = True):
        import pygame

        from umbra.engine.gl.shaders import program

        self.ctx = ctx
        self.prog = program(ctx, "hud.vert", "hud.frag")
        self.vao = ctx.vertex_array(self.prog, [])
        self.texture = None
        self.surface = None
        self.overlay = None
        if tiled:
            from umbra.game.view.overlay import TiledOverlay

            self.overlay = TiledOverlay(ctx, size, direct=direct)
        self.fonts = (pygame.font.Font(None, 24), pygame.font.Font(None, 44))
        self.resize(size)

    def resize(self, size):
        import moderngl
        import pygame

        if self.surface is not None and self.size == tuple(int(v) for v in size):
            return
        if self.texture is not None:
            self.texture.release()
            self.texture = None
        self.size = tuple(int(v) for v in size)
        if self.overlay is not None:
            # whole tiles (the overlay reads it in place); the HUD draws in self.size
            self.overlay.resize(self.size)
            self.surface = pygame.Surface(self.overlay.surface_size(self.size), pygame.SRCALPHA, 32)
        else:
            self.surface = pygame.Surface(self.size, pygame.SRCALPHA, 32)
            self.texture = self.ctx.texture(self.size, 4)
            self.texture.filter = (moderngl.NEAREST, moderngl.NEAREST)  # 1:1 pixels, no blur

    def release(self) -> None:
        """Free the texture and program (the window may live on: the game's menu)."""
        if self.texture is not None:
            self.texture.release()
            self.texture = None
        self.vao.release()
        self.prog.release()

    def _quad(self, texture, mode: int, scale: float = 1.0) -> None:
        import moderngl

        if mode == 0:
            self.prog["u_shift"].value = 0
        texture.use(location=0)
        self.prog["u_hud"].value = 0
        self.prog["u_mode"].value = mode
        self.prog["u_scale"].value = scale
        self.vao.render(moderngl.TRIANGLE_STRIP, vertices=4)

    def show_view(self, fbo, texture, name: str, effects: bool = False) -> None:
        """Draw a debug buffer full-screen, mapped for the eye (grey, normals, HDR).

        ``effects``: the buffer is the reduced pipeline's effects values (AO, volumetric
        rgb), so the volumetric view shows their last three channels, not AO in red."""
        import moderngl

        fbo.use()
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
        mode, scale = VIEW_DISPLAY.get(name, (0, 1.0))
        if name == "albedo" and texture.dtype == "f4":   # RenderSettings.albedo_in_depth
            mode = 4
        self.prog["u_shift"].value = int(effects and name == "volumetric")
        self._quad(texture, mode, scale)

    def draw(self, fbo):
        """Blend the HUD Surface over ``fbo``."""
        import moderngl
        import pygame

        if self.overlay is not None:
            self.overlay.draw(self.surface, fbo)
            return
        # Bottom row first: GL textures start at the bottom, Surfaces at the top.
        self.texture.write(pygame.image.tobytes(self.surface, "RGBA", True))
        fbo.use()
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        self.ctx.enable(moderngl.BLEND)
        self.ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        self._quad(self.texture, 0)
        self.ctx.disable(moderngl.BLEND)

"""Top-down map of a level, drawn with pygame into an off-screen surface (no window).

What a designer sees: the floor with a 1 m grid, walls and boxes with their names,
mesh footprints (the polygons collision uses: :func:`mesh_outlines`), the exit, the player
start, every guard's patrol route with walking direction arrows, every lamp's switch with
a line to its lamp, and the floor footprint of every spotlight's lit volume (lamps as the
level starts them): the summed
irradiance ``exposure * visibility`` (shadows of boxes included) sampled on a floor grid,
drawn as a warm overlay whose opacity follows the irradiance, outlined where it crosses
the level's ``see_threshold``. Guards' lights are shown at their first patrol point
facing the second (no sweep). A legend and a scale bar sit on the right.

Screen orientation: x grows to the right and z grows downward, which is the true view
from above (y up, right-handed).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from umbra.game.level.outline import convex_outline
from umbra.game.level.walkgrid import BLOCK_HEIGHT, mesh_footprints
from umbra.game.view.mapfield import (
    LIGHT_COLOR,
    THRESHOLD_COLOR,
    light_overlay,
    threshold_outline,
)

PANEL_W = 250           # legend panel width (px)
MIN_H = 492             # minimum image height (px), so the legend always fits

BACKGROUND = (24, 26, 30)
EXIT_COLOR = (46, 196, 96)
START_COLOR = (70, 150, 255)
LAMP_COLOR = (255, 214, 64)
LAMP_OFF_COLOR = (96, 100, 116)    # a lamp that is off when the level starts
SWITCH_LINK_COLOR = (200, 190, 140)
TEXT = (235, 235, 235)
TEXT_DARK = (20, 20, 20)
GUARD_COLORS = [(235, 64, 64), (230, 80, 200), (255, 140, 30), (160, 100, 255),
                (240, 230, 60), (60, 220, 220), (255, 110, 140), (150, 230, 90)]


def default_scale(level) -> float:
    """Pixels per metre that fit the level in about 1000 x 800 px (8..64 px/m)."""
    size = np.asarray(level.world_max, float) - np.asarray(level.world_min, float)
    return float(np.clip(math.floor(min(1000.0 / size[0], 800.0 / size[1])), 8.0, 64.0))


def _margin(scale: float) -> int:
    return int(max(30, round(0.8 * scale)))


def map_size(level, scale: float) -> tuple[int, int]:
    """Size (w, h) in pixels of the map of ``level`` at ``scale`` px/m."""
    size = np.asarray(level.world_max, float) - np.asarray(level.world_min, float)
    m = _margin(scale)
    w = int(math.ceil(size[0] * scale)) + 2 * m + PANEL_W
    h = max(int(math.ceil(size[1] * scale)) + 2 * m, MIN_H)
    return w, h


def world_to_px(level, scale: float, xz) -> np.ndarray:
    """Pixel coordinates (…, 2) float of floor points (…, 2)."""
    xz = np.asarray(xz, float)
    return (xz - np.asarray(level.world_min, float)) * scale + _margin(scale)


def import_pygame():
    # Surfaces, fonts and image.save need no video driver, so the map never touches
    # SDL_VIDEODRIVER: setting it here would leak into a later window in the same process.
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    import pygame

    if not pygame.font.get_init():
        pygame.font.init()
    return pygame


def _rgb(c) -> tuple[int, int, int]:
    c = np.clip(np.asarray(c, float), 0.0, 1.0)
    return tuple(int(round(v * 255)) for v in c)


def _shade(c, f) -> tuple[int, int, int]:
    return tuple(int(max(0, min(255, v * f))) for v in c)


def _arrow(pg, surf, color, a, b, size):
    """Arrowhead at b pointing from a to b."""
    d = np.asarray(b, float) - np.asarray(a, float)
    n = np.linalg.norm(d)
    if n < 1e-9:
        return
    d /= n
    perp = np.array([-d[1], d[0]])
    tip = np.asarray(b, float)
    base = tip - d * size
    pg.draw.polygon(surf, color, [tuple(tip), tuple(base + perp * size * 0.55),
                                  tuple(base - perp * size * 0.55)])


def draw_text(surf, font, s, pos, color=TEXT, center=False, shadow=True):
    img = font.render(s, True, color)
    r = img.get_rect()
    if center:
        r.center = (int(pos[0]), int(pos[1]))
    else:
        r.topleft = (int(pos[0]), int(pos[1]))
    if shadow:
        sh = font.render(s, True, (0, 0, 0))
        surf.blit(sh, r.move(1, 1))
    surf.blit(img, r)
    return r


def mesh_outlines(level) -> list:
    """``(mesh, polygon (K, 2), blocks)`` for every mesh, as the map draws it.

    A mesh in the walker's way is drawn as its footprint
    (:func:`umbra.game.level.walkgrid.mesh_footprints`: the polygon the walk grid, the
    loader's checks and the player's collision use); one wholly above (or below) the
    blocking band as the outline of all of it, unfilled, as overhead boxes are."""
    out = []
    for mi in level.meshes:
        fps = mesh_footprints([mi])   # [] for a mesh with nothing in the blocking band
        if fps:
            out.append((mi, fps[0].polygon, True))
        else:
            out.append((mi, convex_outline(np.asarray(mi.vertices)[:, [0, 2]]), False))
    return out


def render_map(level, scale: float | None = None):
    """Draw ``level`` from above; returns a ``pygame.Surface`` of :func:`map_size`."""
    pg = import_pygame()
    if scale is None:
        scale = default_scale(level)
    scale = float(scale)
    W, H = map_size(level, scale)
    m = _margin(scale)
    lo = np.asarray(level.world_min, float)
    hi = np.asarray(level.world_max, float)
    w_px = int(math.ceil((hi[0] - lo[0]) * scale))
    h_px = int(math.ceil((hi[1] - lo[1]) * scale))
    surf = pg.Surface((W, H))
    surf.fill(BACKGROUND)
    font = pg.font.Font(None, max(14, min(22, int(scale * 0.55) + 8)))
    small = pg.font.Font(None, 16)
    big = pg.font.Font(None, 30)

    def px(p):
        q = world_to_px(level, scale, p)
        return (float(q[0]), float(q[1]))

    map_clip = pg.Rect(0, 0, W - PANEL_W, H)
    surf.set_clip(map_clip)

    _draw_floor(pg, surf, level, px, m, w_px, h_px)

    # Light footprints.
    overlay, above, shape = light_overlay(pg, level, scale, w_px, h_px)
    surf.blit(overlay, (m, m))
    surf.blit(threshold_outline(pg, above, shape, w_px, h_px), (m, m))

    _draw_exit(pg, surf, level, px, font)
    _draw_boxes(pg, surf, level, px, small)
    _draw_meshes(pg, surf, level, px, small)
    _draw_lamps(pg, surf, level, px, small, scale)
    _draw_guards(pg, surf, level, px, small, scale)
    _draw_start(pg, surf, level, px, small, scale)

    # World border.
    pg.draw.rect(surf, (120, 120, 130), pg.Rect(m - 1, m - 1, w_px + 2, h_px + 2), 1)

    surf.set_clip(None)
    _legend(pg, surf, big, small, level, scale, W, H)
    _scale_bar(pg, surf, small, scale, W - PANEL_W + 14, H - 16)
    return surf


def _draw_floor(pg, surf, level, px, m, w_px, h_px) -> None:
    """Floor and its metre grid."""
    lo = np.asarray(level.world_min, float)
    hi = np.asarray(level.world_max, float)
    # Floor, dimmed: unlit floor must read as dark so the light footprints stand out.
    floor = _shade(_rgb(level.floor_color), 0.42)
    pg.draw.rect(surf, floor, pg.Rect(m, m, w_px, h_px))
    grid1, grid5 = _shade(floor, 1.18), _shade(floor, 1.45)
    for x in range(int(math.ceil(lo[0])), int(math.floor(hi[0])) + 1):
        X = px((x, lo[1]))[0]
        pg.draw.line(surf, grid5 if x % 5 == 0 else grid1, (X, m), (X, m + h_px - 1))
    for z in range(int(math.ceil(lo[1])), int(math.floor(hi[1])) + 1):
        Z = px((lo[0], z))[1]
        pg.draw.line(surf, grid5 if z % 5 == 0 else grid1, (m, Z), (m + w_px - 1, Z))


def _draw_exit(pg, surf, level, px, font) -> None:
    """The exit zone, labelled."""
    # Exit (opaque: it must stay readable under a lamp). None in a level with errors
    # (umbra.game.view.errormap draws what parsed).
    if level.exit_min is not None:
        ex0, ex1 = px(level.exit_min), px(level.exit_max)
        exit_rect = pg.Rect(round(ex0[0]), round(ex0[1]), max(1, round(ex1[0] - ex0[0])),
                            max(1, round(ex1[1] - ex0[1])))
        pg.draw.rect(surf, EXIT_COLOR, exit_rect)
        pg.draw.rect(surf, _shade(EXIT_COLOR, 0.55), exit_rect, 2)
        lbl = font.render("EXIT", True, TEXT_DARK)
        if lbl.get_width() < exit_rect.width - 2 and lbl.get_height() < exit_rect.height - 2:
            surf.blit(lbl, lbl.get_rect(center=exit_rect.center))


def _draw_boxes(pg, surf, level, px, small) -> None:
    """The boxes, by height."""
    # Boxes: blocking ones filled; overhead ones (walked under) only outlined.
    for b in sorted(level.boxes, key=lambda b: float(b.max[1])):
        p0, p1 = px((b.min[0], b.min[2])), px((b.max[0], b.max[2]))
        r = pg.Rect(round(p0[0]), round(p0[1]), max(1, round(p1[0] - p0[0])),
                    max(1, round(p1[1] - p0[1])))
        col = _rgb(b.color)
        if float(b.min[1]) >= BLOCK_HEIGHT:
            pg.draw.rect(surf, _shade(col, 1.3), r, 1)
            continue
        # Brighter for taller boxes so height reads at a glance.
        f = 0.75 + 0.35 * min(float(b.max[1]) / 3.0, 1.0)
        pg.draw.rect(surf, _shade(col, f), r)
        pg.draw.rect(surf, _shade(col, 0.45), r, 1)
        _box_label(pg, surf, small, b.name, float(b.max[1]), r)


def _draw_meshes(pg, surf, level, px, small) -> None:
    """The meshes' footprints: the polygon collision uses (overhead ones outlined)."""
    for mi, hull, blocks in mesh_outlines(level):
        pts = [px(q) for q in hull]
        col = _rgb(mi.color)
        if blocks:
            pg.draw.polygon(surf, col, pts)
            pg.draw.polygon(surf, _shade(col, 0.45), pts, 2)
        else:
            pg.draw.polygon(surf, _shade(col, 1.3), pts, 1)
        c = px(hull.mean(axis=0))
        draw_text(surf, small, mi.name, (c[0], c[1]), center=True)



def _draw_guards(pg, surf, level, px, small, scale) -> None:
    """The guards' routes, directions and starts."""
    # Guards' routes.
    for gi, g in enumerate(level.guards):
        col = GUARD_COLORS[gi % len(GUARD_COLORS)]
        pts = [px(q) for q in g.patrol]
        loop = g.mode == "loop" and len(pts) > 2
        segs = list(zip(pts[:-1], pts[1:])) + ([(pts[-1], pts[0])] if loop else [])
        for a, b in segs:
            pg.draw.line(surf, _shade(col, 0.35), a, b, 5)
            pg.draw.line(surf, col, a, b, 2)
        asz = max(7.0, 0.3 * scale)
        for a, b in segs:
            a_, b_ = np.asarray(a), np.asarray(b)
            if np.linalg.norm(b_ - a_) < 3 * asz:
                continue
            mid = (a_ + b_) / 2
            dirv = (b_ - a_) / np.linalg.norm(b_ - a_)
            if g.mode == "pingpong":
                q1, q2 = a_ + (b_ - a_) / 3, a_ + 2 * (b_ - a_) / 3
                perp = np.array([-dirv[1], dirv[0]]) * 4
                _arrow(pg, surf, col, q1 + perp - dirv, q1 + perp + dirv * asz * 0.5, asz)
                _arrow(pg, surf, col, q2 - perp + dirv, q2 - perp - dirv * asz * 0.5, asz)
            else:
                _arrow(pg, surf, col, mid - dirv, mid + dirv * asz * 0.5, asz)
        for k, q in enumerate(pts):
            pg.draw.circle(surf, col, q, 3)
            if k > 0:
                draw_text(surf, small, str(k), (q[0] + 5, q[1] - 14), color=col)
        # Guard at its start, with its heading.
        p0 = np.asarray(pts[0])
        rad = max(5.0, 0.3 * scale)
        pg.draw.circle(surf, (0, 0, 0), p0, rad + 2)
        pg.draw.circle(surf, col, p0, rad)
        d = np.asarray(pts[1]) - p0
        if np.linalg.norm(d) > 0:
            tip = p0 + d / np.linalg.norm(d) * (rad + max(8.0, 0.5 * scale))
            pg.draw.line(surf, (255, 255, 255), p0, tuple(tip), 2)
        draw_text(surf, small, f"{g.name} {g.speed:g} m/s", (p0[0] + rad + 3, p0[1] + 3), color=col)


def _draw_start(pg, surf, level, px, small, scale) -> None:
    """The player's start."""
    # Player start (None in a level with errors).
    if level.player_start is not None:
        ps = px(level.player_start)
        rad = max(5.0, 0.3 * scale)
        pg.draw.circle(surf, (0, 0, 0), ps, rad + 2)
        pg.draw.circle(surf, START_COLOR, ps, rad)
        draw_text(surf, small, "START", (ps[0] + rad + 3, ps[1] - 6), color=START_COLOR)


def _draw_lamps(pg, surf, level, px, small, scale) -> None:
    """Lamps (a disc, its aim as a line; dimmed while off at the start) and their switches
    (a square plate joined to its lamp by a thin line)."""
    for lamp in level.lamps:
        lt = lamp.light
        col = LAMP_COLOR if lamp.on else LAMP_OFF_COLOR
        c = px((lt.position[0], lt.position[2]))
        if lamp.switch is not None:
            s = px(lamp.switch)
            pg.draw.line(surf, (0, 0, 0), s, c, 3)
            pg.draw.line(surf, SWITCH_LINK_COLOR, s, c, 1)
            half = max(4, round(0.18 * scale))
            plate = pg.Rect(round(s[0]) - half, round(s[1]) - half, 2 * half, 2 * half)
            pg.draw.rect(surf, (0, 0, 0), plate.inflate(4, 4))
            pg.draw.rect(surf, col, plate)
        d = np.array([lt.direction[0], lt.direction[2]])
        if np.linalg.norm(d) > 1e-6:
            tip = np.asarray(c) + d / np.linalg.norm(d) * max(10.0, 0.8 * scale)
            pg.draw.line(surf, col, c, tuple(tip), 2)
        pg.draw.circle(surf, (0, 0, 0), c, 7)
        pg.draw.circle(surf, col, c, 5)
        label = lamp.name + ("" if lamp.on else " (off)")
        draw_text(surf, small, label, (c[0] + 8, c[1] + 4), color=col)


def _box_label(pg, surf, font, name, height, r):
    text = font.render(name, True, TEXT_DARK)
    sub = font.render(f"h {height:g}", True, TEXT_DARK)
    if text.get_width() <= r.width - 4 and text.get_height() <= r.height - 2:
        if text.get_height() + sub.get_height() <= r.height - 2 and sub.get_width() <= r.width - 4:
            surf.blit(text, text.get_rect(midbottom=r.center))
            surf.blit(sub, sub.get_rect(midtop=r.center))
        else:
            surf.blit(text, text.get_rect(center=r.center))
    elif text.get_width() <= r.height - 4 and text.get_height() <= r.width - 2:
        rot = pg.transform.rotate(text, 90)
        surf.blit(rot, rot.get_rect(center=r.center))


def _scale_bar(pg, surf, font, scale, x0, y0):
    # The largest "nice" length that fits the legend panel.
    for metres in (50, 20, 10, 5, 2, 1):
        if metres * scale <= PANEL_W - 40:
            break
    L = int(round(metres * scale))
    pg.draw.line(surf, TEXT, (x0, y0), (x0 + L, y0), 2)
    for x in (x0, x0 + L):
        pg.draw.line(surf, TEXT, (x, y0 - 5), (x, y0 + 3), 2)
    img = font.render(f"{metres} m", True, TEXT)
    surf.blit(img, img.get_rect(midbottom=(x0 + L / 2, y0 - 2)))


def wrap_text(font, text: str, width: int) -> list[str]:
    """``text`` broken into lines no wider than ``width`` pixels in ``font``: at spaces,
    and inside a word (a long file path) where one word alone is too wide."""
    lines, cur = [], ""
    for word in text.split():
        t = (cur + " " + word).strip()
        if font.size(t)[0] <= width:
            cur = t
            continue
        if cur:
            lines.append(cur)
        cur = word
        while len(cur) > 1 and font.size(cur)[0] > width:
            k = len(cur) - 1
            while k > 1 and font.size(cur[:k])[0] > width:
                k -= 1
            lines.append(cur[:k])
            cur = cur[k:]
    if cur:
        lines.append(cur)
    return lines




def _legend(pg, surf, big, small, level, scale, W, H):
    x0 = W - PANEL_W
    pg.draw.rect(surf, (36, 38, 44), pg.Rect(x0, 0, PANEL_W, H))
    pg.draw.line(surf, (80, 80, 90), (x0, 0), (x0, H))
    x, y = x0 + 12, 12
    draw_text(surf, big, level.name, (x, y))
    y += 30
    for line in wrap_text(small, level.description, PANEL_W - 24)[:4]:
        draw_text(surf, small, line, (x, y), color=(190, 190, 190), shadow=False)
        y += 15
    size = np.asarray(level.world_max) - np.asarray(level.world_min)
    draw_text(surf, small, f"{size[0]:g} x {size[1]:g} m, {scale:.3g} px/m", (x, y),
          color=(160, 160, 160), shadow=False)
    y += 22

    def row(draw, label):
        nonlocal y
        draw(pg.Rect(x, y, 26, 14))
        draw_text(surf, small, label, (x + 36, y + 1), shadow=False)
        y += 21

    floor = _shade(_rgb(level.floor_color), 0.42)
    row(lambda r: pg.draw.rect(surf, floor, r), "floor in darkness")
    def light_swatch(r):
        for i in range(r.width):
            a = (i + 1) / r.width
            c = tuple(int(f * (1 - a) + l * a) for f, l in zip(floor, LIGHT_COLOR))
            pg.draw.line(surf, c, (r.x + i, r.y), (r.x + i, r.bottom - 1))
    row(light_swatch, "lit floor (opacity ~ light)")
    row(lambda r: pg.draw.rect(surf, THRESHOLD_COLOR, r, 2),
        f"edge of 'seen' light (>= {level.tuning.see_threshold:g})")
    row(lambda r: (pg.draw.rect(surf, (140, 100, 60), r), pg.draw.rect(surf, (60, 45, 25), r, 1)),
        "box / wall (name, height m)")
    row(lambda r: pg.draw.rect(surf, (170, 170, 180), r, 1), f"overhead (bottom >= {BLOCK_HEIGHT:g} m)")
    row(lambda r: pg.draw.polygon(surf, (150, 150, 150), [r.midtop, r.bottomright, r.bottomleft]),
        "mesh footprint")
    row(lambda r: pg.draw.rect(surf, EXIT_COLOR, r), "exit zone")
    row(lambda r: pg.draw.circle(surf, START_COLOR, r.center, 6), "player start")
    row(lambda r: (pg.draw.circle(surf, (0, 0, 0), r.center, 7), pg.draw.circle(surf, LAMP_COLOR, r.center, 5)),
        "lamp (line: aim)")
    row(lambda r: (pg.draw.line(surf, SWITCH_LINK_COLOR, r.midleft, r.midright, 1),
                   pg.draw.rect(surf, (0, 0, 0), pg.Rect(r.x - 1, r.y + 1, 12, 12)),
                   pg.draw.rect(surf, LAMP_COLOR, pg.Rect(r.x + 1, r.y + 3, 8, 8)),
                   pg.draw.circle(surf, LAMP_OFF_COLOR, (r.right - 4, r.centery), 5)),
        "switch -> its lamp (grey: off)")
    def guard_swatch(r):
        pg.draw.line(surf, GUARD_COLORS[0], r.midleft, r.midright, 2)
        _arrow(pg, surf, GUARD_COLORS[0], r.midleft, (r.right, r.centery), 8)
    row(guard_swatch, "patrol route, walking direction")
    row(lambda r: (pg.draw.circle(surf, GUARD_COLORS[0], r.center, 6),
                   pg.draw.line(surf, (255, 255, 255), r.center, (r.right + 2, r.centery), 2)),
        "guard start, light at 1st point")
    y += 6
    draw_text(surf, small, "view from above: x ->, z down", (x, y), color=(160, 160, 160), shadow=False)
    y += 18
    for gi, g in enumerate(level.guards[:8]):
        col = GUARD_COLORS[gi % len(GUARD_COLORS)]
        draw_text(surf, small, f"{g.name}: {g.mode}, {g.speed:g} m/s", (x, y), color=col, shadow=False)
        y += 15
    if len(level.guards) > 8:
        draw_text(surf, small, f"... and {len(level.guards) - 8} more guards", (x, y), shadow=False)


def save_map(level, out, scale: float | None = None) -> tuple[int, int]:
    """Render and save the map as PNG at ``out``; returns its size (w, h)."""
    pg = import_pygame()
    surf = render_map(level, scale)
    out = Path(out)
    if out.parent and not out.parent.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
    pg.image.save(surf, str(out))
    return surf.get_size()

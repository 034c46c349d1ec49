"""The editor's map: the level map (or error map) of the last change, and on top of it
the coverage overlay, the walk grid, the selection with its handles, a box being
dragged out, the planner's route. pygame is imported inside functions.

The base is :func:`umbra.game.view.levelmap.render_map` of the valid level, or
:func:`umbra.game.view.errormap.render_error_map` of an invalid one (errors marked in
red and numbered as in the panel), without its legend; :class:`MapView` maps floor
metres to window pixels the same way.
"""

from __future__ import annotations

import math

import numpy as np

from umbra.game.view.editor import scene

SELECT = (90, 200, 255)
HANDLE = (255, 255, 255)
REMOVE = (255, 80, 80)
NEW_BOX = (120, 255, 160)
ROUTE = (80, 255, 120)
SEEN = np.array([255, 40, 200])    # coverage: magenta, opacity ~ share of the cycle
HANDLE_PX = 5


class MapView:
    """Floor metres <-> window pixels of the map drawn at ``scale`` px/m.

    ``drawn`` is the level the base map was drawn from (its world may be widened to
    hold error marks); the map's top-left corner is at window pixel ``offset``."""

    def __init__(self, drawn, scale: float, offset=(0, 0)):
        from umbra.game.view.levelmap import world_to_px

        self.drawn, self.scale = drawn, float(scale)
        self.origin = np.asarray(drawn.world_min, float)
        self.margin = world_to_px(drawn, scale, drawn.world_min) + np.asarray(offset, float)

    def to_px(self, xz) -> np.ndarray:
        return (np.asarray(xz, float) - self.origin) * self.scale + self.margin

    def to_world(self, px) -> np.ndarray:
        return (np.asarray(px, float) - self.margin) / self.scale + self.origin

    def tol(self, px: float = 8.0) -> float:
        """A hit radius of ``px`` pixels, in metres."""
        return px / self.scale


def fit_scale(doc_world, area) -> float:
    """Pixels per metre that fit the world rectangle into ``area`` (w, h) px, with the
    level map's margin (8..80 px/m)."""
    size = np.maximum(np.asarray(doc_world[1]) - np.asarray(doc_world[0]), 1.0)
    s = float(min(area[0] / (size[0] + 2.0), area[1] / (size[1] + 2.0)))
    return float(np.clip(math.floor(s), 8.0, 80.0))


def base_map(validation, path, scale: float):
    """(surface without the legend, drawn level) of the current validation."""
    from umbra.game.level import LevelError
    from umbra.game.view.errormap import drawn_level, render_error_map
    from umbra.game.view.levelmap import PANEL_W, render_map

    if validation.ok:
        surf, drawn = render_map(validation.level, scale), validation.level
    else:
        err = LevelError(validation.errors, path, validation.places, validation.partial)
        drawn = drawn_level(validation.partial, validation.places, path)
        surf = render_error_map(err, scale, path)
    from umbra.game.view.levelmap import map_size

    w, h = map_size(drawn, scale)
    return surf.subsurface((0, 0, w - PANEL_W, min(h, surf.get_height()))).copy(), drawn


def coverage_surface(cov, view: MapView, stance: str, size):
    """The overlay: each cell tinted by the share of the cycle a guard sees it."""
    import pygame

    share = cov.share[stance]
    nz, nx = share.shape
    rgba = np.zeros((nz, nx, 4), np.uint8)
    s = np.nan_to_num(share, nan=0.0)
    rgba[..., :3] = SEEN
    rgba[..., 3] = np.where(s > 0, 50 + 150 * s, 0).astype(np.uint8)
    img = pygame.image.frombuffer(np.ascontiguousarray(rgba).tobytes(), (nx, nz), "RGBA")
    px = max(1, int(round(cov.cell * view.scale)))
    img = pygame.transform.scale(img, (nx * px, nz * px))
    out = pygame.Surface(size, pygame.SRCALPHA)
    out.blit(img, tuple(int(round(v)) for v in view.to_px(cov.origin)))
    return out


def walk_surface(cov, view: MapView, size):
    """The guards' walk grid: where a walker's centre cannot stand, shaded grey."""
    import pygame

    blocked = ~cov.grid_free
    gz, gx = blocked.shape
    rgba = np.zeros((gz, gx, 4), np.uint8)
    rgba[..., :3] = 210
    rgba[..., 3] = np.where(blocked, 120, 0).astype(np.uint8)
    img = pygame.image.frombuffer(np.ascontiguousarray(rgba).tobytes(), (gx, gz), "RGBA")
    w = max(1, int(round(gx * cov.grid_cell * view.scale)))
    h = max(1, int(round(gz * cov.grid_cell * view.scale)))
    out = pygame.Surface(size, pygame.SRCALPHA)
    out.blit(pygame.transform.scale(img, (w, h)),
             tuple(int(round(v)) for v in view.to_px(cov.grid_origin)))
    return out


def _rect(view, lo, hi):
    import pygame

    a, b = view.to_px(lo), view.to_px(hi)
    lo_, hi_ = np.minimum(a, b), np.maximum(a, b)
    return pygame.Rect(int(round(lo_[0])), int(round(lo_[1])), max(1, int(round(hi_[0] - lo_[0]))),
                       max(1, int(round(hi_[1] - lo_[1]))))


def _handle(surf, p, color=HANDLE):
    import pygame

    r = pygame.Rect(0, 0, 2 * HANDLE_PX, 2 * HANDLE_PX)
    r.center = (int(p[0]), int(p[1]))
    pygame.draw.rect(surf, (0, 0, 0), r.inflate(2, 2))
    pygame.draw.rect(surf, color, r)


def draw_selection(surf, view: MapView, tools) -> None:
    """The selected object outlined live (as the document now is) and its handles."""
    import pygame

    doc, s = tools.doc, tools.selection
    if s is not None:
        if s.kind == "box":
            for i, lo, hi in scene.boxes(doc):
                if i == s.index:
                    pygame.draw.rect(surf, SELECT, _rect(view, lo[[0, 2]], hi[[0, 2]]), 2)
        elif s.kind == "exit" and scene.exit_rect(doc) is not None:
            pygame.draw.rect(surf, SELECT, _rect(view, *scene.exit_rect(doc)), 2)
        elif s.kind == "start" and scene.start(doc) is not None:
            pygame.draw.circle(surf, SELECT, view.to_px(scene.start(doc)), 10, 2)
        elif s.kind == "mesh":
            for i, p, _ in scene.meshes(doc):
                if i == s.index:
                    pygame.draw.circle(surf, SELECT, view.to_px(p[[0, 2]]), 10, 2)
        elif s.kind == "lamp":
            _draw_lamp(surf, view, tools)
        elif s.kind == "guard":
            _draw_guard(surf, view, tools)
    for pk, p in tools.handles():
        if pk.kind not in ("guard", "lamp"):
            _handle(surf, view.to_px(p))
    if tools.new_box is not None:
        pygame.draw.rect(surf, NEW_BOX, _rect(view, *tools.new_box), 2)


def _draw_lamp(surf, view, tools) -> None:
    import pygame

    for lamp in scene.lamps(tools.doc):
        if lamp.index != tools.selection.index:
            continue
        c = view.to_px(lamp.position[[0, 2]])
        pygame.draw.circle(surf, SELECT, c, 10, 2)
        h = lamp.handles()
        aim = view.to_px(lamp.floor_aim())
        pygame.draw.line(surf, SELECT, c, aim, 1)
        for k in ("outer", "inner"):
            pygame.draw.line(surf, SELECT, aim, view.to_px(h[k]), 1)
        pygame.draw.circle(surf, SELECT, c, max(2, int(lamp.range * view.scale)), 1)
        colors = {"aim": HANDLE, "outer": (255, 200, 60), "inner": (255, 240, 160),
                  "range": (160, 200, 255)}
        for k in ("outer", "inner"):   # the cone's edges across the aim, as circles
            r = float(np.hypot(*(view.to_px(h[k]) - aim)))
            pygame.draw.circle(surf, colors[k], aim, max(2, int(r)), 1)
        for k, p in h.items():
            _handle(surf, view.to_px(p), colors[k])


def _draw_guard(surf, view, tools) -> None:
    import pygame

    s = tools.selection
    for i, pts, mode in scene.guards(tools.doc):
        if i != s.index:
            continue
        px = [view.to_px(p) for p in pts]
        if len(px) > 1:
            pygame.draw.lines(surf, SELECT, mode == "loop" and len(px) > 2, px, 2)
        font = pygame.font.Font(None, 18)
        for k, p in enumerate(px):
            on = s.part == "point" and s.sub == k
            pygame.draw.circle(surf, (255, 255, 255) if on else SELECT, p, 7 if on else 5)
            img = font.render(str(k), True, (255, 255, 255))
            surf.blit(img, (p[0] - 14, p[1] + 4))
            x = view.to_px(pts[k] + tools.remove_offset)
            pygame.draw.circle(surf, REMOVE, x, 6)
            d = 3
            pygame.draw.line(surf, (255, 255, 255), (x[0] - d, x[1] - d), (x[0] + d, x[1] + d), 2)
            pygame.draw.line(surf, (255, 255, 255), (x[0] - d, x[1] + d), (x[0] + d, x[1] - d), 2)


def draw_route(surf, view: MapView, route, won: bool) -> None:
    import pygame

    pts = [view.to_px(p) for p in np.asarray(route, float)[::3]]
    if len(pts) > 1:
        pygame.draw.lines(surf, (0, 0, 0), False, pts, 5)
        pygame.draw.lines(surf, ROUTE if won else (255, 120, 60), False, pts, 2)


def draw_mesh_failures(surf, view: MapView, doc, validation, known=None) -> None:
    """A mesh that did not load, drawn as its bounding box (its floor footprint from the
    last time it loaded in this session; a square ``scale`` metres wide at its position
    when it never did), dashed red, with the error."""
    import pygame

    known = known or {}
    for i, p, scale in scene.meshes(doc):
        if not any(f"mesh[{i}]" in m for m in validation.errors):
            continue
        poly = known.get(doc.get("mesh", i, "name"))
        if poly is None:
            half = 0.5 * max(scale, 0.2)
            poly = np.array([[-half, -half], [half, -half], [half, half], [-half, half]]) + p[[0, 2]]
        pts = [view.to_px(q) for q in poly]
        for a, b in zip(pts, pts[1:] + pts[:1]):
            n = max(1, int(np.hypot(*(b - a)) // 6))
            for k in range(0, n, 2):
                pygame.draw.line(surf, REMOVE, a + (b - a) * k / n, a + (b - a) * min(k + 1, n) / n, 2)
        font = pygame.font.Font(None, 18)
        low = max(pts, key=lambda q: q[1])
        surf.blit(font.render(f"mesh[{i}]: failed to load (see the errors)", True, REMOVE),
                  (min(q[0] for q in pts), low[1] + 3))

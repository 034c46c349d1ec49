"""The level map of a level with errors: what parsed, each error's place marked in red.

``umbra level map`` and ``umbra level watch`` draw a broken level with this instead of
refusing it: :func:`umbra.game.view.levelmap.render_map` draws the elements that passed their
checks (``LevelError.partial``), then every error with a place (``LevelError.places``:
a point, a patrol segment, a box's or zone's rectangle) gets a red mark and its number,
and a side panel lists every message with the same numbers (errors without a place,
such as a wrong type, are listed with no mark). A place outside the declared world
widens the drawn floor so the mark is on the image; the declared world keeps its outline.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from umbra.game.level.limits import MAX_WORLD_SIZE
from umbra.game.level.model import Level, read_only

ERROR_PANEL_W = 420     # px: the error list
ERROR_COLOR = (255, 40, 40)
ERROR_BG = (52, 24, 26)
PANEL_TEXT = (240, 225, 225)


def _place_points(place) -> np.ndarray:
    kind, data = place
    if kind == "point":
        return np.array([data], float)
    return np.array(data, float).reshape(-1, 2)


def drawn_level(partial: Level | None, places, path=None) -> Level:
    """The level to draw: ``partial`` with its world widened to hold every place.

    With nothing parsed (a TOML syntax error), an empty 10 m x 10 m floor."""
    if partial is None:
        partial = Level(path=Path(path or "level.toml"), name=Path(path or "level").stem,
                        description="", world_min=read_only([0.0, 0.0]), world_max=read_only([10.0, 10.0]),
                        floor_color=read_only([0.45, 0.44, 0.42]), ambient=0.05, boxes=(),
                        meshes=(), lamps=(), player_start=None, exit_min=None, exit_max=None,
                        guards=())
    pts = [_place_points(p) for p in places if p is not None]
    lo = np.asarray(partial.world_min, float)
    hi = np.asarray(partial.world_max, float)
    if pts:
        allp = np.vstack(pts)
        lo2 = np.minimum(lo, allp.min(axis=0) - 1.0)
        hi2 = np.maximum(hi, allp.max(axis=0) + 1.0)
        # A place far away (a typo of 1e5) must not make a giant image: clamp.
        lo2 = np.maximum(lo2, hi - MAX_WORLD_SIZE)
        hi2 = np.minimum(hi2, lo2 + MAX_WORLD_SIZE)
        if (lo2 != lo).any() or (hi2 != hi).any():
            return dataclasses.replace(partial, world_min=read_only(lo2), world_max=read_only(hi2))
    return partial


def _mark_place(pg, surf, level, scale: float, place):
    """Draw one error's place (a point, a segment or a rectangle) in red on ``surf``;
    returns where its number goes (None for an unknown kind)."""
    from umbra.game.view.levelmap import world_to_px

    kind, data = place
    label_at = None
    if kind == "point":
        c = world_to_px(level, scale, data)
        c = (float(c[0]), float(c[1]))
        r = max(8.0, 0.35 * scale)
        pg.draw.circle(surf, (255, 255, 255), c, r + 2, 5)
        pg.draw.circle(surf, ERROR_COLOR, c, r, 3)
        d = r * 0.7
        pg.draw.line(surf, ERROR_COLOR, (c[0] - d, c[1] - d), (c[0] + d, c[1] + d), 2)
        pg.draw.line(surf, ERROR_COLOR, (c[0] - d, c[1] + d), (c[0] + d, c[1] - d), 2)
        label_at = (c[0] + r + 2, c[1] - r - 14)
    elif kind == "segment":
        a, b = (world_to_px(level, scale, q) for q in data)
        # White under red: stands apart from a red guard's route.
        pg.draw.line(surf, (255, 255, 255), tuple(a), tuple(b), 9)
        pg.draw.line(surf, ERROR_COLOR, tuple(a), tuple(b), 5)
        m = (a + b) / 2
        label_at = (float(m[0]) + 6, float(m[1]) - 18)
    elif kind == "rect":
        a, b = (world_to_px(level, scale, q) for q in data)
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        rect = pg.Rect(round(lo[0]) - 2, round(lo[1]) - 2, max(1, round(hi[0] - lo[0])) + 4,
                       max(1, round(hi[1] - lo[1])) + 4)
        pg.draw.rect(surf, (255, 255, 255), rect.inflate(4, 4), 2)
        pg.draw.rect(surf, ERROR_COLOR, rect, 3)
        label_at = (rect.right + 3, rect.top - 16)
    return label_at


def render_error_map(error, scale: float | None = None, path=None):
    """Draw a :class:`~umbra.game.level.LevelError` on the map; returns a ``pygame.Surface``.

    Parameters
    ----------
    error : umbra.game.level.LevelError
        Its ``partial`` (may be None), ``places`` and ``errors``.
    scale : float, optional
        Pixels per metre (default: fit about 1000 px, as the plain map).
    path : path-like, optional
        The level file, for the title when nothing parsed.
    """
    from umbra.game.view.levelmap import import_pygame, draw_text, wrap_text, default_scale, render_map, world_to_px

    pg = import_pygame()
    places = list(error.places)
    level = drawn_level(error.partial, places, path or error.path)
    if scale is None:
        scale = default_scale(level)
    base = render_map(level, scale)
    W, H = base.get_size()
    small = pg.font.Font(None, 17)
    big = pg.font.Font(None, 28)
    prefix = f"{error.path}: " if error.path is not None else ""
    messages = [m[len(prefix):] if prefix and m.startswith(prefix) else m for m in error.errors]
    # Panel height: every message wrapped.
    wrapped = [wrap_text(small, f"{k + 1}. {m}", ERROR_PANEL_W - 24) or [""]
               for k, m in enumerate(messages)]
    need = 50 + sum(15 * len(w) + 6 for w in wrapped)
    surf = pg.Surface((W + ERROR_PANEL_W, max(H, need)))
    surf.fill((24, 26, 30))
    surf.blit(base, (0, 0))

    # The declared world, when the drawn floor was widened.
    if error.partial is not None and level is not error.partial:
        a = world_to_px(level, scale, error.partial.world_min)
        b = world_to_px(level, scale, error.partial.world_max)
        pg.draw.rect(surf, (255, 255, 255), pg.Rect(round(a[0]), round(a[1]),
                                                     max(1, round(b[0] - a[0])),
                                                     max(1, round(b[1] - a[1]))), 1)

    from umbra.game.view.levelmap import PANEL_W
    surf.set_clip(pg.Rect(0, 0, W - PANEL_W, H))
    for k, place in enumerate(places):
        if place is None:
            continue
        label_at = _mark_place(pg, surf, level, scale, place)
        if label_at is not None:
            draw_text(surf, big, str(k + 1), label_at, color=ERROR_COLOR)
    surf.set_clip(None)

    _error_list(pg, surf, W, big, small, wrapped, places)
    return surf


def _error_list(pg, surf, x0: int, big, small, wrapped, places) -> None:
    """The numbered error list in the panel right of ``x0`` (red where marked)."""
    from umbra.game.view.levelmap import draw_text

    pg.draw.rect(surf, ERROR_BG, pg.Rect(x0, 0, ERROR_PANEL_W, surf.get_height()))
    pg.draw.line(surf, ERROR_COLOR, (x0, 0), (x0, surf.get_height()), 2)
    n = len(wrapped)
    draw_text(surf, big, f"{n} error{'s' * (n != 1)}", (x0 + 12, 12), color=ERROR_COLOR)
    draw_text(surf, small, "red: marked on the map with its number", (x0 + 140, 20),
              color=(200, 170, 170), shadow=False)
    y = 44
    for k, lines in enumerate(wrapped):
        col = ERROR_COLOR if places[k] is not None else PANEL_TEXT
        for line in lines:
            draw_text(surf, small, line, (x0 + 12, y), color=col, shadow=False)
            y += 15
        y += 6


def save_error_map(error, out, scale: float | None = None, path=None) -> tuple[int, int]:
    """Render the error map of ``error`` and save it as PNG; returns its size (w, h)."""
    from umbra.game.view.levelmap import import_pygame

    pg = import_pygame()
    surf = render_error_map(error, scale, path)
    pg.image.save(surf, str(out))
    return surf.get_size()


def error_map_size(level: Level, scale: float) -> tuple[int, int]:
    """Width and minimum height (px) of an error map of the drawn ``level``."""
    from umbra.game.view.levelmap import map_size

    w, h = map_size(level, scale)
    return w + ERROR_PANEL_W, h


__all__ = ["render_error_map", "save_error_map", "drawn_level", "error_map_size",
           "ERROR_COLOR", "ERROR_PANEL_W"]

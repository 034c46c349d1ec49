"""Who saw you, from where: the catching guard's line of sight drawn when you are caught.

While the end of a caught run holds on screen, a red line runs from the guard's eye
to the player with the guard's name and the distance, so the player learns why; the
results screen repeats it in words (:func:`caught_line`).
"""

from __future__ import annotations

import numpy as np

from umbra.game.view.camera import project


def catcher(world) -> int:
    """Index of the guard that raised the alarm (ALERT), or -1."""
    states = world.guard_state_names
    for g, s in enumerate(states):
        if s == "alert":
            return g
    return -1


def caught_line(world, g: int) -> str:
    """'<guard> saw you from <d> m' for guard ``g``."""
    d = float(np.hypot(*(np.asarray(world.guard_pos[g]) - world.player_pos)))
    return f"{world.level.guards[g].name} saw you from {d:.1f} m"


def sight_ends(world, camera, size) -> np.ndarray | None:
    """Screen pixels (2, 2) of the catching guard's eye and the player's centre, or None
    (not caught, no catcher, or an end behind the camera)."""
    g = catcher(world)
    if world.status != "caught" or g < 0:
        return None
    eye_h = world.tuning.guard_eye_height
    a = [world.guard_pos[g, 0], eye_h, world.guard_pos[g, 1]]
    b = [world.player_pos[0], 0.9, world.player_pos[1]]
    px, front = project(np.array([a, b], float), camera, size)
    return px if front.all() else None


def draw_caught(surface, font, world, camera, size) -> bool:
    """Draw the catching guard's sight line (eye to the player's centre); False if none."""
    import pygame

    ends = sight_ends(world, camera, size)
    if ends is None:
        return False
    g = catcher(world)
    (x0, y0), (x1, y1) = ends
    pygame.draw.line(surface, (255, 60, 40, 235), (int(x0), int(y0)), (int(x1), int(y1)), 4)
    pygame.draw.circle(surface, (255, 60, 40, 235), (int(x0), int(y0)), 9, 3)
    text = font.render(caught_line(world, g), True, (255, 140, 120))
    bx, by, bw, bh = label_box(ends, text.get_size(), size)
    pygame.draw.rect(surface, (0, 0, 0, 170), (bx, by, bw, bh), border_radius=4)
    surface.blit(text, (bx + 6, by + 2))
    return True


def label_box(ends, text_size, size) -> tuple[int, int, int, int]:
    """The sight line's label backing (x, y, w, h) in pixels: the text centred above the
    guard's eye, kept inside the window."""
    tw, th = text_size
    tx = int(np.clip(ends[0][0] - tw / 2, 8, size[0] - tw - 8))
    ty = int(np.clip(ends[0][1] - 60, 8, size[1] - 30))
    return tx - 6, ty - 2, tw + 12, th + 4


def keep_in_view(world, camera, size, font) -> np.ndarray | None:
    """Screen points (N, 2) the results panel must leave uncovered after a caught run:
    the sight line sampled along its length and the corners and middle of its label
    (:func:`label_box`); None when no sight line is drawn."""
    ends = sight_ends(world, camera, size)
    if ends is None:
        return None
    line = np.linspace(ends[0], ends[1], 17)
    bx, by, bw, bh = label_box(ends, font.size(caught_line(world, catcher(world))), size)
    gx, gy = np.meshgrid(np.linspace(bx, bx + bw, 5), np.linspace(by, by + bh, 3))
    return np.vstack([line, np.column_stack([gx.ravel(), gy.ravel()])])

"""Noise you can see: a ring spreading on the floor to the radius guards hear it at.

Each noise event (:class:`umbra.game.view.events.Event` of kind ``noise``) starts a
ring at the player's feet; over :data:`SPREAD_SECONDS` of game time it grows to the
event's ``radius`` (the level's ``tuning.noise_radius``, the number the world's noise
rule tests guards against), then fades. Game time, not wall time: a paused game holds
its rings, and a scripted run draws the same rings every time. Drawn into the HUD
surface as the floor circle's projection; pure numpy but for the drawing call.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from umbra.game.view.camera import project

SPREAD_SECONDS = 0.6    # the ring reaches the hearing radius this long after the noise
FADE_SECONDS = 0.5      # then fades out over this long
SEGMENTS = 64
RING_COLOUR = (255, 190, 90)


@dataclass
class NoiseRings:
    """The rings alive now: (x, z, radius, game time of the noise)."""

    rings: list = field(default_factory=list)

    def add(self, pos, radius: float, t: float) -> None:
        self.rings.append((float(pos[0]), float(pos[1]), float(radius), float(t)))

    def alive(self, t: float) -> list[tuple[float, float, float, float]]:
        """(x, z, current radius, alpha 0..1) of each ring at game time ``t``; drops dead ones."""
        self.rings = [r for r in self.rings if t - r[3] < SPREAD_SECONDS + FADE_SECONDS]
        out = []
        for x, z, radius, t0 in self.rings:
            age = max(0.0, t - t0)
            grow = min(1.0, age / SPREAD_SECONDS)
            # Ease out: fast at first, settling on the hearing radius.
            r = radius * (1.0 - (1.0 - grow) ** 2)
            alpha = 1.0 if age <= SPREAD_SECONDS else max(0.0, 1.0 - (age - SPREAD_SECONDS) / FADE_SECONDS)
            out.append((x, z, r, alpha))
        return out

    def clear(self) -> None:
        self.rings = []


def ring_points(x: float, z: float, r: float, segments: int = SEGMENTS) -> np.ndarray:
    """(segments + 1, 3) points of the circle of radius ``r`` round (x, z), just above the floor."""
    a = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    return np.column_stack([x + r * np.cos(a), np.full(segments + 1, 0.03), z + r * np.sin(a)])


def draw_rings(surface, rings: NoiseRings, t: float, camera, size) -> int:
    """Draw the rings alive at game time ``t``; returns how many were drawn."""
    import pygame

    n = 0
    for x, z, r, alpha in rings.alive(t):
        if r <= 0.05:
            continue
        px, front = project(ring_points(x, z, r), camera, size)
        # The part behind the camera (a camera pulled in near a wall) is left out: draw
        # each run of points in front of it.
        drawn = False
        for run in _runs(front):
            if len(run) >= 2:
                pts = [(int(px[i, 0]), int(px[i, 1])) for i in run]
                pygame.draw.lines(surface, (*RING_COLOUR, int(230 * alpha)), False, pts, 3)
                drawn = True
        n += drawn
    return n


def _runs(mask) -> list[list[int]]:
    """Index runs where ``mask`` is True, in order."""
    out, cur = [], []
    for i, m in enumerate(mask):
        if m:
            cur.append(i)
        elif cur:
            out.append(cur)
            cur = []
    return out + ([cur] if cur else [])

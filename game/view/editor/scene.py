"""What the editor can pick and drag, read straight from the document.

The loader's :class:`~umbra.game.level.Level` leaves out elements with errors and
renumbers the rest, so the editor picks from the document itself: every ``[[box]]``,
lamp, guard and mesh whose coordinates are numbers, under its index in the file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def _vec(v, n):
    if isinstance(v, list) and len(v) == n and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v):
        return np.array(v, float)
    return None


AIM_OFFSET = 0.6   # m: the aim handle's distance from a lamp aimed straight down


@dataclass(frozen=True)
class LampShape:
    """A lamp as the map handles it (degrees, as in the file)."""

    index: int
    position: np.ndarray        # (3,)
    direction: np.ndarray       # (3,) unit, from `direction` or `target`
    outer: float
    inner: float
    range: float
    aim_key: str                # 'direction' or 'target'
    switch: np.ndarray | None = None   # (2,) the lamp switch's floor point, if it has one

    def floor_aim(self) -> np.ndarray:
        """Where the axis meets the floor (or its end at ``range`` if it never does)."""
        p, d = self.position, self.direction
        t = -p[1] / d[1] if d[1] < -1e-6 else self.range
        return (p + d * min(t, max(self.range, 1e-3) * 4))[[0, 2]]

    def side(self) -> np.ndarray:
        """A unit floor vector across the aim (x when the lamp points straight down)."""
        h = self.direction[[0, 2]]
        n = float(np.hypot(*h))
        return np.array([1.0, 0.0]) if n < 1e-6 else np.array([-h[1], h[0]]) / n

    def ahead(self) -> np.ndarray:
        h = self.direction[[0, 2]]
        n = float(np.hypot(*h))
        return np.array([1.0, 0.0]) if n < 1e-6 else h / n

    def handles(self) -> dict:
        """Floor points of the lamp's handles: 'aim', 'outer', 'inner', 'range', and
        'switch' where the lamp has a switch."""
        aim = self.floor_aim()
        reach = float(np.linalg.norm(self.position - np.array([aim[0], 0.0, aim[1]])))
        xz = self.position[[0, 2]]
        # Straight down the aim is under the lamp itself: its handle sits beside it
        # (dragging moves the aim by the mouse's motion, so the offset never jumps).
        shown = aim if np.hypot(*(aim - xz)) > AIM_OFFSET else aim + self.side() * AIM_OFFSET
        out = {"aim": shown,
               "outer": aim + self.side() * reach * math.tan(math.radians(min(self.outer, 80))),
               "inner": aim - self.side() * reach * math.tan(math.radians(min(self.inner, 80))),
               "range": xz - self.ahead() * self.range}
        if self.switch is not None:
            out["switch"] = self.switch
        return out


def boxes(doc) -> list:
    """``(index, min (3,), max (3,))`` of every box with numeric corners."""
    out = []
    for i in range(doc.count("box")):
        lo, hi = _vec(doc.get("box", i, "min"), 3), _vec(doc.get("box", i, "max"), 3)
        if lo is not None and hi is not None:
            out.append((i, lo, hi))
    return out


def start(doc):
    return _vec(doc.get("player", "start"), 2)


def exit_rect(doc):
    lo, hi = _vec(doc.get("exit", "min"), 2), _vec(doc.get("exit", "max"), 2)
    return None if lo is None or hi is None else (lo, hi)


def world_rect(doc):
    lo, hi = _vec(doc.get("world", "min"), 2), _vec(doc.get("world", "max"), 2)
    return None if lo is None or hi is None else (lo, hi)


def guards(doc) -> list:
    """``(index, points (K, 2), mode)`` of every guard whose patrol is numeric points."""
    out = []
    for i in range(doc.count("guard")):
        pts = doc.get("guard", i, "patrol")
        if isinstance(pts, list) and pts:
            vs = [_vec(p, 2) for p in pts]
            if all(v is not None for v in vs):
                out.append((i, np.array(vs), doc.get("guard", i, "mode", default="loop")))
    return out


def lamps(doc) -> list:
    """A :class:`LampShape` per lamp with a numeric position and aim."""
    out = []
    for i in range(doc.count("lamp")):
        p = _vec(doc.get("lamp", i, "position"), 3)
        if p is None:
            continue
        key = "target" if doc.get("lamp", i, "target") is not None else "direction"
        v = _vec(doc.get("lamp", i, key), 3)
        if v is None:
            continue
        d = v - p if key == "target" else v
        n = float(np.linalg.norm(d))
        if n < 1e-9:
            continue
        outer = doc.get("lamp", i, "outer_angle", default=30.0)
        inner = doc.get("lamp", i, "inner_angle", default=None)
        rng = doc.get("lamp", i, "range", default=5.0)
        if not all(isinstance(x, (int, float)) for x in (outer, rng)):
            continue
        inner = 0.75 * outer if not isinstance(inner, (int, float)) else inner
        out.append(LampShape(i, p, d / n, float(outer), float(inner), float(rng), key,
                             _vec(doc.get("lamp", i, "switch"), 2)))
    return out


def meshes(doc) -> list:
    """``(index, position (3,), scale)`` of every mesh with a numeric position."""
    out = []
    for i in range(doc.count("mesh")):
        p = _vec(doc.get("mesh", i, "position"), 3)
        s = doc.get("mesh", i, "scale", default=1.0)
        if p is not None:
            out.append((i, p, float(s) if isinstance(s, (int, float)) else 1.0))
    return out

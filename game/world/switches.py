"""Lamp switches: which switch the player can reach, and the lamps' on/off states.

A lamp of the level may have a switch (``Level.switch_points``, the lamps'
``Level.switch_lamps``); the player works the one nearest to its centre among those
within ``tuning.use_radius`` (ties: the earlier lamp in file order). This module holds
that choice, shared by the rules, the HUD prompt and the scripted policies, and
:func:`lamps_on_of`, the lamp states every reader of light takes from a world.
"""

from __future__ import annotations

import numpy as np

from umbra.game.level.model import Level


def switch_in_reach(level: Level, player_xz) -> int:
    """The lamp (index in file order) whose switch the player at ``player_xz`` can work.

    Parameters
    ----------
    level : Level
    player_xz : array_like, shape (2,)
        The player's floor position.

    Returns
    -------
    int
        The lamp with the nearest switch within ``level.tuning.use_radius`` of the
        player (the first such lamp on a tie), or -1 when none is in reach.
    """
    pts = level.switch_points
    if len(pts) == 0:
        return -1
    d2 = ((pts - np.asarray(player_xz, float).reshape(1, 2)) ** 2).sum(axis=1)
    k = int(np.argmin(d2))   # argmin takes the first of equal distances
    r = float(level.tuning.use_radius)
    return int(level.switch_lamps[k]) if d2[k] <= r * r else -1


def lamps_on_of(world) -> np.ndarray:
    """(L,) bool: each lamp's state in ``world`` (its ``lamps_on``), in file order.

    A world without lamp states (``lamps_on`` absent) has every lamp as the level
    starts it."""
    on = getattr(world, "lamps_on", None)
    return world.level.lamps_on_at_start if on is None else np.asarray(on, bool)


WITNESS_HEIGHT = 0.05
"""Height (m) of the points a guard looks at to tell whether a lamp is lit: its switch
plate and its lit floor spot (just above the floor, so no floor-level face hides them)."""


def lamp_spot(light) -> np.ndarray:
    """(3,) the floor spot a lamp lights: where its axis meets the floor within its
    range, else the point of its axis half its range out (a lamp aimed up or level)."""
    p = np.asarray(light.position, float)
    d = np.asarray(light.direction, float)
    d = d / np.linalg.norm(d)
    if d[1] < 0:
        t = -p[1] / d[1]
        if t <= light.range:
            return np.array([p[0] + t * d[0], 0.0, p[2] + t * d[2]])
    return p + 0.5 * float(light.range) * d


def witness_points(level: Level) -> np.ndarray:
    """(L, 2, 3): per lamp (file order) its switch and its lit spot, at
    :data:`WITNESS_HEIGHT`; a guard that sees either of a dark lamp that should be lit
    notices it. Rows of lamps without a switch repeat the spot (they are never dark)."""
    out = np.zeros((len(level.lamps), 2, 3))
    for i, lamp in enumerate(level.lamps):
        spot = lamp_spot(lamp.light)
        sw = spot[[0, 2]] if lamp.switch is None else np.asarray(lamp.switch, float)
        out[i, 0] = (sw[0], WITNESS_HEIGHT, sw[1])
        out[i, 1] = (spot[0], WITNESS_HEIGHT, spot[2])
    return out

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

"""The campaign's difficulty number: how long the careful way through a level takes.

:func:`difficulty` is the planner's escape time in game seconds (seed 0;
:func:`umbra.game.agents.planner.plan_escape` sneaks, waits for guards to turn and is
never perceived). It grows with every guard to slip past and every wait a safe route
needs, so it orders the levels from the short, forgiving ones to the long, crowded
ones; ``levels/campaign.toml`` stores it per level, ``umbra level list`` prints it, and
``tests/test_campaign.py`` measures it again and checks the order. No GL here.
"""

from __future__ import annotations

import math

from umbra.game.sim.episodes import run_episode

MEASURE_SECONDS = 180.0
"""Game seconds the planner is given; a level it cannot escape in them scores inf."""


def difficulty(level_path, seed: int = 0) -> float:
    """The planner's escape time (s, rounded to 0.01) on ``level_path``; inf if it fails."""
    r = run_episode(level_path, "planner", seed=seed, max_seconds=MEASURE_SECONDS)
    return round(float(r.time), 2) if r.status == "escaped" else math.inf

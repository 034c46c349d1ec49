"""Agents that play a level: the stop-and-go planner and the scripted policies.

:mod:`umbra.game.agents.planner` searches the pure world for an escape (or a capture) and
returns replayable inputs; :mod:`umbra.game.agents.scripted` holds the named policies of
headless episodes (planner, idle, random, rush, capture), each ``policy(world) ->
Inputs``. Imports :mod:`umbra.game.world` and :mod:`umbra.game.level` only: no GL.
"""

from umbra.game.agents.planner import Plan, plan_capture, plan_escape
from umbra.game.agents.scripted import POLICIES, make_policy

__all__ = ["POLICIES", "Plan", "make_policy", "plan_capture", "plan_escape"]

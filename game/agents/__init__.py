"""Agents that play a level: the stop-and-go planner and the scripted policies.

:mod:`game.agents.planner` searches the pure world for an escape (or a capture) and
returns replayable inputs; :mod:`game.agents.scripted` holds the named policies of
headless episodes (planner, idle, random, rush, capture), each ``policy(world) ->
Inputs``. Imports :mod:`game.world` and :mod:`game.level` only: no GL.
"""

from game.agents.planner import Plan, plan_capture, plan_escape
from game.agents.scripted import POLICIES, make_policy

__all__ = ["POLICIES", "Plan", "make_policy", "plan_capture", "plan_escape"]

"""The ``switcher`` scripted policy: work every lamp switch, then head for the exit.

For a level designer to watch guards react to dark lamps in a headless run
(``umbra sim LEVEL --policy switcher``): the player walks the walk grid's shortest path
to each switch in file order, presses use once there (a single step, then releases it
while the switch is worked), and when every switch is done walks to the exit. It pays
no attention to the guards.
"""

from __future__ import annotations

import numpy as np

from umbra.game.agents.planner import exit_centre, towards
from umbra.game.world.arena import Arena
from umbra.game.world.lamps import BUSY_EPS
from umbra.game.world.player import IDLE, Inputs
from umbra.game.world.state import World
from umbra.game.world.switches import switch_in_reach

REACH = 0.2
"""A waypoint closer than this (m) counts as reached."""


class Switcher:
    """``policy(world) -> Inputs``: each switch in turn, then the exit (one per episode)."""

    def __init__(self, arena: Arena):
        self.arena = arena
        level = arena.level
        self.goals = [np.asarray(level.lamps[i].switch, float) for i in level.switch_lamps]
        self.lamps = [int(i) for i in level.switch_lamps]
        self.goals.append(exit_centre(arena))
        self.k = 0          # index of the goal walked to
        self.path = None
        self.wp = 0
        self.pressed = False

    def _route(self, pos) -> None:
        p = self.arena.paths.path(pos, self.goals[self.k])
        self.path = np.zeros((0, 2)) if p is None else p
        self.wp = 0

    def __call__(self, world: World) -> Inputs:
        pos = world.player_pos
        at_switch = self.k < len(self.lamps)
        if at_switch and switch_in_reach(world.level, pos) == self.lamps[self.k]:
            if not self.pressed:
                self.pressed = True
                return Inputs(use=True)
            if world.player_busy > BUSY_EPS:
                return IDLE
            self.k, self.path, self.pressed = self.k + 1, None, False
        if self.path is None:
            self._route(pos)
        while self.wp < len(self.path) - 1 and np.hypot(*(self.path[self.wp] - pos)) < REACH:
            self.wp += 1
        if not len(self.path):
            return towards(pos, self.goals[self.k])
        return towards(pos, self.path[self.wp])

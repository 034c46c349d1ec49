"""What happened in one game step, for the ear and the eye: footsteps, noise, guards
turning suspicious or raising the alarm, sightings, the end; and a run's statistics.

:func:`step_events` compares the world before and after a step (pure, no pygame), so
the sounds (:mod:`umbra.game.view.sound`), the noise rings
(:mod:`umbra.game.view.noise_ring`) and the results screen's numbers
(:class:`RunStats`) all read the very steps the world took.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from umbra.game.world.guards import ALERT, SUSPICIOUS

STRIDE = {"sneak": 0.55, "walk": 0.8, "sprint": 1.25}
"""Metres between footsteps per stance (the walk cycle: one step per stride)."""

NOISE_EVERY = 0.35
"""Seconds between noise events while the player keeps making noise (one per stride
at sprint speed, 4.5 m/s x 0.35 s ~ 1.25 m)."""


@dataclass(frozen=True)
class Event:
    """``kind`` at floor point ``pos`` (x, z); ``guard`` is the guard's index or -1.

    Kinds: ``footstep`` (``stance`` set), ``noise`` (``radius``: how far guards hear
    it), ``suspicious``, ``alert``, ``seen``, ``escaped``, ``caught``.
    """

    kind: str
    pos: tuple[float, float]
    guard: int = -1
    stance: str = ""
    radius: float = 0.0


@dataclass
class StepWatch:
    """Turns consecutive worlds into :class:`Event` lists; keeps the stride phase."""

    walked: float = 0.0        # metres since the last footstep
    last_noise: float = -1e9   # game time of the last noise event

    def events(self, prev, world) -> list[Event]:
        """What happened between ``prev`` and ``world`` (one step)."""
        out: list[Event] = []
        pos = (float(world.player_pos[0]), float(world.player_pos[1]))
        stance = world.stance_name
        self.walked += float(np.hypot(*(np.asarray(world.player_pos) - prev.player_pos)))
        if self.walked >= STRIDE.get(stance, 0.8):
            self.walked = 0.0
            out.append(Event("footstep", pos, stance=stance))
        if world.player_noise and (not prev.player_noise or world.time - self.last_noise >= NOISE_EVERY):
            self.last_noise = float(world.time)
            # The radius the rule hears it at: the level's tuning, as the step reads it.
            out.append(Event("noise", pos, radius=float(world.tuning.noise_radius)))
        for g in range(len(world.guard_pos)):
            gpos = (float(world.guard_pos[g, 0]), float(world.guard_pos[g, 1]))
            was, now = int(prev.guard_state[g]), int(world.guard_state[g])
            if now != was and now in (SUSPICIOUS, ALERT):
                out.append(Event("suspicious" if now == SUSPICIOUS else "alert", gpos, guard=g))
            if world.guard_sees[g] and not prev.guard_sees[g]:
                out.append(Event("seen", gpos, guard=g))
        for k in np.flatnonzero(np.asarray(world.lamps_on) != np.asarray(prev.lamps_on)):
            # A lamp switched (by the player or a guard relighting it): heard at its switch.
            lamp = world.level.lamps[int(k)]
            at = lamp.switch if lamp.switch is not None else np.asarray(lamp.light.position)[[0, 2]]
            out.append(Event("switch", (float(at[0]), float(at[1]))))
        if world.status != prev.status and world.status in ("escaped", "caught"):
            out.append(Event(world.status, pos))
        return out


@dataclass
class RunStats:
    """The numbers of one run for the results screen.

    ``times_seen`` counts sightings as :class:`umbra.game.sim.EpisodeResult` does (a guard
    starting to perceive the player); ``peak_light`` is the highest light meter reading
    (:attr:`World.exposure`); ``noises`` the noise events (:data:`NOISE_EVERY` apart
    while sprinting on)."""

    times_seen: int = 0
    peak_light: float = 0.0
    noises: int = 0
    footsteps: int = 0
    caught_by: int = -1
    caught_from: tuple | None = None      # (guard x, z) when the alarm was raised
    events: list = field(default_factory=list)

    def add(self, world, events) -> None:
        self.peak_light = max(self.peak_light, float(world.exposure))
        for e in events:
            if e.kind == "seen":
                self.times_seen += 1
            elif e.kind == "noise":
                self.noises += 1
            elif e.kind == "footstep":
                self.footsteps += 1
            elif e.kind == "alert" and self.caught_by < 0:
                self.caught_by, self.caught_from = e.guard, e.pos

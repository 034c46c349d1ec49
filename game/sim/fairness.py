"""Is a level fair? Four scripted players over seeded episodes (``umbra level check --beatable``).

A fair level (``docs/gameplay.md``, "Fair levels") is one where

* the planner (:func:`umbra.game.agents.planner.plan_escape`, a player who sneaks and times
  its moves) escapes in at least :data:`PLANNER_MIN` of the episodes,
* rushing straight to the exit is caught every time,
* standing still at the spawn is never caught within :data:`IDLE_SECONDS` (the spawn
  is dark and unwatched),
* the seeded random walk escapes in fewer than :data:`RANDOM_MAX` of the episodes.

:func:`fairness` plays them with :func:`umbra.game.sim.run_many` and :class:`Fairness` says
which rule a level breaks. No GL here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from umbra.game.sim.runner import run_many

PLANNER_MIN = 0.95
"""Fewest planner escapes (fraction of episodes) a fair level allows."""

RANDOM_MAX = 0.10
"""A fair level's random walk escapes in fewer than this fraction of episodes."""

IDLE_SECONDS = 60.0
"""Standing still at the spawn must survive this long (s)."""

EPISODE_SECONDS = 120.0
"""Game time (s) of the planner, rush and random episodes."""

RULES = ("planner", "rush", "idle", "random")


@dataclass(frozen=True)
class Fairness:
    """Outcome counts of the four scripted players on one level.

    Attributes
    ----------
    level : str
        The level's name.
    episodes : int
        Episodes per player (one per seed).
    planner_escaped, rush_caught, idle_caught, random_escaped : int
        Counts out of ``episodes``.
    seconds : dict
        Game seconds each player's episodes were allowed.
    planner_switched : int
        Planner episodes that escaped working a lamp switch (its route puts a lamp out).
    """

    level: str
    episodes: int
    planner_escaped: int
    rush_caught: int
    idle_caught: int
    random_escaped: int
    seconds: dict = field(default_factory=dict)
    planner_switched: int = 0

    def rate(self, count: int) -> float:
        return count / self.episodes if self.episodes else 0.0

    @property
    def failures(self) -> tuple[str, ...]:
        """The rules broken, as one-line reasons (empty: fair)."""
        out = []
        if self.rate(self.planner_escaped) < PLANNER_MIN:
            out.append(f"the planner escapes only {self.planner_escaped}/{self.episodes} "
                       f"(needs >= {PLANNER_MIN:.0%}): no fair way through")
        if self.rush_caught < self.episodes:
            out.append(f"rushing to the exit escapes {self.episodes - self.rush_caught}/"
                       f"{self.episodes}: the direct route is not watched")
        if self.idle_caught:
            out.append(f"standing still at the start is caught {self.idle_caught}/{self.episodes} "
                       f"within {IDLE_SECONDS:g} s: the spawn is lit or watched")
        if self.rate(self.random_escaped) >= RANDOM_MAX:
            out.append(f"the random walk escapes {self.random_escaped}/{self.episodes} "
                       f"(must be < {RANDOM_MAX:.0%})")
        return tuple(out)

    @property
    def beatable(self) -> bool:
        """The planner beats it and rushing does not (what ``--beatable`` fails on)."""
        return (self.rate(self.planner_escaped) >= PLANNER_MIN
                and self.rush_caught == self.episodes)

    @property
    def fair(self) -> bool:
        """All four rules hold."""
        return not self.failures

    def line(self) -> str:
        """One summary line: the four rates."""
        n = self.episodes
        return (f"planner escapes {self.planner_escaped}/{n}, rush caught {self.rush_caught}/{n}, "
                f"idle caught {self.idle_caught}/{n} in {IDLE_SECONDS:g} s, "
                f"random escapes {self.random_escaped}/{n}"
                + (f"; the planner's escapes switch a lamp off {self.planner_switched}/"
                   f"{self.planner_escaped}" if self.planner_switched else
                   "; the planner's escapes use no switch"))


def fairness(level_path, seeds=range(20), workers: int = 1,
             episode_seconds: float = EPISODE_SECONDS, progress=None) -> Fairness:
    """Play the planner, rush, idle and random policies on ``level_path``, one episode per seed.

    Parameters
    ----------
    level_path : str or Path
    seeds : iterable of int
    workers : int
        Worker processes for :func:`umbra.game.sim.run_many`.
    episode_seconds : float
        Game time of the planner, rush and random episodes (idle always gets
        :data:`IDLE_SECONDS`).
    progress : callable, optional
        ``progress(policy)`` before each policy's episodes.

    Returns
    -------
    Fairness
    """
    seeds = [int(s) for s in seeds]
    counts, name = {}, None
    secs = {"planner": episode_seconds, "rush": episode_seconds, "idle": IDLE_SECONDS,
            "random": episode_seconds}
    for policy in RULES:
        if progress:
            progress(policy)
        rs = run_many(level_path, policy, seeds=seeds, workers=workers, max_seconds=secs[policy])
        name = rs[0].level if rs else name
        want = "caught" if policy in ("rush", "idle") else "escaped"
        counts[policy] = sum(r.status == want for r in rs)
        if policy == "planner":
            counts["switched"] = sum(r.status == "escaped" and r.switches > 0 for r in rs)
    return Fairness(level=name or str(level_path), episodes=len(seeds),
                    planner_escaped=counts["planner"], rush_caught=counts["rush"],
                    idle_caught=counts["idle"], random_escaped=counts["random"], seconds=secs,
                    planner_switched=counts.get("switched", 0))

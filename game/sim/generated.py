"""Fair generated levels: draw (:mod:`umbra.game.level.generate`), check by play, redraw.

:func:`generate_fair` draws sub-seed 0, 1, 2, ... of a :class:`~umbra.game.level.generate.Spec`
until one passes :func:`umbra.game.sim.fairness.fairness` (all four rules: the planner
escapes, rushing is caught, the spawn is safe, the random walk fails), at most ``tries``
draws. Each draw is screened on one seed first (most rejected draws fail there) and
only a draw that passes is played on every seed. The accepted text is a pure function
of the spec, ``tries``, the check's seeds and :data:`~umbra.game.level.generate.GENERATOR_VERSION`.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

from umbra.game.level import LevelError
from umbra.game.level.generate import Spec, draw_level
from umbra.game.sim.episodes import forget_arena
from umbra.game.sim.fairness import EPISODE_SECONDS, Fairness, fairness
from umbra.game.sim.runner import run_many


@dataclass(frozen=True)
class Generated:
    """The outcome of :func:`generate_fair`.

    Attributes
    ----------
    text : str or None
        The accepted level's TOML text (None when no draw was fair).
    draw : int
        The accepted sub-seed (-1 when none).
    tried : int
        Draws played.
    fairness : Fairness or None
        The accepted draw's rates (the last draw's when none was fair).
    """

    text: str | None
    draw: int
    tried: int
    fairness: Fairness | None

    @property
    def ok(self) -> bool:
        return self.text is not None


def check_draw(text: str, seeds: int, workers: int = 1,
               episode_seconds: float = EPISODE_SECONDS) -> Fairness:
    """Play a drawn level's text: the rush on seed 0 first (a draw it beats is rejected
    at once, the other rules unplayed and counted as kept), then all four rules on seed
    0, then on all ``seeds`` if that is fair."""
    with tempfile.TemporaryDirectory(prefix="umbra-gen-") as tmp:
        path = Path(tmp) / "draw.toml"
        path.write_text(text, encoding="utf-8")
        rush = run_many(path, "rush", seeds=[0], max_seconds=episode_seconds)[0]
        if rush.status != "caught":   # the cheapest rule first: most draws fail it
            forget_arena(path)
            # Only the rush was played: the other rules count as kept, so the one
            # failure reported is the rule that was broken.
            return Fairness(level=rush.level, episodes=1, planner_escaped=1, rush_caught=0,
                            idle_caught=0, random_escaped=0)
        f = fairness(path, seeds=range(1), workers=1, episode_seconds=episode_seconds)
        if f.fair and seeds > 1:
            f = fairness(path, seeds=range(seeds), workers=workers,
                         episode_seconds=episode_seconds)
        forget_arena(path)
        return f


def generate_fair(s: Spec, tries: int = 20, seeds: int = 20, workers: int = 1,
                  episode_seconds: float = EPISODE_SECONDS) -> Generated:
    """The first fair draw of ``s`` among sub-seeds ``0 .. tries - 1``.

    Parameters
    ----------
    s : Spec
    tries : int
        Most draws to play.
    seeds : int
        Episodes per policy of the fairness check (seeds 0..seeds-1, as
        ``umbra level check --beatable --seeds``).
    workers : int
        Worker processes of the check.
    episode_seconds : float

    Returns
    -------
    Generated
    """
    last = None
    for sub in range(tries):
        text = draw_level(s, sub)
        try:
            last = check_draw(text, seeds, workers, episode_seconds)
        except LevelError:   # a draw that does not load is one more rejected draw
            continue
        if last.fair:
            return Generated(text=text, draw=sub, tried=sub + 1, fairness=last)
    return Generated(text=None, draw=-1, tried=tries, fairness=last)

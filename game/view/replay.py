"""``umbra play --replay``: step saved input rows in the window, a fixed number per frame.

Exactly :attr:`Replay.per_frame` rows are stepped per drawn frame, never wall time, with
the same :func:`umbra.game.world.step` and ``dt`` as :func:`umbra.game.sim.replay_inputs`, so the
window's world is bit-identical to the headless one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from umbra.game.world import step
from umbra.game.world.player import input_rows


@dataclass
class Replay:
    """Input rows (T, 5) being played back, ``per_frame`` rows per drawn frame."""

    rows: np.ndarray
    per_frame: int = 1
    index: int = 0

    @classmethod
    def of(cls, opts) -> "Replay | None":
        """The replay of :class:`~umbra.game.view.session.PlayOptions`, or None without one."""
        if opts.replay is None:
            return None
        return cls(input_rows(np.asarray(opts.replay, float)),
                   max(1, int(opts.steps_per_frame)))

    @property
    def done(self) -> bool:
        return self.index >= len(self.rows)

    def play(self, world, clock, stepped=None):
        """Step up to ``per_frame`` rows (fewer when the episode ends or the rows run out);
        ``stepped(before, after)`` is called after each step."""
        for _ in range(self.per_frame):
            if world.status != "playing" or self.done:
                break
            prev, world = world, step(world, self.rows[self.index], clock.dt)
            if stepped is not None:
                stepped(prev, world)
            clock.tick()
            self.index += 1
        return world

    def status_line(self) -> str:
        return f"replay {self.index}/{len(self.rows)}  x{self.per_frame}"

    def summary(self) -> dict:
        return {"rows": int(len(self.rows)), "played": int(self.index),
                "steps_per_frame": self.per_frame}

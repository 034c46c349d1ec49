"""Fixed-timestep accumulator shared by the window loop and headless runs.

The simulation always advances in steps of exactly ``dt`` (so a replay is bit-identical
whatever the frame rate); the window feeds real elapsed time in and runs as many steps as
have accumulated. ``max_steps`` caps the catch-up after a stall (a slow frame, a window
drag) so the game slows down instead of spiralling into ever longer frames. Headless
runs skip the wall clock and call :meth:`FixedClock.tick` once per step.
"""

from __future__ import annotations

from dataclasses import dataclass

DEFAULT_DT = 1.0 / 60.0


@dataclass
class FixedClock:
    """Turns elapsed wall time into a whole number of fixed steps.

    Attributes
    ----------
    dt : float
        The fixed step (s), 60 Hz by default.
    max_steps : int
        Most steps one :meth:`advance` may ask for; the excess time is dropped.
    accumulator : float
        Time not yet simulated (always in [0, dt) after :meth:`advance`).
    steps : int
        Steps handed out so far.
    """

    dt: float = DEFAULT_DT
    max_steps: int = 5
    accumulator: float = 0.0
    steps: int = 0

    def advance(self, elapsed: float) -> int:
        """Add ``elapsed`` seconds; return how many fixed steps to run now."""
        if elapsed < 0:
            raise ValueError("elapsed time must be >= 0")
        self.accumulator += elapsed
        n = int(self.accumulator // self.dt)
        if n > self.max_steps:
            n = self.max_steps
            self.accumulator = 0.0  # drop the backlog: slow down rather than spiral
        else:
            self.accumulator -= n * self.dt
        self.steps += n
        return n

    def tick(self) -> int:
        """Exactly one step (headless runs and scripted frames); returns 1."""
        self.steps += 1
        return 1

    @property
    def alpha(self) -> float:
        """Fraction of a step accumulated but not simulated (for interpolating a draw)."""
        return self.accumulator / self.dt

    @property
    def time(self) -> float:
        """Simulated time handed out so far (s)."""
        return self.steps * self.dt

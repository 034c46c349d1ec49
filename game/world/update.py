"""The pure fixed-timestep update ``world = step(world, inputs, dt)`` and :func:`rollout`.

:func:`step` never mutates its argument and returns a new :class:`~umbra.game.world.state.World`,
so a rollout can be replayed, forked or compared. No GL here.
"""

from __future__ import annotations

import numpy as np

from umbra.game.world.batch import WorldBatch, step_batch
from umbra.game.world.player import Inputs
from umbra.game.world.state import DT, World


# -- the step -------------------------------------------------------------------------
def step(world: World, inputs: Inputs | np.ndarray | None = None, dt: float = DT,
         backend: str | None = None) -> World:
    """Advance ``world`` by ``dt`` seconds under ``inputs``; returns a new world.

    Order: the player moves (with collision) -> guards move by their state -> lights
    are placed at the new poses -> exposure and perception -> meters -> state
    transitions -> episode status. A world that is no longer 'playing' is returned
    unchanged.

    This is the one-world case of :func:`umbra.game.world.batch.step_batch` (B = 1): there is
    one implementation of the update, for any number of worlds.

    Parameters
    ----------
    world : World
        Not modified.
    inputs : Inputs or array_like, shape (4,), optional
        ``[move_x, move_z, sprint, sneak]`` rows (sprint/sneak held when > 0.5); None
        means no input (stand still, walking stance).
    dt : float
        Step length in seconds, default :data:`DT` (1/60 s).
    backend : {"compiled", "numpy"}, optional
        Which implementation of the batched step runs (same bits either way); default
        :data:`umbra.game.world.batch.BACKEND`.

    Returns
    -------
    World
        The next world: frame + 1, time + dt, and status ``"playing"``, ``"escaped"``
        or ``"caught"``.
    """
    if world.status != "playing":
        return world
    if isinstance(inputs, Inputs):
        inputs = inputs.to_array()
    row = None if inputs is None else np.asarray(inputs, float).reshape(1, -1)
    return step_batch(WorldBatch.stack([world]), row, dt, backend=backend).world(0)


def rollout(world: World, inputs, dt: float = DT) -> list[World]:
    """Step through a sequence of inputs, stopping early when the episode ends.

    Parameters
    ----------
    world : World
        The starting world (not included in the result).
    inputs : iterable
        Each an :class:`Inputs` or a (4,) array row ``[move_x, move_z, sprint,
        sneak]``, e.g. an (N, 4) array.
    dt : float
        Step length in seconds, default :data:`DT`.

    Returns
    -------
    list of World
        One world per step taken: ``len(inputs)`` worlds, or fewer when a step ends
        the episode (that world is the last one).
    """
    out = []
    for inp in inputs:
        world = step(world, inp, dt)
        out.append(world)
        if world.status != "playing":
            break
    return out

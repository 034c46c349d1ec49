"""The simulated world: :class:`World` state and the pure fixed-timestep :func:`step`.

Three rooms (docs/architecture.md, "game/world"):

- the state, shared by both forms of the rules: :mod:`~umbra.game.world.state` (one
  :class:`World`), :mod:`~umbra.game.world.batch` (:class:`WorldBatch`, B worlds),
  :mod:`~umbra.game.world.arena` (what is static per level) with
  :mod:`~umbra.game.world.bodies`, :mod:`~umbra.game.world.patrol`,
  :mod:`~umbra.game.world.pathing`, and the fixed-timestep :mod:`~umbra.game.world.clock`;
- the rules in their readable reference form, one world: :mod:`~umbra.game.world.player`
  (movement and collision), :mod:`~umbra.game.world.guards` (states and routes),
  :mod:`~umbra.game.world.lights` (the only place a guard's pose becomes a
  :class:`umbra.engine.cone.Spotlight`), :mod:`~umbra.game.world.detection`
  (perception), and :mod:`~umbra.game.world.reference` (the step in four stages);
- the same rules compiled, B worlds at once: :mod:`umbra.game.world.compiled`.

:mod:`~umbra.game.world.update` is where worlds start and step (the compiled form, or the
reference with ``UMBRA_STEP=reference``). Imports :mod:`umbra.game.level` and the pure
:mod:`umbra.engine` modules only: no GL, no window.
"""

from umbra.game.world.arena import Arena
from umbra.game.world.clock import FixedClock
from umbra.game.world.compiled import cache as kernel_cache
from umbra.game.world.compiled.warm import warm_up
from umbra.game.world.player import IDLE, Inputs
from umbra.game.world.state import DT, MAX_SEED, STATUSES, World, check_seed
from umbra.game.world.update import new_batch, new_world, rollout, step, step_batch

# Before any kernel is called (numba loads its disk cache on a kernel's first call):
# clear the cache if a kernel source changed since it was written.
kernel_cache.refresh()

__all__ = ["Arena", "DT", "FixedClock", "IDLE", "Inputs", "MAX_SEED", "STATUSES", "World",
           "check_seed", "new_batch", "new_world", "rollout", "step", "step_batch", "warm_up"]

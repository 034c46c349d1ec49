"""The simulated world: :class:`World` state and the pure fixed-timestep :func:`step`.

Holds the state (:mod:`umbra.game.world.state`), the static per-level :class:`Arena`, the
update (:mod:`umbra.game.world.update`) and its parts: player movement and collision
(:mod:`~umbra.game.world.player`), guard states and routes (:mod:`~umbra.game.world.guards`,
:mod:`~umbra.game.world.patrol`, :mod:`~umbra.game.world.pathing`), light-based perception
(:mod:`~umbra.game.world.detection`), guards' carried lights (:mod:`~umbra.game.world.lights`, the
only place a guard's pose becomes a :class:`umbra.engine.cone.Spotlight`) and the
fixed-timestep clock (:mod:`~umbra.game.world.clock`). Imports :mod:`umbra.game.level` and the pure
:mod:`engine` modules only: no GL, no window.
"""

from umbra.game.world import jit_cache as _jit_cache
from umbra.game.world.arena import Arena
from umbra.game.world.clock import FixedClock
from umbra.game.world.player import IDLE, Inputs
from umbra.game.world.state import DT, MAX_SEED, STATUSES, World, check_seed, new_world
from umbra.game.world.update import rollout, step

# Before any kernel is called (numba loads its disk cache on a kernel's first call):
# clear the cache if a kernel source changed since it was written.
_jit_cache.refresh()

__all__ = ["Arena", "DT", "FixedClock", "IDLE", "Inputs", "MAX_SEED", "STATUSES", "World",
           "check_seed", "new_world", "rollout", "step"]

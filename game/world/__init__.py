"""The simulated world: :class:`World` state and the pure fixed-timestep :func:`step`.

Holds the state (:mod:`game.world.state`), the static per-level :class:`Arena`, the
update (:mod:`game.world.update`) and its parts: player movement and collision
(:mod:`~game.world.player`), guard states and routes (:mod:`~game.world.guards`,
:mod:`~game.world.patrol`, :mod:`~game.world.pathing`), light-based perception
(:mod:`~game.world.detection`), guards' carried lights (:mod:`~game.world.lights`, the
only place a guard's pose becomes a :class:`engine.cone.Spotlight`) and the
fixed-timestep clock (:mod:`~game.world.clock`). Imports :mod:`game.level` and the pure
:mod:`engine` modules only: no GL, no window.
"""

from game.world import jit_cache as _jit_cache
from game.world.arena import Arena
from game.world.clock import FixedClock
from game.world.player import IDLE, Inputs
from game.world.state import DT, MAX_SEED, STATUSES, World, check_seed, new_world
from game.world.update import rollout, step

# Before any kernel is called (numba loads its disk cache on a kernel's first call):
# clear the cache if a kernel source changed since it was written.
_jit_cache.refresh()

__all__ = ["Arena", "DT", "FixedClock", "IDLE", "Inputs", "MAX_SEED", "STATUSES", "World",
           "check_seed", "new_world", "rollout", "step"]

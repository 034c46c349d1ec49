"""Headless simulation: seeded episodes, many at once, saved inputs; no window, no GL.

::

    from umbra.game.sim import run_episode, run_many

    r = run_episode("levels/warehouse.toml", "planner", seed=0, max_seconds=120)
    r.status, r.time, r.max_exposure          # ('escaped', 26.73, 0.31)
    rs = run_many("levels/warehouse.toml", "random", seeds=range(8), workers=2)

:mod:`umbra.game.sim.episodes` plays one episode, :mod:`umbra.game.sim.batched` many in one
batched world, :mod:`umbra.game.sim.runner` many in chunks of batched worlds (here, worker
processes or Ray tasks, identical results for any chunking and worker count) and
:mod:`umbra.game.sim.inputs` saves and replays the inputs an episode played. Imports
:mod:`umbra.game.agents`, :mod:`umbra.game.world` and :mod:`umbra.game.level`: no GL (a test runs an
episode in a subprocess and checks ``sys.modules``).
"""

from umbra.game.agents.scripted import POLICIES, make_policy
from umbra.game.sim.episodes import (
           OUTCOMES,
           EpisodeResult,
           load_arena,
           run_episode,
           summarize,
)
from umbra.game.sim.batched import run_batch
from umbra.game.sim.inputs import check_inputs, load_inputs, replay_inputs, save_inputs
from umbra.game.sim.runner import BACKENDS, run_many

__all__ = ["BACKENDS", "EpisodeResult", "OUTCOMES", "POLICIES", "check_inputs", "load_arena",
           "load_inputs", "make_policy", "replay_inputs", "run_batch", "run_episode", "run_many",
           "save_inputs", "summarize"]

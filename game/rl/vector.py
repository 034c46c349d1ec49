"""``UmbraVectorEnv``: N Umbra worlds as one Gymnasium vector environment.

``gymnasium.make_vec("Umbra-v0", num_envs=N, vectorization_mode="vector_entry_point")``
builds it. All N worlds live in one :class:`umbra.game.world.batch.WorldBatch`; a ``step``
runs every world through the fused step (:meth:`umbra.game.rl.fused.FusedStep.step_some`:
two kernel calls, the observation and rewards included) and the few worlds whose step
needs Python through :func:`~umbra.game.world.update.step_batch`, alone
(:class:`umbra.game.rl.rejoin.Rejoin`; ``UMBRA_GYM=batched``: every world through
``step_batch``, then one observation call). Either way the numbers are the batched
step's and :class:`umbra.game.rl.env.UmbraEnv`'s, so the trajectories equal those of N
single environments (``vectorization_mode="sync"``) with the same seeds, step for step.

Autoreset: ``metadata["autoreset_mode"]`` is ``NEXT_STEP`` (Gymnasium's default): the
step after an episode ends resets that world (its action is ignored, its reward is 0,
``terminated`` and ``truncated`` are False) and returns the first observation of the
next episode. Seeds follow :class:`gymnasium.vector.SyncVectorEnv`: ``reset(seed=s)``
gives world i the seed ``s + i`` and its own generator seeded ``s + i``, from which
autoresets draw the next world seeds. No rendering (``render_mode`` must be None).
"""

from __future__ import annotations


import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from umbra.game.rl.env import resolve
from umbra.game.rl.fused import FusedStep
from umbra.game.rl.jit_step import action_rows_
from umbra.game.rl.rejoin import Rejoin
from umbra.game.rl.spaces import batched, gym_mode
from umbra.game.rl.observe import Reward, checked_rows, observer_of, vector_seeds
from umbra.game.world.batch import PLAYING
from umbra.game.world.compiled.step import step_batch_lights
from umbra.game.world.update import STEP, new_batch, reset_where, step_batch
from umbra.game.world.state import DT, MAX_SEED, STATUSES, check_seed


_STATUS_NAMES = np.array(STATUSES, dtype=object)   # status code -> name, for the infos


class UmbraVectorEnv(VectorEnv):
    """N worlds of one level; parameters as :class:`umbra.game.rl.env.UmbraEnv` plus ``num_envs``."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, level="warehouse", render_mode=None,
                 max_seconds: float = 60.0, reward=None, patch: int = 9, cell: float = 0.5, **_):
        if render_mode is not None:
            raise ValueError("UmbraVectorEnv does not render; use render_mode=None")
        if int(num_envs) < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        if not (np.isfinite(max_seconds) and max_seconds > 0):
            raise ValueError(f"max_seconds must be > 0, got {max_seconds}")
        self.num_envs = int(num_envs)
        self.arena = resolve(level)
        self.render_mode = None
        self.reward_terms = Reward.of(reward)
        self.max_steps = int(round(max_seconds / DT))
        self.observer = observer_of(self.arena, patch, cell)
        mode = gym_mode()
        self.lean = mode != "plain"
        # The fused step (lean): every world through the compiled stages, the few that
        # need Python through the batched step (compiled only: the reference has no
        # kernels to fuse).
        self._fused = FusedStep(self.observer, self.reward_terms.terms, self.max_steps, DT,
                                path_ends=mode != "leave") \
            if mode in ("lean", "leave") and STEP == "compiled" else None
        self._rejoin = Rejoin(self.observer) if self._fused is not None else None
        self.single_observation_space, self.single_action_space = self.observer.spaces(flat=self.lean)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batched(self.single_action_space, self.num_envs) if self.lean else \
            batch_space(self.single_action_space, self.num_envs)
        self.batch = None
        self._rngs = None
        self._autoreset = np.zeros(self.num_envs, bool)

    def reset(self, *, seed=None, options=None):
        if options:
            raise ValueError(f"UmbraVectorEnv.reset takes no options, got {sorted(options)}")
        N = self.num_envs
        seeds = vector_seeds(seed, N)
        self._rngs = [seeding.np_random(s)[0] for s in seeds]
        world = [check_seed(s) if s is not None else self._draw(i) for i, s in enumerate(seeds)]
        self.batch = new_batch(self.arena, world)
        self._autoreset = np.zeros(N, bool)
        return self.observer.observe(self.batch), self._infos()

    def _draw(self, i: int) -> int:
        return int(self._rngs[i].integers(0, MAX_SEED, endpoint=True))

    def step(self, actions):
        if self.batch is None:
            raise RuntimeError("call reset() before step()")
        rows = sampled_rows(actions, self.num_envs)
        if rows is None:
            rows = checked_rows(actions, self.num_envs)
        before = self.batch
        stepping = ~self._autoreset
        if self._fused is not None:
            done = self._step_fused(before, rows, stepping)
            if done is not None:
                return done
        if self.lean and STEP == "compiled":   # the lamps it placed, for the observation
            after, lamps = step_batch_lights(before, rows, active=stepping)
        else:
            after, lamps = step_batch(before, rows, active=stepping), None
        if self._autoreset.any():
            fresh = [self._draw(i) for i in np.nonzero(self._autoreset)[0]]
            after = reset_where(after, self._autoreset, fresh,
                                made_from=before if self.lean else None)
        obs, r, terminated, truncated = self.observer.step(before, after, self.reward_terms, DT,
                                                           stepping, self.max_steps, lamps)
        self.batch = after
        self._autoreset = terminated | truncated
        return obs, r, terminated, truncated, self._infos()

    def _step_fused(self, before, rows, stepping):
        """:meth:`step` through :meth:`umbra.game.rl.fused.FusedStep.step_some`, the
        worlds it leaves through the batched step, the autoresets' rows written in; None
        (nothing changed) where the whole batch needs the batched step (a lamp rule)."""
        if (stepping & (before.status != PLAYING)).any():   # never: an end autoresets
            return None
        done = self._fused.step_some(before, rows, stepping)
        if done is None:
            return None
        new, obs, r, terminated, truncated, left = done
        reset = np.flatnonzero(self._autoreset)
        fresh = [self._draw(i) for i in reset]
        after = self._rejoin.finish(before, new, obs, (r, terminated, truncated), rows, left,
                                  reset, fresh, self.reward_terms, self.max_steps)
        self._fused.adopt(after)
        self.batch = after
        self._autoreset = terminated | truncated
        return obs, r, terminated, truncated, self._infos()

    def _infos(self):
        b = self.batch
        ones = np.ones(self.num_envs, bool)
        status = _STATUS_NAMES[b.status]
        return {"world_seed": b.seed.copy(), "_world_seed": ones, "frame": b.frame.copy(),
                "_frame": ones, "status": status, "_status": ones.copy()}


def sampled_rows(actions, n: int):
    """The (n, 5) input rows of a vector env's actions with a sample's own types (moves
    (n, 2) float32 or float64, stances and uses (n,) integers) in one compiled loop
    (:func:`umbra.game.rl.jit_step.action_rows_`; ~10 numpy calls otherwise), or None
    for anything else or any bad value: :func:`umbra.game.rl.observe.checked_rows`
    then checks and reports."""
    if type(actions) is not dict or len(actions) != 3:
        return None
    move, stance, use = actions.get("move"), actions.get("stance"), actions.get("use")
    if not (type(move) is np.ndarray and type(stance) is np.ndarray
            and type(use) is np.ndarray and move.shape == (n, 2) and stance.shape == (n,)
            and use.shape == (n,) and move.dtype in _FLOATS and stance.dtype in _INTS
            and use.dtype in _INTS):
        return None
    out = np.empty((n, 5))
    return out if action_rows_(move, stance, use, out) == 0 else None


_FLOATS = (np.dtype(np.float32), np.dtype(np.float64))
_INTS = (np.dtype(np.int64), np.dtype(np.int32))

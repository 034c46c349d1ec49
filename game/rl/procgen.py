"""``Umbra-Procgen-v0``: every reset plays a level drawn from the level generator.

::

    env = gym.make("Umbra-Procgen-v0", difficulty="easy")                  # a new level per reset
    env = gym.make("Umbra-Procgen-v0", num_levels=200, start_level=0)      # a fixed training pool
    envs = gym.make_vec("Umbra-Procgen-v0", num_envs=64, vectorization_mode="vector_entry_point")

As in Procgen, ``num_levels=0`` draws any level seed; ``num_levels=N`` draws from the
pool ``start_level .. start_level + N - 1`` (disjoint pools for train/test splits).
``reset(seed=s)`` seeds the environment's generator, which draws the level seed and then
the world seed, so a seeded reset is reproducible. ``difficulty`` picks the generator's
preset (:data:`umbra.game.level.generate.PRESETS`: size, guards, lamps, guard speed);
every level of a difficulty has the same size and counts, so the spaces are the same.
``fair=True`` plays only levels that pass the fairness check (slow to make the first
time: cached on disk, :mod:`umbra.game.rl.levels`); the default plays every draw that
loads. ``info["level_seed"]`` says which level a world plays.

The vector form keeps the worlds that play the same level in one batched world and
steps each such group with one batched step, so a small pool batches well; with
``num_levels=0`` nearly every world plays its own level and the step is a loop over them.
"""

from __future__ import annotations

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from umbra.game.level.generate import DIFFICULTIES
from umbra.game.rl.env import UmbraEnv
from umbra.game.rl.levels import generated_arena
from umbra.game.rl.spaces import batched, gym_mode, lean
from umbra.game.rl.vector import step_group
from umbra.game.rl.observe import Reward, checked_rows, observer_of, vector_seeds
from umbra.game.world.batch import WorldBatch
from umbra.game.world.update import new_batch
from umbra.game.world.state import DT, MAX_SEED, STATUSES

MAX_LEVEL_SEED = 2**31 - 1


def check_pool(difficulty, num_levels, start_level) -> None:
    """ValueError naming the argument unless the level pool is valid."""
    if difficulty not in DIFFICULTIES:
        raise ValueError(f"difficulty must be one of {', '.join(DIFFICULTIES)}, got {difficulty!r}")
    if int(num_levels) < 0:
        raise ValueError(f"num_levels must be >= 0 (0: unbounded), got {num_levels}")
    if not 0 <= int(start_level) <= MAX_LEVEL_SEED - max(int(num_levels), 1):
        raise ValueError(f"start_level must be in 0..{MAX_LEVEL_SEED}, got {start_level}")


def draw_level_seed(rng, num_levels: int, start_level: int) -> int:
    """A level seed from ``rng``: any (``num_levels`` 0) or one of the pool."""
    if num_levels:
        return int(start_level + rng.integers(0, num_levels))
    return int(rng.integers(0, MAX_LEVEL_SEED, endpoint=True))


class UmbraProcgenEnv(UmbraEnv):
    """One world; each reset a generated level (see the module docstring).

    Parameters
    ----------
    difficulty : {'easy', 'normal', 'hard'}
    num_levels, start_level : int
        The level pool (``num_levels`` 0: unbounded).
    fair : bool
        Only levels that pass the fairness check.
    **kwargs
        As :class:`umbra.game.rl.env.UmbraEnv` (``max_seconds``, ``reward``, ``patch``,
        ``cell``, ``render_mode``, ``width``, ``height``).
    """

    def __init__(self, difficulty: str = "easy", num_levels: int = 0, start_level: int = 0,
                 fair: bool = False, **kwargs):
        check_pool(difficulty, num_levels, start_level)
        self.difficulty, self.fair = difficulty, bool(fair)
        self.num_levels, self.start_level = int(num_levels), int(start_level)
        self.level_seed = self.start_level
        super().__init__(level=generated_arena(difficulty, self.start_level, self.fair), **kwargs)

    def reset(self, *, seed=None, options=None):
        super(UmbraEnv, self).reset(seed=seed)
        if options:
            raise ValueError(f"UmbraProcgenEnv.reset takes no options, got {sorted(options)}")
        self.level_seed = draw_level_seed(self.np_random, self.num_levels, self.start_level)
        self.use_arena(generated_arena(self.difficulty, self.level_seed, self.fair))
        world_seed = int(self.np_random.integers(0, MAX_SEED, endpoint=True))
        self.batch = new_batch(self.arena, [world_seed])
        self._camera = None
        return self._obs(), self._info()

    def _info(self):
        return {**super()._info(), "level_seed": self.level_seed}


class UmbraProcgenVectorEnv(VectorEnv):
    """N worlds, each on its own generated level, grouped by level into batched worlds;
    parameters as :class:`UmbraProcgenEnv` plus ``num_envs``. Autoreset ``NEXT_STEP``
    and seeding as :class:`umbra.game.rl.vector.UmbraVectorEnv` (world i's generator is
    seeded ``seed + i`` and draws its level seeds and world seeds)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, difficulty: str = "easy", num_levels: int = 0,
                 start_level: int = 0, fair: bool = False, render_mode=None,
                 max_seconds: float = 60.0, reward=None, patch: int = 9, cell: float = 0.5, **_):
        if render_mode is not None:
            raise ValueError("UmbraProcgenVectorEnv does not render; use render_mode=None")
        if int(num_envs) < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        if not (np.isfinite(max_seconds) and max_seconds > 0):
            raise ValueError(f"max_seconds must be > 0, got {max_seconds}")
        check_pool(difficulty, num_levels, start_level)
        self.num_envs, self.render_mode = int(num_envs), None
        self.difficulty, self.fair = difficulty, bool(fair)
        self.num_levels, self.start_level = int(num_levels), int(start_level)
        self.reward_terms = Reward.of(reward)
        self.max_steps = int(round(max_seconds / DT))
        self.patch, self.cell = int(patch), float(cell)
        first = observer_of(generated_arena(difficulty, self.start_level, self.fair), patch, cell)
        self.lean, self.fused = lean(), gym_mode() == "lean"   # fused: each group's step
        self.single_observation_space, self.single_action_space = first.spaces(flat=self.lean)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batched(self.single_action_space, self.num_envs) if self.lean else \
            batch_space(self.single_action_space, self.num_envs)
        self.groups: dict[int, tuple[np.ndarray, WorldBatch]] = {}
        self.level_seeds = np.zeros(self.num_envs, np.int64)
        self._rngs = None
        self._autoreset = np.zeros(self.num_envs, bool)

    # -- groups of worlds on one level --------------------------------------------
    def _arena(self, level_seed: int):
        return generated_arena(self.difficulty, level_seed, self.fair)

    def _add(self, worlds) -> None:
        """Fresh episodes for ``worlds``: each draws a level seed and a world seed."""
        by_level: dict[int, list] = {}
        for i in worlds:
            rng = self._rngs[i]
            lv = draw_level_seed(rng, self.num_levels, self.start_level)
            self.level_seeds[i] = lv
            by_level.setdefault(lv, []).append((int(i), int(rng.integers(0, MAX_SEED, endpoint=True))))
        for lv, items in by_level.items():
            idx = np.array([i for i, _ in items], np.int64)
            fresh = new_batch(self._arena(lv), [s for _, s in items])
            if lv in self.groups:
                old_idx, old = self.groups[lv]
                idx, fresh = np.concatenate([old_idx, idx]), WorldBatch.concat([old, fresh])
            self.groups[lv] = (idx, fresh)

    def _remove(self, worlds) -> None:
        drop = np.zeros(self.num_envs, bool)
        drop[worlds] = True
        for lv in list(self.groups):
            idx, b = self.groups[lv]
            keep = ~drop[idx]
            if not keep.any():
                del self.groups[lv]
            elif not keep.all():
                self.groups[lv] = (idx[keep], b.take(np.nonzero(keep)[0]))

    # -- gymnasium API ----------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        if options:
            raise ValueError(f"UmbraProcgenVectorEnv.reset takes no options, got {sorted(options)}")
        N = self.num_envs
        seeds = vector_seeds(seed, N)
        self._rngs = [seeding.np_random(s)[0] for s in seeds]
        self.groups = {}
        self._add(range(N))
        self._autoreset = np.zeros(N, bool)
        return self._observe(), self._infos()

    def step(self, actions):
        if not self.groups:
            raise RuntimeError("call reset() before step()")
        rows = checked_rows(actions, self.num_envs)
        N = self.num_envs
        stepping = ~self._autoreset
        r = np.zeros(N)
        terminated, truncated = np.zeros(N, bool), np.zeros(N, bool)
        for lv, (idx, before) in list(self.groups.items()):
            act = stepping[idx]
            if not act.any():
                continue
            after, r[idx], terminated[idx], truncated[idx] = step_group(
                before, rows[idx], act, self.reward_terms, self.max_steps,
                observer_of(before.arena, self.patch, self.cell), self.fused)
            self.groups[lv] = (idx, after)
        resetting = np.nonzero(self._autoreset)[0]
        if len(resetting):
            self._remove(resetting)
            self._add(resetting)
        self._autoreset = terminated | truncated
        return self._observe(), r, terminated, truncated, self._infos()

    def _observe(self) -> dict:
        out = None
        for lv, (idx, b) in self.groups.items():
            o = observer_of(b.arena, self.patch, self.cell).observe(b)
            if out is None:
                out = {k: np.empty((self.num_envs,) + v.shape[1:], v.dtype) for k, v in o.items()}
            for k, v in o.items():
                out[k][idx] = v
        return out

    def _column(self, name, dtype):
        out = np.empty(self.num_envs, dtype)
        for idx, b in self.groups.values():
            out[idx] = getattr(b, name)
        return out

    def _infos(self):
        ones = np.ones(self.num_envs, bool)
        status = np.array([STATUSES[s] for s in self._column("status", np.int64)], dtype=object)
        return {"world_seed": self._column("seed", np.int64), "_world_seed": ones,
                "frame": self._column("frame", np.int64), "_frame": ones.copy(),
                "status": status, "_status": ones.copy(),
                "level_seed": self.level_seeds.copy(), "_level_seed": ones.copy()}

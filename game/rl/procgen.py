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

The vector form keeps every world in one mixed batch (:func:`umbra.game.world.update.new_mixed_batch`)
whatever its level: one step call and one observation call per vector step. Each level's
tables sit in a slot of a :class:`~umbra.game.world.compiled.stack.LevelStack` with room
for every world's level and :data:`KEPT_LEVELS` more, kept least recently used first
out, so a level drawn again (a pool) finds its tables built; a reset writes the world's
new level into a free slot and its fresh rows into the batch in place.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from umbra.game.level.generate import DIFFICULTIES
from umbra.game.rl.env import UmbraEnv
from umbra.game.rl.levels import generated_arena
from umbra.game.rl.spaces import batched, lean
from umbra.game.rl.vector import sampled_rows
from umbra.game.rl.observe import MixedObserver, Reward, checked_rows, vector_seeds
from umbra.game.world.compiled.stack import LevelStack
from umbra.game.world.compiled.step import step_batch_lights
from umbra.game.world.update import new_batch, new_mixed_batch, reset_mixed
from umbra.game.world.state import DT, MAX_SEED, STATUSES

MAX_LEVEL_SEED = 2**31 - 1

_STATUS_NAMES = np.array(STATUSES, dtype=object)   # status code -> its name

KEPT_LEVELS = 64
"""Levels the vector env keeps built beyond those its worlds play (least recently used
out first)."""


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


class LevelSlots:
    """Which slot of a :class:`LevelStack` holds which level seed: least recently used
    first out among the slots no world plays.

    Parameters
    ----------
    stack : LevelStack
    arena_of : callable
        ``arena_of(level_seed) -> Arena``.
    """

    def __init__(self, stack: LevelStack, arena_of):
        self.stack, self.arena_of = stack, arena_of
        self.seed_of = [None] * stack.capacity        # slot -> level seed
        self.lru: OrderedDict[int, int] = OrderedDict()   # level seed -> slot, oldest first
        self.users = np.zeros(stack.capacity, np.int64)   # worlds playing each slot

    def acquire(self, level_seed: int) -> int:
        """The slot of ``level_seed`` (built into a free slot if not kept), one more user."""
        slot = self.lru.get(level_seed)
        if slot is None:
            slot = self._free()
            old = self.seed_of[slot]
            if old is not None:
                del self.lru[old]
            self.stack.put(slot, self.arena_of(level_seed))
            self.seed_of[slot] = level_seed
            self.lru[level_seed] = slot
        else:
            self.lru.move_to_end(level_seed)
        self.users[slot] += 1
        return slot

    def release(self, slots) -> None:
        """One user less for each of ``slots``."""
        np.subtract.at(self.users, np.asarray(slots, np.int64), 1)

    def _free(self) -> int:
        for slot, seed in enumerate(self.seed_of):
            if seed is None:
                return slot
        for seed, slot in self.lru.items():   # oldest first
            if self.users[slot] == 0:
                return slot
        raise RuntimeError("every level slot is in use")   # capacity >= worlds: unreachable


class UmbraProcgenVectorEnv(VectorEnv):
    """N worlds, each on its own generated level, in one mixed batch (see the module
    docstring); parameters as :class:`UmbraProcgenEnv` plus ``num_envs``. Autoreset
    ``NEXT_STEP`` and seeding as :class:`umbra.game.rl.vector.UmbraVectorEnv` (world i's
    generator is seeded ``seed + i`` and draws its level seeds and world seeds)."""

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
        cap = self.num_envs + KEPT_LEVELS
        stack = LevelStack(self._arena(self.start_level),
                           min(cap, self.num_levels) if self.num_levels else cap)
        self.levels = LevelSlots(stack, self._arena)
        self.observer = MixedObserver(stack, patch, cell)
        self.lean = lean()
        self.single_observation_space, self.single_action_space = \
            self.observer.spaces(flat=self.lean)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batched(self.single_action_space, self.num_envs) if self.lean else \
            batch_space(self.single_action_space, self.num_envs)
        self.batch = self._made_from = None
        self.level_seeds = np.zeros(self.num_envs, np.int64)
        self._rngs = None
        self._autoreset = np.zeros(self.num_envs, bool)

    def _arena(self, level_seed: int):
        return generated_arena(self.difficulty, level_seed, self.fair)

    def _draw(self, worlds) -> tuple[list, list]:
        """(slots, world seeds) of fresh episodes for ``worlds``: each draws a level seed
        and a world seed from its own generator."""
        slots, seeds = [], []
        for i in worlds:
            rng = self._rngs[i]
            lv = draw_level_seed(rng, self.num_levels, self.start_level)
            self.level_seeds[i] = lv
            slots.append(self.levels.acquire(lv))
            seeds.append(int(rng.integers(0, MAX_SEED, endpoint=True)))
        return slots, seeds

    # -- gymnasium API ----------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        if options:
            raise ValueError(f"UmbraProcgenVectorEnv.reset takes no options, got {sorted(options)}")
        N = self.num_envs
        self._rngs = [seeding.np_random(s)[0] for s in vector_seeds(seed, N)]
        if self.batch is not None:
            self.levels.release(self.batch.arena.lv)
        self.batch = new_mixed_batch(self.levels.stack, *self._draw(range(N)))
        self._made_from = None
        self._autoreset = np.zeros(N, bool)
        return self.observer.observe(self.batch), self._infos()

    def step(self, actions):
        if self.batch is None:
            raise RuntimeError("call reset() before step()")
        rows = sampled_rows(actions, self.num_envs)   # a sample's own types: one kernel
        if rows is None:
            rows = checked_rows(actions, self.num_envs)
        before = self.batch
        resetting = np.nonzero(self._autoreset)[0]
        if len(resetting):   # NEXT_STEP: these worlds start again instead of stepping
            self.levels.release(before.arena.lv[resetting])
            slots, seeds = self._draw(resetting)
            before = reset_mixed(before, self._autoreset, slots, seeds, self._made_from)
        stepping = ~self._autoreset
        after, lamps = step_batch_lights(before, rows, active=stepping)
        obs, r, terminated, truncated = self.observer.step(
            before, after, self.reward_terms, DT, stepping, self.max_steps, lamps)
        self.batch, self._made_from = after, before
        self._autoreset = terminated | truncated
        return obs, r, terminated, truncated, self._infos()

    def _infos(self):
        b = self.batch
        ones = np.ones(self.num_envs, bool)
        status = _STATUS_NAMES[b.status]   # one take, not a Python loop over the worlds
        return {"world_seed": b.seed.copy(), "_world_seed": ones,
                "frame": b.frame.copy(), "_frame": ones.copy(),
                "status": status, "_status": ones.copy(),
                "level_seed": self.level_seeds.copy(), "_level_seed": ones.copy()}

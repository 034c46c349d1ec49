"""Batches whose worlds play different levels: :class:`LevelStack` and :class:`Mix`.

A :class:`LevelStack` holds the compiled step's tables (:class:`~umbra.game.world.compiled.tables.Kernels`)
of up to ``capacity`` levels in slots: those whose shapes vary by level padded
(:class:`~umbra.game.world.compiled.padded.Padded`: each array a pool with a leading slot
axis and each slot's shape), the rest in arrays with a leading slot axis
(:mod:`umbra.game.world.compiled.mixed` says how the drivers read them). Every level of
a stack has the same numbers of guards and lamps (the batch's arrays are (B, G) and
(B, L)), no switchable lamp (the lamp rules' tables stay one level's) and the same light
culling; everything else (walls, routes, boxes, lamps, tuning, ambient, exit) is per
level. :meth:`LevelStack.put` writes a level into a slot in place.

A :class:`Mix` is what a mixed :class:`~umbra.game.world.batch.WorldBatch` holds where
a one-level batch holds its arena: the stack and each world's slot (``lv`` (B,)), and
the runs of consecutive worlds on one slot that the drivers step. It is immutable: a
world moved to another level gets a new Mix (:meth:`Mix.with_slots`).
"""

from __future__ import annotations

import numpy as np

from umbra.game.world.compiled.common import CONSTANTS
from umbra.game.world.compiled.padded import Padded
from umbra.game.world.compiled.tables import kernels_of
from umbra.game.world.compiled.threads import threads

LISTED = ("walls", "route", "guards", "lamps", "cones", "boxes", "solids", "culling")
"""The :class:`~umbra.game.world.compiled.tables.Kernels` tables whose shapes vary by
level, kept padded (:class:`~umbra.game.world.compiled.padded.Padded`; the attribute of
each name is its ``tables``, which the drivers read slot by slot)."""

STACKED = ("guard_speed", "lo", "hi", "cos_view", "visibility", "exit_lo", "exit_hi")
"""The fixed-shape tables kept as arrays with a leading slot axis."""


class LevelStack:
    """The step's tables of up to ``capacity`` levels, one slot each.

    Parameters
    ----------
    first : Arena
        The level of slot 0 (and of every other slot until :meth:`put` replaces it):
        it fixes the numbers of guards and lamps every level must have.
    capacity : int
        Number of slots.

    Attributes
    ----------
    arenas : list of Arena
        Each slot's level.
    versions : ndarray of int64, shape (capacity,)
        How many times :meth:`put` wrote each slot (0: still ``first``).
    """

    def __init__(self, first, capacity: int):
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        K = self._check(first, first)
        self.first, self.capacity = first, int(capacity)
        self.n_guards, self.n_lamps, self.cull = first.n_guards, K.n_lamps, K.cull
        self.body_lo, self.body_hi = K.body_lo, K.body_hi
        self.arenas = [first] * self.capacity
        # How many times each slot was written (put): what holds per-slot tables of its
        # own (the mixed observer) finds the slots to rebuild in one comparison.
        self.versions = np.zeros(self.capacity, np.int64)
        # Threads the mixed drivers of this stack's batches use (read once, when the
        # stack is made: an environment's setting is the one it was built with).
        self.threads = threads()
        for name in STACKED:
            v = np.asarray(getattr(K, name))
            setattr(self, name, np.ascontiguousarray(np.broadcast_to(v, (capacity,) + v.shape)))
        self._padded = {}
        for name in LISTED:
            p = self._padded[name] = Padded(getattr(K, name), capacity)
            setattr(self, name, p.tables)
        self._cs: dict[float, np.ndarray] = {}

    def _check(self, arena, first):
        K = kernels_of(arena)
        name = arena.level.name
        if arena.n_guards != first.n_guards or K.n_lamps != len(first.level.lamps):
            raise ValueError(f"level {name!r}: {arena.n_guards} guards and {K.n_lamps} lamps; "
                             f"a level stack's levels have {first.n_guards} and "
                             f"{len(first.level.lamps)}")
        if any(lamp.switch is not None for lamp in arena.level.lamps):
            raise ValueError(f"level {name!r}: switchable lamps; a level stack takes levels "
                             f"without switches")
        if K.cull != kernels_of(first).cull:
            raise ValueError(f"level {name!r}: light culling differs from the stack's")
        return K

    def put(self, slot: int, arena) -> None:
        """Write ``arena``'s tables into ``slot`` (in place: batches that hold this
        stack see the new level in that slot from their next step)."""
        K = self._check(arena, self.first)
        self.arenas[slot] = arena
        self.versions[slot] += 1
        for name in STACKED:
            getattr(self, name)[slot] = getattr(K, name)
        for name in LISTED:
            p = self._padded[name]
            p.put(slot, getattr(K, name))
            setattr(self, name, p.tables)   # a new pool where the level was bigger
        for dt, cs in self._cs.items():
            cs[slot] = K.constants(dt)[0]

    def constants(self, dt: float) -> np.ndarray:
        """(capacity,) :data:`~umbra.game.world.compiled.common.CONSTANTS` records, slot
        by slot, for step length ``dt``."""
        cs = self._cs.get(dt)
        if cs is None:
            cs = np.zeros(self.capacity, CONSTANTS)
            for k, a in enumerate(self.arenas):
                cs[k] = kernels_of(a).constants(dt)[0]
            self._cs[dt] = cs
        return cs


class Mix:
    """The levels of a mixed batch's worlds: a :class:`LevelStack` and each world's slot.

    Parameters
    ----------
    stack : LevelStack
    lv : array_like of int, shape (B,)
        World b plays the level in slot ``lv[b]``.
    """

    def __init__(self, stack: LevelStack, lv):
        lv = np.array(lv, np.int64).reshape(-1)
        if len(lv) == 0 or lv.min() < 0 or lv.max() >= stack.capacity:
            raise ValueError(f"lv must be slots in 0..{stack.capacity - 1}, got {lv}")
        self.stack, self.lv = stack, lv
        self.lv.setflags(write=False)
        cut = np.flatnonzero(lv[1:] != lv[:-1]) + 1
        self.runs = np.concatenate([[0], cut, [len(lv)]]).astype(np.int64)
        self.slots = np.ascontiguousarray(lv[self.runs[:-1]])
        self.n_guards = stack.n_guards

    def __len__(self) -> int:
        return len(self.lv)

    def at(self, b: int):
        """World ``b``'s arena."""
        return self.stack.arenas[self.lv[b]]

    @property
    def tuning(self):
        """The tuning of the stack's first level (per-level tuning is in the tables)."""
        return self.stack.first.tuning

    def with_slots(self, worlds, slots) -> "Mix":
        """This mix with ``worlds`` moved to ``slots``."""
        lv = self.lv.copy()
        lv[np.asarray(worlds, np.int64)] = slots
        return Mix(self.stack, lv)

    def take(self, index) -> "Mix":
        """The mix of the worlds at ``index``."""
        return Mix(self.stack, self.lv[index])

"""A Gymnasium ``Dict`` action space whose ``sample()`` costs one generator call.

Gymnasium's :meth:`gymnasium.spaces.Dict.sample` samples each subspace in turn, and
:meth:`gymnasium.spaces.Box.sample` alone costs ~40 us (masks for unbounded sides, a
dtype round trip): more than a step of one Umbra world. :class:`FlatDict` draws the same
distribution (a bounded ``Box`` uniform in its bounds, a ``Discrete`` or
``MultiDiscrete`` uniform over its values) from ``random(k)`` of the space's own
``np_random`` (one call for a block of samples), so ``space.seed(s)`` then ``sample()``
repeats its sequence (a different sequence from gymnasium's own, the same
distribution). Everything else, ``contains``, ``seed``, equality, is
:class:`~gymnasium.spaces.Dict`'s. :func:`batched` is its
vector form (``gymnasium.vector.utils.batch_space`` of the subspaces, the same class).

:func:`lean` says whether the environments built now use it and the fused one-world
step (:mod:`umbra.game.rl.fused`): ``UMBRA_GYM=plain`` selects gymnasium's own ``Dict``
and the batched step of one world, the paths before issue 23's last changes, for the
benchmark's before/after rows (the same numbers either way; only the samples differ);
:func:`gym_mode` also names ``batched``, the vector env's step before it was fused.
"""

from __future__ import annotations

import math
import os
from copy import deepcopy

import numpy as np
from gymnasium import spaces
from gymnasium.vector.utils import batch_space


GYM_MODES = ("lean", "leave", "batched", "plain")
"""``UMBRA_GYM``'s values: ``lean`` (default), ``leave`` (the fused step of session 7,
where a world whose guard's path ends leaves it for the batched step:
:class:`umbra.game.rl.fused.FusedStep`'s ``path_ends=False``), ``batched`` (the vector
env steps every world with the batched step, then observes them in one call: session 5's
vector step) and ``plain`` (session 4's paths)."""


def gym_mode() -> str:
    """``UMBRA_GYM`` (one of :data:`GYM_MODES`; read at each call: an environment reads
    it once, when it is built).

    Raises
    ------
    ValueError
        Naming the variable, for another value.
    """
    mode = os.environ.get("UMBRA_GYM", "lean")
    if mode not in GYM_MODES:
        raise ValueError(f"UMBRA_GYM must be one of {', '.join(GYM_MODES)}, got {mode!r}")
    return mode


def lean() -> bool:
    """False when the environment variable ``UMBRA_GYM`` is ``plain``."""
    return gym_mode() != "plain"


class FlatDict(spaces.Dict):
    """A :class:`gymnasium.spaces.Dict` of bounded ``Box``, ``Discrete`` and
    ``MultiDiscrete`` subspaces with a one-call :meth:`sample`.

    Parameters
    ----------
    subspaces : dict
        Name -> subspace, as :class:`~gymnasium.spaces.Dict` takes them.
    seed : int, optional
    block : int, optional
        Samples whose numbers are drawn in one generator call (default 64 where a sample
        has at most 16 numbers, one environment's action; else 1): the same samples in
        the same order as drawn one at a time (``block=1``, in Python floats where there
        are at most 16 numbers, as before blocks), ``block`` samples ahead of time. At
        one environment a sample's own generator call and arrays, made between two steps
        that have taken the caches, cost ten times what the block's share does (13
        against 1.2 us, timed in the env's loop).

    Raises
    ------
    ValueError
        Naming the key of a subspace of another kind, or of a ``Box`` unbounded on a side.
    """

    def __init__(self, subspaces: dict, seed=None, block: int | None = None):
        self._ready: list = []   # samples drawn ahead, the next one last (seed() drops them)
        super().__init__(subspaces, seed=seed)
        # Boxes' numbers first, then the integers', so that each kind is one array op.
        box, ints = [], []
        for key, sp in self.spaces.items():
            if isinstance(sp, spaces.Box):
                if not sp.is_bounded("both"):
                    raise ValueError(f"action space '{key}': a Box must be bounded on both sides")
                low, high = sp.low.astype(float).ravel(), sp.high.astype(float).ravel()
                box.append((key, sp.shape, sp.dtype, low, high - low))
            elif isinstance(sp, (spaces.Discrete, spaces.MultiDiscrete)):
                n = np.asarray(sp.n if isinstance(sp, spaces.Discrete) else sp.nvec, np.int64)
                start = np.asarray(sp.start, float).ravel() * np.ones(n.size)
                ints.append((key, n.shape, sp.dtype, start, n.astype(float).ravel()))
            else:
                raise ValueError(f"action space '{key}': FlatDict takes Box, Discrete or "
                                 f"MultiDiscrete, got {type(sp).__name__}")
        parts, at = {}, 0
        for kind, group in (("box", box), ("int", ints)):
            at = 0
            for key, shape, dtype, _, span in group:
                parts[key] = (kind, at, at + len(span), shape, dtype)
                at += len(span)
        self._parts = tuple((key,) + parts[key] for key in self.spaces)
        self._lo = np.concatenate([g[3] for g in box + ints] or [np.zeros(0)])
        self._span = np.concatenate([g[4] for g in box + ints] or [np.zeros(0)])
        self._nbox = sum(len(g[4]) for g in box)
        self._top = self._span[self._nbox:] - 1.0   # the integers' highest offsets (n - 1)
        # One dtype per kind (the usual case): one cast for all of that kind's numbers.
        self._box_dtype = box[0][2] if len({g[2] for g in box}) == 1 else None
        self._int_dtype = ints[0][2] if len({g[2] for g in ints}) == 1 else None
        self.block = max(int(block), 1) if block is not None else \
            (64 if len(self._lo) <= 16 else 1)
        # A few numbers one at a time (block 1): Python floats cost less than ufuncs.
        self._few = (self._lo.tolist(), self._span.tolist()) if len(self._lo) <= 16 else None

    def seed(self, seed=None):
        """:meth:`gymnasium.spaces.Dict.seed`, dropping the samples drawn ahead."""
        self._ready = []
        return super().seed(seed)

    def sample(self, mask=None, probability=None) -> dict:
        """One sample: every subspace's values from the space's ``np_random``, ``block``
        samples to a ``random((block, k))`` call; with a ``mask`` or ``probability``,
        :meth:`gymnasium.spaces.Dict.sample`."""
        if mask is not None or probability is not None:
            return super().sample(mask=mask, probability=probability)
        if self.block == 1 and self._few is not None:   # one at a time, as before blocks
            return self._sample_few(self.np_random.random(len(self._lo)).tolist())
        if not self._ready:
            got = self._samples(self.np_random.random((self.block, len(self._lo))))
            got.reverse()
            self._ready = got
        return self._ready.pop()

    def _samples(self, u: np.ndarray) -> list:
        """The samples of the rows of ``u`` (m, k) uniform numbers in [0, 1), in order."""
        w = u * self._span
        nb = self._nbox
        box = self._lo[:nb] + w[:, :nb]
        # floor(u * n) is below n for u < 1; the minimum guards the last ulp.
        ints = self._lo[nb:] + np.minimum(np.floor(w[:, nb:]), self._top)
        if self._box_dtype is not None:
            box = box.astype(self._box_dtype)
        if self._int_dtype is not None:
            ints = ints.astype(self._int_dtype)
        cols = []
        for key, kind, a, b, shape, dtype in self._parts:
            v = box[:, a:b] if kind == "box" else ints[:, a:b]
            if (self._box_dtype if kind == "box" else self._int_dtype) is None:
                v = v.astype(dtype)
            cols.append((key, v.reshape((len(u),) + shape) if shape else v[:, 0]))
        return [{key: v[i] for key, v in cols} for i in range(len(u))]

    def _sample_few(self, u: list) -> dict:
        """One sample's numbers ``u`` in Python floats (the same operations as
        :meth:`_samples`, float64, then the same casts)."""
        lo, span = self._few
        nb, out = self._nbox, {}
        for key, kind, a, b, shape, dtype in self._parts:
            if kind == "box":
                v = np.array([lo[i] + u[i] * span[i] for i in range(a, b)], dtype)
                out[key] = v if len(shape) == 1 else v.reshape(shape)
            elif not shape:   # a Discrete: one number
                i = a + nb
                out[key] = dtype.type(lo[i] + min(math.floor(u[i] * span[i]), span[i] - 1.0))
            else:
                v = [lo[i] + min(math.floor(u[i] * span[i]), span[i] - 1.0)
                     for i in range(a + nb, b + nb)]
                out[key] = np.array(v, dtype).reshape(shape)
        return out


def batched(space: FlatDict, n: int) -> FlatDict:
    """``space`` for ``n`` environments: each subspace batched as
    :func:`gymnasium.vector.utils.batch_space` batches it, seeded with a copy of
    ``space``'s generator (as ``batch_space`` seeds)."""
    sub = {k: batch_space(sp, n) for k, sp in space.spaces.items()}
    return FlatDict(sub, seed=deepcopy(space.np_random))

"""The rare per-(world, guard) events of a batched step: new paths and random draws.

A guard reaching the end of its path, starting or giving up a search, draws from its
world's own generator and may search a path; :class:`_Events` holds the batch's padded
path arrays copy-on-write and opens each world's generator only when it is needed, so
worlds that draw nothing stay untouched (and bit-identical to being stepped alone).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from game.world.batch import WorldBatch


def _pad(p, K):
    if p.shape[2] >= K:
        return p
    out = np.zeros(p.shape[:2] + (K, 2))
    out[:, :, :p.shape[2]] = p
    return out


# -- construction ---------------------------------------------------------------------


DRAWS = [0]
"""How many times any step has opened a world's generator to draw (process-wide count).
The seed enters a world only through these draws, so a computation during which the
count did not change would have been the same for every seed (the planner uses this)."""


class _Events:
    """Copy-on-write paths and lazily opened generators for the rare per-guard events."""

    def __init__(self, batch: WorldBatch, path_pts, path_len):
        self.batch = batch
        self.path_pts, self.path_len = path_pts, path_len
        self._own = False
        self._gens: dict[int, np.random.Generator] = {}

    def _mine(self):
        if not self._own:
            self.path_pts, self.path_len = self.path_pts.copy(), self.path_len.copy()
            self._own = True

    def clear(self, mask):
        if mask.any():
            self._mine()
            self.path_len[mask] = 0

    def set_path(self, b, g, p):
        self._mine()
        n = 0 if p is None else len(p)
        K = self.path_pts.shape[2]
        if n > K:
            self.path_pts = _pad(self.path_pts, max(n, 2 * K))
        if n:
            self.path_pts[b, g, :n] = p
        self.path_len[b, g] = n

    def rng(self, b) -> np.random.Generator:
        g = self._gens.get(b)
        if g is None:
            DRAWS[0] += 1
            g = np.random.Generator(np.random.PCG64())
            g.bit_generator.state = self.batch.rng_state[b]
            self._gens[b] = g
        return g

    def states(self) -> tuple:
        if not self._gens:
            return self.batch.rng_state
        st = list(self.batch.rng_state)
        for b, g in self._gens.items():
            st[b] = g.bit_generator.state
        return tuple(st)

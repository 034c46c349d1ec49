"""The worlds a fused vector step left, and its autoresets, written into its result.

:meth:`umbra.game.rl.fused.FusedStep.step_some` steps the worlds of a vector env that its
compiled stages can finish and leaves the others (a path ends, a guard may need a new
path, ...) with undefined rows; the worlds that autoreset this step were not stepped at
all. :class:`Rejoin` fills those rows: the worlds left are stepped by the batched step
(:func:`umbra.game.world.compiled.step.step_batch_lights`) on their own and observed in
one call, and the autoresets get a fresh world's rows
(:func:`umbra.game.world.update.reset_where`, as every autoreset) and the fresh world's
observation (the same for every seed, computed once). Every world of a batch
steps as it would alone, so the result is the batched step's, bit for bit.
"""

from __future__ import annotations

import numpy as np

from umbra.game.world.batch import WorldBatch, pad_paths
from umbra.game.world.compiled.step import step_batch_lights
from umbra.game.world.state import DT
from umbra.game.world.update import new_batch, reset_where, start_rows

_OWN = ("arena", "rng_state", "seed")   # fields not written row by row


def take(b: WorldBatch, idx: np.ndarray) -> WorldBatch:
    """:meth:`~umbra.game.world.batch.WorldBatch.take` of an index array, built without the
    dataclass ``__init__`` (:meth:`~umbra.game.world.batch.WorldBatch.of`)."""
    out = {name: v[idx] for name, v in b.__dict__.items() if name not in _OWN}
    states = b.rng_state
    return WorldBatch.of(arena=b.arena, seed=b.seed[idx],
                         rng_state=tuple(states[i] for i in idx.tolist()), **out)


class Rejoin:
    """Rows of the worlds left and reset, for the vector env of ``observer``'s arena.

    Parameters
    ----------
    observer : umbra.game.rl.observe.Observer
    """

    def __init__(self, observer):
        self.arena, self.observer = observer.arena, observer
        self._start = start_rows(self.arena)
        self._fresh_obs = None

    def finish(self, before: WorldBatch, new: WorldBatch, obs: dict, outcome: tuple,
               rows: np.ndarray, left: np.ndarray, reset: np.ndarray, seeds: list,
               terms, max_steps: int) -> WorldBatch:
        """``new`` (the fused step of ``before``) with the rows of the worlds ``left`` (the
        batched step of each under ``rows``) and ``reset`` (fresh worlds of ``seeds``)
        written in; ``obs`` and ``outcome`` (reward, terminated, truncated) are written in
        place. Arrays ``new`` shares with ``before`` are copied before any write."""
        if not len(left) and not len(reset):
            return new
        f = dict(new.__dict__)
        shared = {id(v) for v in before.__dict__.values()}
        states = list(new.rng_state)   # with the draws of the path ends the fused step handled
        if len(left):
            sub = take(before, left)
            ones = np.ones(len(left), bool)
            after, lamps = step_batch_lights(sub, rows[left])
            o, *got = self.observer.step(sub, after, terms, DT, ones, max_steps, lamps)
            self._write(f, shared, left, after.__dict__)
            self._write_obs(obs, outcome, left, o, got)
            for j, i in enumerate(left.tolist()):
                states[i] = after.rng_state[j]
        f["rng_state"] = tuple(states)
        out = WorldBatch.of(**f)
        if len(reset):   # the same rows as any autoreset: reset_where, in place where it may
            mask = np.zeros(len(before), bool)
            mask[reset] = True
            out = reset_where(out, mask, seeds, made_from=before)
            o = self.fresh_observation() if self._start else \
                self.observer.observe(out.take(reset))
            zero = np.zeros(len(reset), bool)
            self._write_obs(obs, outcome, reset, o, (0.0, zero, zero))
        return out

    def fresh_observation(self) -> dict:
        """The observation of a fresh world (rows of 1), the same for every seed."""
        if self._fresh_obs is None:
            self._fresh_obs = self.observer.observe(new_batch(self.arena, [0]))
        return self._fresh_obs

    @staticmethod
    def _mine(f: dict, shared: set, name: str, K: int = 0) -> np.ndarray:
        """Field ``name`` of ``f`` safe to write (a copy if ``before`` holds it; paths
        widened to ``K`` waypoints)."""
        v = f[name]
        if name == "path_pts" and v.shape[2] < K:
            v = pad_paths(v, K)
        elif id(v) in shared:
            v = v.copy()
        f[name] = v
        return v

    def _write(self, f: dict, shared: set, idx: np.ndarray, src: dict) -> None:
        """Rows ``idx`` of every field of ``f`` from ``src``'s arrays (len(idx) rows)."""
        for name, v in src.items():
            if name in _OWN:
                continue
            if name == "path_pts":
                dst = self._mine(f, shared, name, v.shape[2])
                dst[idx] = pad_paths(v, dst.shape[2])
            else:
                self._mine(f, shared, name)[idx] = v

    @staticmethod
    def _write_obs(obs, outcome: tuple, idx, o: dict, got) -> None:
        for k, v in o.items():
            obs[k][idx] = v
        for dst, v in zip(outcome, got):
            dst[idx] = v

"""The state of B worlds of one level: :class:`WorldBatch`.

Every array of :class:`~umbra.game.world.state.World` with a leading batch axis (B, …), one
PCG64 generator state per world, status as an integer code; guards' paths padded to
(B, G, K, 2) with lengths (B, G). :func:`check_actions` validates inputs at the boundary. Data only: the step that
advances a batch is :func:`umbra.game.world.compiled.step.step_batch`, fresh batches come
from :func:`umbra.game.world.update.new_batch`.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from umbra.game.world.arena import Arena
from umbra.game.world.player import INPUT_COLUMNS, STANCE_SNEAK, input_rows
from umbra.game.world.state import STATUSES, World

PLAYING, CAUGHT, ESCAPED = 0, 1, 2
"""Status codes of :attr:`WorldBatch.status`: indices into :data:`umbra.game.world.STATUSES`."""


def pad_paths(p: np.ndarray, K: int) -> np.ndarray:
    """Padded paths ``p`` (B, G, k, 2) widened to at least K waypoints (zeros appended)."""
    if p.shape[2] >= K:
        return p
    out = np.zeros(p.shape[:2] + (K, 2))
    out[:, :, :p.shape[2]] = p
    return out


@dataclass(frozen=True, eq=False)
class WorldBatch:
    """B worlds of one arena at one step each. Arrays have a leading axis B.

    ``arena`` is the worlds' :class:`~umbra.game.world.arena.Arena`, or in a mixed batch
    (worlds on different levels, :func:`umbra.game.world.update.new_mixed_batch`) a
    :class:`umbra.game.world.compiled.stack.Mix`: the levels' tables and each world's.

    The fields are those of :class:`~umbra.game.world.state.World` with a batch axis
    (``guard_pos`` is (B, G, 2), ``exposure`` (B,), ``status`` (B,) int codes
    :data:`PLAYING`, :data:`CAUGHT`, :data:`ESCAPED`), except that guards' paths are
    ``path_pts`` (B, G, K, 2) padded with ``path_len`` (B, G), point exposures are
    always (B, 3) (a sneaking player's two points, the second repeated), and
    ``rng_state`` is a tuple of B generator states. Treat every array as read-only.
    """

    arena: Arena
    seed: np.ndarray
    frame: np.ndarray
    time: np.ndarray
    status: np.ndarray
    player_pos: np.ndarray
    player_vel: np.ndarray
    player_stance: np.ndarray
    player_noise: np.ndarray
    player_busy: np.ndarray
    player_use_held: np.ndarray
    player_switched: np.ndarray
    exposure: np.ndarray
    point_exposure: np.ndarray
    guard_pos: np.ndarray
    guard_heading: np.ndarray
    guard_progress: np.ndarray
    guard_state: np.ndarray
    guard_meter: np.ndarray
    guard_target: np.ndarray
    guard_timer: np.ndarray
    guard_pause: np.ndarray
    guard_sweep: np.ndarray
    guard_searching: np.ndarray
    guard_yaw: np.ndarray
    guard_sees: np.ndarray
    guard_heard: np.ndarray
    guard_wp: np.ndarray
    guard_lamp: np.ndarray
    lamps_on: np.ndarray
    lamps_abandoned: np.ndarray
    path_pts: np.ndarray
    path_len: np.ndarray
    rng_state: tuple

    def __len__(self) -> int:
        return len(self.frame)

    @classmethod
    def of(cls, **values) -> "WorldBatch":
        """A batch from every field by name, without the dataclass ``__init__`` (34
        frozen-attribute writes, a tenth of a one-world step): for the step's hot path.
        Nothing is checked; give every field."""
        obj = object.__new__(cls)
        obj.__dict__.update(values)
        return obj

    @property
    def playing(self) -> np.ndarray:
        """(B,) bool: still playing."""
        return self.status == PLAYING

    def world(self, i: int = 0) -> World:
        """World ``i`` as a single :class:`~umbra.game.world.state.World` (arrays are views)."""
        n = 2 if self.player_stance[i] == STANCE_SNEAK else 3
        pts = self.path_pts[i]
        # World's fields set directly (no dataclass __init__): a world is built per step.
        w = object.__new__(World)
        at = getattr(self.arena, "at", None)   # a mixed batch: world i's own level
        w.__dict__.update(
            arena=self.arena if at is None else at(i), seed=int(self.seed[i]), frame=int(self.frame[i]),
            time=float(self.time[i]), status=STATUSES[self.status[i]],
            player_pos=self.player_pos[i], player_vel=self.player_vel[i],
            player_stance=int(self.player_stance[i]), player_noise=bool(self.player_noise[i]),
            player_busy=float(self.player_busy[i]), player_use_held=bool(self.player_use_held[i]),
            player_switched=bool(self.player_switched[i]),
            exposure=float(self.exposure[i]), point_exposure=self.point_exposure[i, :n],
            guard_pos=self.guard_pos[i], guard_heading=self.guard_heading[i],
            guard_progress=self.guard_progress[i], guard_state=self.guard_state[i],
            guard_meter=self.guard_meter[i], guard_target=self.guard_target[i],
            guard_timer=self.guard_timer[i], guard_pause=self.guard_pause[i],
            guard_sweep=self.guard_sweep[i], guard_searching=self.guard_searching[i],
            guard_yaw=self.guard_yaw[i], guard_sees=self.guard_sees[i],
            guard_heard=self.guard_heard[i],
            # lengths as Python ints: slicing by them is faster than by numpy scalars
            guard_paths=tuple(pts[g, :k] for g, k in enumerate(self.path_len[i].tolist())),
            guard_wp=self.guard_wp[i], guard_lamp=self.guard_lamp[i],
            lamps_on=self.lamps_on[i], lamps_abandoned=self.lamps_abandoned[i],
            rng_state=self.rng_state[i])
        if len(self) == 1:
            object.__setattr__(w, "_batch", self)   # step(w) continues from here, no copy
        return w

    def worlds(self) -> list[World]:
        return [self.world(i) for i in range(len(self))]

    @classmethod
    def stack(cls, worlds) -> "WorldBatch":
        """A batch of single worlds (one arena). A world made by :meth:`world` of a
        one-world batch is turned back into that batch without copying."""
        worlds = list(worlds)
        if not worlds:
            raise ValueError("need at least one world")
        if len(worlds) == 1:
            cached = worlds[0].__dict__.get("_batch")
            if cached is not None:
                return cached
        arena = worlds[0].arena
        if any(w.arena is not arena for w in worlds):
            raise ValueError("every world of a batch must share one arena")
        G = arena.n_guards
        K = max([1] + [len(p) for w in worlds for p in w.guard_paths])
        pts = np.zeros((len(worlds), G, K, 2))
        plen = np.zeros((len(worlds), G), np.int64)
        for i, w in enumerate(worlds):
            for g, p in enumerate(w.guard_paths):
                pts[i, g, :len(p)] = p
                plen[i, g] = len(p)
        pe = np.zeros((len(worlds), 3))
        for i, w in enumerate(worlds):
            e = np.asarray(w.point_exposure, float).reshape(-1)
            pe[i, :len(e)] = e
            pe[i, len(e):] = e[-1] if len(e) else 0.0

        n = len(worlds)
        L = len(arena.level.lamps)

        def col(name, dtype=None, shape=None):
            a = np.array([getattr(w, name) for w in worlds], dtype)
            return a if shape is None else a.reshape((n,) + shape)

        return cls(arena=arena, seed=col("seed", np.int64), frame=col("frame", np.int64),
                   time=col("time", float),
                   status=np.array([STATUSES.index(w.status) for w in worlds], np.int8),
                   player_pos=col("player_pos", float), player_vel=col("player_vel", float),
                   player_stance=col("player_stance", np.int8),
                   player_noise=col("player_noise", bool),
                   player_busy=col("player_busy", float),
                   player_use_held=col("player_use_held", bool),
                   player_switched=col("player_switched", bool),
                   exposure=col("exposure", float),
                   point_exposure=pe, guard_pos=col("guard_pos", float, (G, 2)),
                   guard_heading=col("guard_heading", float, (G,)),
                   guard_progress=col("guard_progress", float, (G,)),
                   guard_state=col("guard_state", np.int8, (G,)),
                   guard_meter=col("guard_meter", float, (G,)),
                   guard_target=col("guard_target", float, (G, 2)),
                   guard_timer=col("guard_timer", float, (G,)),
                   guard_pause=col("guard_pause", float, (G,)),
                   guard_sweep=col("guard_sweep", float, (G,)),
                   guard_searching=col("guard_searching", bool, (G,)),
                   guard_yaw=col("guard_yaw", float, (G,)),
                   guard_sees=col("guard_sees", bool, (G,)),
                   guard_heard=col("guard_heard", bool, (G,)),
                   guard_wp=col("guard_wp", np.int64, (G,)),
                   guard_lamp=col("guard_lamp", np.int64, (G,)),
                   lamps_on=col("lamps_on", bool, (L,)),
                   lamps_abandoned=col("lamps_abandoned", bool, (L,)),
                   path_pts=pts, path_len=plen,
                   rng_state=tuple(w.rng_state for w in worlds))

    def select(self, mask, other: "WorldBatch") -> "WorldBatch":
        """Worlds of ``self`` where ``mask`` (B,) is true, else of ``other`` (same shapes)."""
        mask = np.asarray(mask, bool)
        if mask.all():
            return self
        if not mask.any():
            return other
        rows = np.flatnonzero(~mask)   # usually a few: a step leaves most worlds playing
        out = {}
        for f in fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if f.name == "arena":
                continue
            if a is b:                 # a field the step passed through: nothing to pick
                out[f.name] = a
            elif f.name == "rng_state":
                out[f.name] = _pick(a, b, mask)
            elif f.name == "path_pts" and a.shape != b.shape:
                K = max(a.shape[2], b.shape[2])
                out[f.name] = np.where(mask[:, None, None, None], pad_paths(a, K), pad_paths(b, K))
            elif a.dtype == b.dtype and a.shape == b.shape:
                v = a.copy()           # np.where's values, writing only the rows of other
                v[rows] = b[rows]
                out[f.name] = v
            else:
                out[f.name] = np.where(mask.reshape((-1,) + (1,) * (a.ndim - 1)), a, b)
        return WorldBatch.of(arena=self.arena, **out)

    def take(self, index) -> "WorldBatch":
        """The worlds at ``index`` (an int array or slice) as a new batch."""
        out = {}
        idx = np.arange(len(self))[index]
        for f in fields(self):
            if f.name == "arena":
                continue
            v = getattr(self, f.name)
            out[f.name] = tuple(v[i] for i in idx) if f.name == "rng_state" else v[idx]
        if hasattr(self.arena, "take"):   # a mixed batch's Mix: the worlds' levels too
            out["arena"] = self.arena.take(idx)
        return replace(self, **out)

    @classmethod
    def concat(cls, batches) -> "WorldBatch":
        """Worlds of several batches of one arena, in order."""
        batches = list(batches)
        if any(hasattr(b.arena, "take") for b in batches):
            raise ValueError("WorldBatch.concat: mixed batches (a Mix of levels) are not "
                             "concatenated; build one with new_mixed_batch")
        K = max(b.path_pts.shape[2] for b in batches)
        out = {}
        for f in fields(cls):
            if f.name == "arena":
                continue
            vals = [getattr(b, f.name) for b in batches]
            if f.name == "rng_state":
                out[f.name] = tuple(s for v in vals for s in v)
            elif f.name == "path_pts":
                out[f.name] = np.concatenate([pad_paths(v, K) for v in vals])
            else:
                out[f.name] = np.concatenate(vals)
        return cls(arena=batches[0].arena, **out)


def _pick(a: tuple, b: tuple, mask: np.ndarray) -> tuple:
    """``a[i]`` where ``mask[i]`` else ``b[i]``, starting from the side most rows take
    (a step leaves most worlds playing: a few rows are replaced, not every one read)."""
    if 2 * int(np.count_nonzero(mask)) >= len(mask):
        out, src, rows = list(a), b, np.flatnonzero(~mask)
    else:
        out, src, rows = list(b), a, np.flatnonzero(mask)
    for i in rows.tolist():
        out[i] = src[i]
    return tuple(out)


# -- inputs ---------------------------------------------------------------------------
def check_actions(inputs, B: int) -> np.ndarray:
    """Inputs for B worlds as a (B, 5) float array ``[move_x, move_z, sprint, sneak, use]``.

    None is no input; rows of 4 (no use column) have use = 0. Raises ValueError (naming
    the shape) unless the rows are finite and there is one per world.
    """
    if inputs is None:
        return np.zeros((B, INPUT_COLUMNS))
    a = np.asarray(inputs, float)
    if a.ndim == 1 and B == 1:
        a = a[None]
    if a.shape == (B, INPUT_COLUMNS - 1):
        a = input_rows(a)
    if a.shape != (B, INPUT_COLUMNS):
        raise ValueError(f"inputs must have shape ({B}, {INPUT_COLUMNS}) or ({B}, "
                         f"{INPUT_COLUMNS - 1}), got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError("inputs must be finite")
    return a

"""Many episodes of one level in one batched world: :func:`run_batch`.

The worlds of all episodes are stepped together by :func:`umbra.game.world.update.step_batch`
(one compiled step per tick for every episode still running), and the results equal
:func:`umbra.game.sim.episodes.run_episode` per seed, field for field. Policies that only play
back stored inputs (``planner``, ``capture``, ``idle``) are evaluated for every world at
once by indexing a (B, T, 5) table; the others (``random``, ``rush``) are small
per-world Python objects and are asked one world at a time through a light view of the
batch (no :class:`~umbra.game.world.World` is built for them).

Also gathers what ``umbra sim --heatmap`` draws: where each episode ended caught, and
optionally the floor cells players walked over (:class:`Coverage`). No GL here.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from umbra.game.agents.scripted import POLICIES, Playback, make_policy
from umbra.game.sim.episodes import EpisodeResult, caught_by, load_arena
from umbra.game.world.batch import PLAYING, WorldBatch
from umbra.game.world.bodies import guard_bodies
from umbra.game.world.detection import point_exposure
from umbra.game.world.player import INPUT_COLUMNS
from umbra.game.world.state import DT, STATUSES, check_seed
from umbra.game.world.update import new_batch, step_batch

#: Policies whose inputs :func:`run_batch` gathers for all worlds at once.
TABLE_POLICIES = ("planner", "capture", "idle")


class _View:
    """World ``i`` of a batch, read through the attributes the scripted policies use."""

    __slots__ = ("b", "i")

    def __init__(self, b: WorldBatch, i: int):
        self.b, self.i = b, i

    @property
    def frame(self):
        return int(self.b.frame[self.i])

    @property
    def player_pos(self):
        return self.b.player_pos[self.i]

    @property
    def player_vel(self):
        return self.b.player_vel[self.i]

    @property
    def guard_pos(self):
        return self.b.guard_pos[self.i]

    def __getattr__(self, name):   # anything else: the full world (rare)
        return getattr(self.b.world(self.i), name)


class Coverage:
    """Counts of world-ticks per floor cell (the player's path density).

    Parameters
    ----------
    level : Level
    cell : float
        Cell edge, metres.
    """

    def __init__(self, level, cell: float = 0.25):
        self.lo = np.asarray(level.world_min, float)
        self.hi = np.asarray(level.world_max, float)
        self.cell = float(cell)
        self.shape = tuple(int(v) for v in np.ceil((self.hi - self.lo) / cell).clip(1))
        self.counts = np.zeros(self.shape[::-1], np.int64)      # (nz, nx)

    def add(self, xz: np.ndarray) -> None:
        """Count floor positions (N, 2)."""
        if not len(xz):
            return
        ij = np.floor((xz - self.lo) / self.cell).astype(np.int64)
        ij = np.minimum(np.maximum(ij, 0), np.array(self.shape) - 1)
        np.add.at(self.counts, (ij[:, 1], ij[:, 0]), 1)


class LightField:
    """Time-averaged light on a floor grid (at 0.85 m): lamps and guards' carried lights,
    occluded, sampled from one running world (round robin over the batch) every
    ``every`` ticks, so the average runs over episodes and time.

    Parameters
    ----------
    arena : Arena
    cell : float
        Grid cell edge, metres.
    every : int
        Ticks between samples.
    """

    HEIGHT = 0.85

    def __init__(self, arena, cell: float = 0.5, every: int = 30):
        level = arena.level
        self.lo = np.asarray(level.world_min, float)
        hi = np.asarray(level.world_max, float)
        nx, nz = (int(v) for v in np.ceil((hi - self.lo) / cell).clip(1))
        xs = self.lo[0] + (np.arange(nx) + 0.5) * cell
        zs = self.lo[1] + (np.arange(nz) + 0.5) * cell
        X, Z = np.meshgrid(xs, zs)
        self.points = np.stack([X.ravel(), np.full(X.size, self.HEIGHT), Z.ravel()], -1)
        self.shape, self.cell, self.every = X.shape, float(cell), int(every)
        self.total = np.zeros(X.size)
        self.samples, self._tick, self._next = 0, 0, 0

    def maybe_add(self, batch: WorldBatch, active) -> None:
        self._tick += 1
        if self._tick % self.every:
            return
        idx = np.nonzero(active)[0]
        if not len(idx):
            return
        i = int(idx[self._next % len(idx)])
        self._next += 1
        w = batch.world(i)
        self.total += point_exposure(w.arena.occluders, w.lights(), self.points,
                                     w.level.ambient, guard_bodies(w.guard_pos))
        self.samples += 1

    @property
    def mean(self) -> np.ndarray:
        """(nz, nx) average exposure (ambient included); zeros before any sample."""
        return (self.total / max(self.samples, 1)).reshape(self.shape)


def _inputs_table(policies) -> np.ndarray:
    rows = [p.rows_array if isinstance(p, Playback) else np.zeros((0, INPUT_COLUMNS))
            for p in policies]
    T = max([1] + [len(r) for r in rows])
    table = np.zeros((len(rows), T + 1, INPUT_COLUMNS))   # the last row stays idle: past the end
    for i, r in enumerate(rows):
        table[i, :len(r)] = r
    return table, np.array([len(r) for r in rows])


def run_batch(level_path, policy: str | Sequence[str] = "planner", seeds: Sequence[int] = (0,),
              max_seconds: float = 120.0, record_inputs: bool = False,
              progress: Callable[[int, int], None] | None = None,
              coverage: Coverage | None = None,
              light: "LightField | None" = None) -> list[EpisodeResult]:
    """Play one episode per seed, all in one batched world.

    Parameters
    ----------
    level_path : str, Path, Level or Arena
    policy : str or sequence of str
        One of :data:`umbra.game.sim.POLICIES`, or one per seed.
    seeds : sequence of int
    max_seconds : float
        Game time after which a still running episode ends as 'timeout'.
    record_inputs : bool
        Keep each episode's input rows.
    progress : callable, optional
        ``progress(done, total)`` after each tick in which episodes finished.
    coverage : Coverage, optional
        Counts every playing world's floor position each tick.
    light : LightField, optional
        Samples the light field of one running world every ``light.every`` ticks.

    Returns
    -------
    list of EpisodeResult
        In seed order, equal to ``[run_episode(level_path, p, s, max_seconds) ...]``.
    """
    seeds, names = _checked(policy, seeds, max_seconds)
    if not seeds:
        return []
    arena = load_arena(level_path)
    B = len(seeds)
    pols = [make_policy(p, arena, s) for p, s in zip(names, seeds)]
    tab = np.array([isinstance(p, Playback) or n == "idle" for p, n in zip(pols, names)])
    table, _ = _inputs_table(pols)
    T = table.shape[1] - 1
    live_idx = np.nonzero(~tab)[0]
    batch = new_batch(arena, seeds)
    max_steps = int(round(max_seconds / DT))
    max_e = batch.exposure.copy()
    sightings = np.zeros(B, np.int64)
    seen_steps = np.zeros(B, np.int64)
    switches = np.zeros(B, np.int64)
    before = np.zeros((B, arena.n_guards), bool)
    rows = [[] for _ in range(B)] if record_inputs else None
    rb = np.arange(B)
    done = 0
    while True:
        active = (batch.status == PLAYING) & (batch.frame < max_steps)
        if not active.any():
            break
        inputs = table[rb, np.minimum(batch.frame, T)]
        for i in live_idx:
            if active[i]:
                inputs[i] = pols[i](_View(batch, i)).to_array()
        if rows is not None:
            for i in np.nonzero(active)[0]:
                rows[i].append(inputs[i].copy())
        batch = step_batch(batch, inputs, active=active)
        max_e = np.where(active, np.maximum(max_e, batch.exposure), max_e)
        sees = batch.guard_sees
        sightings += np.where(active, (sees & ~before).sum(axis=1), 0)
        seen_steps += active & sees.any(axis=1)
        switches += active & batch.player_switched
        before = np.where(active[:, None], sees, before)
        if coverage is not None:
            coverage.add(batch.player_pos[active])
        if light is not None:
            light.maybe_add(batch, active)
        if progress is not None:
            now = int(np.sum(~((batch.status == PLAYING) & (batch.frame < max_steps))))
            if now != done:
                done = now
                progress(done, B)
    return [_result(arena, batch, i, names[i], seeds[i], max_e[i], sightings[i], seen_steps[i],
                    None if rows is None else rows[i], switches[i]) for i in range(B)]


def _checked(policy, seeds, max_seconds) -> tuple[list[int], list[str]]:
    """:func:`run_batch`'s seeds and one policy name per seed, checked."""
    seeds = [check_seed(s) for s in seeds]
    names = [policy] * len(seeds) if isinstance(policy, str) else list(policy)
    if len(names) != len(seeds):
        raise ValueError(f"{len(names)} policies for {len(seeds)} seeds")
    for p in names:
        if p not in POLICIES:
            raise ValueError(f"unknown policy {p!r}; expected one of {', '.join(POLICIES)}")
    if not max_seconds > 0:
        raise ValueError(f"max_seconds must be > 0, got {max_seconds}")
    return seeds, names


def _result(arena, batch: WorldBatch, i: int, policy: str, seed: int, max_e, sightings,
            seen_steps, rows, switches=0) -> EpisodeResult:
    """World ``i``'s episode as an :class:`EpisodeResult`."""
    st = STATUSES[batch.status[i]]
    return EpisodeResult(
        level=arena.level.name, policy=policy, seed=int(seed),
        status="timeout" if st == "playing" else st,
        time=round(float(batch.time[i]), 9), steps=int(batch.frame[i]),
        max_exposure=float(max_e), times_seen=int(sightings), seen_steps=int(seen_steps),
        player_pos=tuple(float(v) for v in batch.player_pos[i]),
        guard_pos=tuple(tuple(float(v) for v in p) for p in batch.guard_pos[i]),
        caught_by=caught_by(arena, st, batch.guard_state[i]), switches=int(switches),
        inputs=None if rows is None else np.array(rows, float).reshape(-1, INPUT_COLUMNS))

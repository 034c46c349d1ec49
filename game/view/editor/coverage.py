"""Where the guards would see you: the share of one patrol cycle during which a player
standing on each floor cell would be raising a guard's meter, per stance.

The guards' poses come from the game itself: one world of the level is stepped
(:func:`umbra.game.world.update.step_batch`) through one patrol cycle -- until every
guard has walked its whole route once -- with the guards unable to perceive anyone (a
copy of the level's tuning with an unreachable ``see_threshold`` and no close range or
hearing), which is exactly how they walk while nobody is seen. At every sampled step,
all floor cells are one batch of worlds of the real level, each with its player
standing still on one cell (both stances in the same batch) and the guards at that
step's poses, and the compiled step's own stages
(:func:`umbra.game.world.compiled.step.lights`, then
:func:`~umbra.game.world.compiled.step.perceive`: the rules the game plays by, no copy
of them here) say which guards perceive each player: perceived means the meter rising
from zero, i.e. a positive fill rate. A cell's share is the fraction of sampled steps
with at least one guard perceiving it; a cell no sample saw but next to one that was is
evaluated at every step of the cycle, so a glimpse between samples is not missed there.

:class:`CoverageWorker` recomputes it in a background thread after each change (the
first computation in a process compiles or loads the kernels, as the game's warm-up
does).
"""

from __future__ import annotations

import dataclasses
import threading
from dataclasses import dataclass

import numpy as np

from umbra.game.world.arena import Arena
from umbra.game.world.compiled import step as compiled
from umbra.game.world.player import STANCE_NAMES, STANCE_SNEAK, STANCE_WALK
from umbra.game.world.state import DT
from umbra.game.world.update import new_batch, step_batch

MAX_CYCLE = 120.0       # s: a patrol longer than this is sampled over its first 120 s
STANCES = (STANCE_WALK, STANCE_SNEAK)   # standing (walk and sprint share the points)


class Cancelled(Exception):
    """A newer change replaced the level being computed."""


@dataclass
class CoverageMap:
    """Per floor cell (rows z, columns x), the share of the cycle in sight, per stance.

    Attributes
    ----------
    origin : (2,) array
        World minimum corner (x, z) of cell (0, 0).
    cell : float
        Cell edge, metres.
    share : dict
        Stance name ('walk', 'sneak') -> (nz, nx) float in 0..1; NaN where the player
        cannot stand (inside a box, or closer than its radius to one).
    walk : (nz, nx) bool
        Whether the cell centres are on the guards' walk grid (:attr:`Arena.paths`).
    grid_free, grid_origin, grid_cell
        That walk grid itself ((gz, gx) bool, rows z), for drawing.
    cycle : float
        Seconds of the cycle sampled; ``samples`` the number of sampled steps (the
        cells next to seen ones are evaluated at every step of the cycle).
    """

    origin: np.ndarray
    cell: float
    share: dict
    walk: np.ndarray
    cycle: float
    samples: int
    grid_free: np.ndarray = None
    grid_origin: np.ndarray = None
    grid_cell: float = 0.0

    def centres(self) -> np.ndarray:
        """(nz, nx, 2) floor coordinates of the cell centres."""
        nz, nx = self.walk.shape
        i, j = np.meshgrid(np.arange(nx), np.arange(nz))
        return self.origin + (np.stack([i, j], -1) + 0.5) * self.cell

    def at(self, xz, stance: str = "walk") -> float:
        """The share at floor point ``xz`` (NaN off the floor)."""
        ij = np.floor((np.asarray(xz, float) - self.origin) / self.cell).astype(int)
        s = self.share[stance]
        if not (0 <= ij[1] < s.shape[0] and 0 <= ij[0] < s.shape[1]):
            return float("nan")
        return float(s[ij[1], ij[0]])


def blind_level(level):
    """``level`` with guards that perceive nothing (they walk as while nobody is seen)."""
    t = dataclasses.replace(level.tuning, see_threshold=1000.0, close_radius=0.0,
                            noise_radius=0.0)
    return dataclasses.replace(level, tuning=t)


def guard_track(level, every: int = 6, cancel=None):
    """Guards' poses through one patrol cycle, every ``every`` 60 Hz steps.

    One world of :func:`blind_level` stepped by the game
    (:func:`umbra.game.world.update.step_batch`). Returns ``(time (T,), pos (T, G, 2),
    heading (T, G), sweep (T, G))`` -- the values the step's lights use at each
    sampled step (blind guards always patrol, at full sweep)."""
    batch = new_batch(Arena.from_level(blind_level(level)), [0])
    routes = batch.arena.routes
    out = ([], [], [], [])
    n = 0
    while True:
        batch = step_batch(batch, None, DT)
        n += 1
        if n % every == 0:
            for acc, v in zip(out, (batch.time, batch.guard_pos, batch.guard_heading,
                                    batch.guard_sweep)):
                acc.append(np.array(v[0], float))
            if cancel is not None and cancel():
                raise Cancelled
        done = np.all(batch.guard_progress[0] >= routes.length) if len(routes.length) else True
        if (done and n >= every) or n * DT >= MAX_CYCLE:
            break
    return tuple(np.array(a) for a in out)


def _cells(level, cell: float):
    lo = np.asarray(level.world_min, float)
    hi = np.asarray(level.world_max, float)
    nx, nz = (int(v) for v in np.ceil((hi - lo) / cell).clip(1))
    i, j = np.meshgrid(np.arange(nx), np.arange(nz))
    return lo, np.stack([i, j], -1).reshape(-1, 2) * cell + lo + cell / 2, (nz, nx)


def _still_players(arena, xz, stances) -> tuple:
    """B fresh worlds of ``arena`` (calm guards, empty meters) and the
    :class:`~umbra.game.world.compiled.step.Moved` of still players at ``xz`` (B, 2) in
    ``stances`` (B,), the guards' poses to be filled in per sampled step."""
    B, G = len(xz), arena.n_guards
    batch = new_batch(arena, [0]).take(np.zeros(B, np.int64))
    moved = compiled.Moved(
        player_pos=np.ascontiguousarray(xz, float), player_vel=np.zeros((B, 2)),
        player_stance=np.asarray(stances, np.int8), player_noise=np.zeros(B, bool),
        guard_pos=np.empty((B, G, 2)), guard_heading=np.empty((B, G)),
        guard_progress=batch.guard_progress, guard_timer=batch.guard_timer,
        guard_pause=batch.guard_pause, guard_wp=batch.guard_wp, guard_state=batch.guard_state,
        guard_searching=batch.guard_searching, events=None)
    return batch, moved


def perceived_counts(arena, stances, xz, track, steps, cancel=None, progress=None) -> np.ndarray:
    """(N,) how many of the track's ``steps`` (indices) some guard of ``arena`` perceives
    a still player at each floor point ``xz`` (N, 2) in ``stances`` (N,).

    The players are N worlds of one batch with the guards at the track's poses, put
    through the compiled step's own :func:`~umbra.game.world.compiled.step.lights` and
    :func:`~umbra.game.world.compiled.step.perceive`; perceived means the guard's meter
    rose from zero (a positive fill rate)."""
    times, gpos, ghead, gsweep = track
    B, G = len(xz), gpos.shape[1]
    counts = np.zeros(B)
    if B == 0 or G == 0:
        return counts
    batch, moved = _still_players(arena, xz, stances)
    playing = np.ones(B, bool)
    for n, k in enumerate(steps):
        if cancel is not None and cancel():
            raise Cancelled
        moved.guard_pos[:] = gpos[k]
        moved.guard_heading[:] = ghead[k]
        # The sweep the step starts from: blind guards patrol at full sweep, so the
        # lights' ramp keeps it where the track left it.
        now = dataclasses.replace(batch, guard_sweep=np.ascontiguousarray(
            np.broadcast_to(gsweep[k], (B, G))))
        lit = compiled.lights(now, moved, np.full(B, times[k]), DT, playing)
        sensed = compiled.perceive(now, moved, lit, DT, playing)
        counts += (sensed.guard_meter > 0).any(axis=1)
        if progress is not None:
            progress((n + 1) / len(steps))
    return counts


def compute(level, cell: float = 0.5, every: int = 6, cancel=None, progress=None) -> CoverageMap:
    """The :class:`CoverageMap` of a valid ``level``.

    Every ``every``-th step of the cycle is sampled for all cells (both stances in one
    batch); then the cells that no sample saw but that touch a seen one (where a glimpse
    between samples could hide) are evaluated at every step, and their share is that
    exact count.

    Parameters
    ----------
    level : Level
    cell : float
        Cell edge in metres (the player stands at each cell's centre).
    every : int
        Sample every ``every``-th step of the cycle (1: every step, everywhere).
    cancel : callable, optional
        Returns True to stop (raises :class:`Cancelled`).
    progress : callable, optional
        Called with the fraction done.
    """
    from scipy.ndimage import binary_dilation

    arena = Arena.from_level(level)
    lo, xz, shape = _cells(level, cell)
    grid = arena.paths.grid
    free = grid.is_free(xz)
    track = guard_track(level, 1, cancel)
    n = len(track[0])
    coarse = np.arange(every - 1, n, every) if n >= every else np.arange(n)
    idx = np.nonzero(free)[0]
    both = np.concatenate([idx] * len(STANCES))           # every free cell, once per stance
    row = np.repeat(np.arange(len(STANCES)), len(idx))
    stance = np.array(STANCES)
    share = np.full((len(STANCES), len(xz)), np.nan)

    def part(lo_, hi_):
        return None if progress is None else (lambda f: progress(lo_ + (hi_ - lo_) * f))

    share[row, both] = perceived_counts(arena, stance[row], xz[both], track, coarse, cancel,
                                        part(0.0, 0.8)) / max(len(coarse), 1)
    if len(coarse) < n:
        seen = np.nan_to_num(share, nan=0.0).reshape(len(STANCES), *shape) > 0
        near = binary_dilation(seen, np.ones((1, 3, 3)))
        edge = np.nonzero(((share == 0).reshape(seen.shape) & near).reshape(len(STANCES), -1))
        share[edge] = perceived_counts(arena, stance[edge[0]], xz[edge[1]], track,
                                       np.arange(n), cancel, part(0.8, 1.0)) / n
    out = {STANCE_NAMES[s]: share[k].reshape(shape) for k, s in enumerate(STANCES)}
    return CoverageMap(lo, float(cell), out, free.reshape(shape), float(track[0][-1]) if n else 0.0,
                       len(coarse), np.asarray(grid.free, bool).T.copy(),
                       np.asarray(grid.origin, float), float(grid.cell))


MAX_CELLS = 2000
"""Cells the editor's overlay aims at most: a bigger floor gets coarser cells."""


def overlay_cell(level, base: float = 0.5) -> float:
    """The overlay's cell edge for ``level``: ``base``, or the next 0.25 m multiple that
    keeps the floor under :data:`MAX_CELLS` cells (each change recomputes them all)."""
    size = np.asarray(level.world_max, float) - np.asarray(level.world_min, float)
    need = float(np.sqrt(size[0] * size[1] / MAX_CELLS))
    return max(base, float(np.ceil(need / 0.25) * 0.25))


class CoverageWorker:
    """Recomputes the coverage of the latest submitted level in a background thread.

    :meth:`submit` replaces whatever is being computed; :attr:`result` is the newest
    finished ``(revision, CoverageMap)``; :meth:`wait` blocks until the last submission
    is done (scripted runs draw what a user would see after waiting)."""

    def __init__(self, cell: float = 0.5, every: int = 6):
        self.cell, self.every = cell, every
        self.result = None
        self.error = None
        self.progress = 0.0
        self._want = None
        self._lock = threading.Condition()
        self._busy = False
        self._thread = threading.Thread(target=self._run, name="coverage", daemon=True)
        self._stop = False
        self._thread.start()

    def submit(self, revision: int, level) -> None:
        with self._lock:
            self._want = (revision, level)
            self._lock.notify_all()

    @property
    def pending(self) -> bool:
        with self._lock:
            return self._want is not None or self._busy

    def wait(self, timeout: float = 120.0) -> bool:
        with self._lock:
            return self._lock.wait_for(lambda: self._want is None and not self._busy, timeout)

    def close(self) -> None:
        with self._lock:
            self._stop = True
            self._want = None
            self._lock.notify_all()

    def _newer(self) -> bool:
        return self._want is not None or self._stop

    def _run(self) -> None:
        while True:
            with self._lock:
                self._lock.wait_for(lambda: self._want is not None or self._stop)
                if self._stop:
                    return
                (rev, level), self._want = self._want, None
                self._busy = True
            try:
                cov = None if level is None else compute(
                    level, overlay_cell(level, self.cell), self.every, cancel=self._newer,
                    progress=lambda f: setattr(self, "progress", f))
                with self._lock:
                    self.result, self.error = (rev, cov), None
            except Cancelled:
                pass
            except Exception as exc:   # shown in the editor, never a crash of its loop
                with self._lock:
                    self.error = f"coverage failed: {type(exc).__name__}: {exc}"
            finally:
                with self._lock:
                    self._busy = False
                    self._lock.notify_all()

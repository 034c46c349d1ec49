"""Headless episodes: play a level with a scripted policy, no window, no GL.

::

    from game.sim import run_episode, run_many

    r = run_episode("levels/warehouse.toml", "planner", seed=0, max_seconds=120)
    r.status, r.time, r.max_exposure          # ('escaped', 26.73, 0.31)
    rs = run_many("levels/warehouse.toml", "random", seeds=range(8), workers=2)

A policy turns the current world into the next step's inputs; :data:`POLICIES` are

* ``planner``: the stop-and-go search of :func:`game.planner.plan_escape`, planned once
  at the start of the episode (in the episode's own seeded world) and then played back;
* ``idle``: stand still at the start;
* ``random``: a seeded random walk (a new heading every 0.5-2 s, walking or sneaking);
* ``rush``: walk the shortest grid path straight to the exit, ignoring the guards;
* ``capture``: :func:`game.planner.plan_capture`, walking at the nearest guard (the
  losing run).

``run_episode(..., record_inputs=True)`` also keeps the (T, 4) input rows the episode
played (:attr:`EpisodeResult.inputs`); :func:`save_inputs` / :func:`load_inputs` write
and check them as ``.npy`` files and :func:`replay_inputs` steps them again from a fresh
world, bit-identically (``umbra sim --save-inputs``, ``umbra play --replay``).

Everything is deterministic: the world is seeded (:func:`game.world.new_world`), the
random walk draws from its own generator seeded from the episode seed, and
:func:`run_many` returns the same results, in seed order, for any number of worker
processes, and the same again with ``backend="ray"`` (one Ray task per seed; Ray is
an optional extra, imported only for that backend).

No GL here: this module imports numpy, scipy and the pure game modules only (a test
runs an episode in a subprocess and checks ``sys.modules``).
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from game.player import IDLE, Inputs
from game.world import DT, Arena, World, check_seed, new_world, step

POLICIES = ("planner", "idle", "random", "rush", "capture")
"""Names accepted by :func:`make_policy`."""

OUTCOMES = ("escaped", "caught", "timeout")

BACKENDS = ("process", "ray")
"""Backends of :func:`run_many`: worker processes, or Ray tasks (optional extra ``ray``)."""


@dataclass(frozen=True)
class EpisodeResult:
    """What happened in one headless episode (plain values: picklable, JSON-friendly).

    Attributes
    ----------
    level : str
        Level name.
    policy : str
    seed : int
    status : str
        'escaped', 'caught', or 'timeout' (still playing after ``max_seconds``).
    time : float
        Game seconds played.
    steps : int
        60 Hz steps played.
    max_exposure : float
        Highest light meter reading (:attr:`game.world.World.exposure`) of the episode.
    times_seen : int
        Sightings: how many times a guard started perceiving the player (a guard that
        keeps perceiving it for several steps counts once).
    seen_steps : int
        Steps on which at least one guard perceived the player.
    player_pos : tuple of float
        Final player floor position (x, z).
    guard_pos : tuple of tuple of float
        Final guard floor positions, in level order.
    inputs : (steps, 4) float array or None
        The input rows ``[move_x, move_z, sprint, sneak]`` played, one per step, when
        the episode was run with ``record_inputs=True`` (else None). Not part of
        equality, ``repr`` or :meth:`to_dict`.
    """

    level: str
    policy: str
    seed: int
    status: str
    time: float
    steps: int
    max_exposure: float
    times_seen: int
    seen_steps: int
    player_pos: tuple
    guard_pos: tuple
    inputs: np.ndarray | None = field(default=None, compare=False, repr=False)

    @property
    def won(self) -> bool:
        return self.status == "escaped"

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("inputs", None)
        d["player_pos"] = list(self.player_pos)
        d["guard_pos"] = [list(p) for p in self.guard_pos]
        return d


Policy = Callable[[World], Inputs]


# -- policies -------------------------------------------------------------------------
class _Playback:
    """Plays a fixed (T, 4) input sequence by frame, then stands still."""

    def __init__(self, rows: np.ndarray):
        self.rows = [Inputs.from_array(r) for r in np.asarray(rows, float).reshape(-1, 4)]

    def __call__(self, world: World) -> Inputs:
        return self.rows[world.frame] if world.frame < len(self.rows) else IDLE


class _Waypoints:
    """Walks a waypoint list (the rush policy)."""

    def __init__(self, waypoints, reach: float = 0.2):
        self.wps = np.asarray(waypoints, float).reshape(-1, 2)
        self.reach = reach
        self.k = 0

    def __call__(self, world: World) -> Inputs:
        from game.planner import towards

        if not len(self.wps):
            return IDLE
        p = world.player_pos
        while self.k < len(self.wps) - 1 and np.hypot(*(self.wps[self.k] - p)) < self.reach:
            self.k += 1
        return towards(p, self.wps[self.k])


class _RandomWalk:
    """A seeded random walk: hold a random heading and stance for 0.5-2 s, then redraw
    (sooner when a wall stops the player)."""

    def __init__(self, seed: int):
        # Its own stream, independent of the world's generator of the same seed.
        self.rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), 0x5EED])))
        self.until = -1
        self.inputs = IDLE

    def __call__(self, world: World) -> Inputs:
        stuck = world.frame > 0 and float(np.hypot(*world.player_vel)) < 0.05 and self.inputs != IDLE
        if world.frame >= self.until or stuck:
            a = self.rng.uniform(-math.pi, math.pi)
            sneak = bool(self.rng.random() < 0.3)
            self.inputs = Inputs(math.cos(a), math.sin(a), sneak=sneak)
            self.until = world.frame + int(self.rng.integers(30, 121))
        return self.inputs


def make_policy(name: str, arena: Arena, seed: int = 0) -> Policy:
    """A fresh policy for one episode.

    Parameters
    ----------
    name : str
        One of :data:`POLICIES`.
    arena : Arena
    seed : int
        The episode seed (the planner plans in the world of this seed; the random walk
        seeds its own generator from it).

    Returns
    -------
    callable
        ``policy(world) -> Inputs``; it may keep state, so use one per episode.
    """
    if name == "idle":
        return lambda world: IDLE
    if name == "random":
        return _RandomWalk(seed)
    if name == "rush":
        from game.planner import exit_centre

        path = arena.paths.path(arena.level.player_start, exit_centre(arena))
        return _Waypoints(np.zeros((0, 2)) if path is None else path)
    if name == "planner":
        from game.planner import plan_escape

        return _Playback(plan_escape(arena, seed=seed).inputs)
    if name == "capture":
        from game.planner import plan_capture

        return _Playback(plan_capture(arena, seed=seed).inputs)
    raise ValueError(f"unknown policy {name!r}; expected one of {', '.join(POLICIES)}")


# -- episodes -------------------------------------------------------------------------
_ARENAS: dict[str, Arena] = {}


def load_arena(level) -> Arena:
    """An :class:`Arena` from a level path, a :class:`Level` or an arena (returned as is).

    A file's arena is built once per process and reused (a worker runs many episodes
    of one level). Raises :class:`game.level_loader.LevelError` for a missing or broken
    level file, naming the path as given.
    """
    if isinstance(level, Arena):
        return level
    if isinstance(level, (str, Path)):
        from game.level import load_level

        key = str(Path(level).resolve())
        if key not in _ARENAS:
            if len(_ARENAS) >= 8:
                _ARENAS.clear()
            _ARENAS[key] = Arena.from_level(load_level(level))
        return _ARENAS[key]
    return Arena.from_level(level)


def run_episode(level_path, policy: str = "planner", seed: int = 0,
                max_seconds: float = 120.0, record_inputs: bool = False) -> EpisodeResult:
    """Play one episode headless.

    Parameters
    ----------
    level_path : str, Path, Level or Arena
        A level file (an arena is built once per file per process and reused), or a
        loaded level or arena.
    policy : str
        One of :data:`POLICIES`.
    seed : int
        World seed (and the policy's), ``0 .. 2**63 - 1`` (ValueError otherwise).
    max_seconds : float
        Game time after which a still running episode ends as 'timeout'.
    record_inputs : bool
        Keep the input rows played in :attr:`EpisodeResult.inputs`.

    Returns
    -------
    EpisodeResult
    """
    if policy not in POLICIES:
        raise ValueError(f"unknown policy {policy!r}; expected one of {', '.join(POLICIES)}")
    if not max_seconds > 0:
        raise ValueError(f"max_seconds must be > 0, got {max_seconds}")
    seed = check_seed(seed)
    arena = load_arena(level_path)
    act = make_policy(policy, arena, seed)
    world = new_world(arena, seed=seed)
    max_steps = int(round(max_seconds / DT))
    max_e = float(world.exposure)
    sightings = seen_steps = 0
    before = np.zeros(arena.n_guards, bool)
    rows = [] if record_inputs else None
    while world.status == "playing" and world.frame < max_steps:
        inp = act(world)
        if rows is not None:
            rows.append(inp.to_array())
        world = step(world, inp)
        max_e = max(max_e, float(world.exposure))
        sees = world.guard_sees
        sightings += int((sees & ~before).sum())
        seen_steps += bool(sees.any())
        before = sees
    return EpisodeResult(
        level=arena.level.name, policy=policy, seed=int(seed),
        status="timeout" if world.status == "playing" else world.status,
        time=round(float(world.time), 9), steps=int(world.frame), max_exposure=max_e,
        times_seen=sightings, seen_steps=seen_steps,
        player_pos=tuple(float(v) for v in world.player_pos),
        guard_pos=tuple(tuple(float(v) for v in p) for p in world.guard_pos),
        inputs=None if rows is None else np.array(rows, float).reshape(-1, 4))


def _job(path: str, policy: str, seed: int, max_seconds: float,
         record_inputs: bool = False) -> EpisodeResult:
    return run_episode(path, policy, seed, max_seconds, record_inputs)


def run_many(level_path, policy: str = "planner", seeds: Iterable[int] = (0,), workers: int = 1,
             max_seconds: float = 120.0,
             progress: Callable[[int, int, EpisodeResult], None] | None = None,
             record_inputs: bool = False, backend: str = "process",
             ray_address: str | None = None) -> list[EpisodeResult]:
    """Play one episode per seed, in parallel worker processes or as Ray tasks.

    Parameters
    ----------
    level_path : str or Path
        Level file (loaded and checked here first, so a broken level fails before
        any worker starts).
    policy : str
    seeds : iterable of int
    workers : int
        Worker processes (:class:`concurrent.futures.ProcessPoolExecutor`); 1 runs every
        episode in this process. With ``backend="ray"`` and a local Ray started here,
        the CPUs that Ray gets (``num_cpus``); ignored when joining an existing cluster.
    max_seconds : float
    progress : callable, optional
        ``progress(done, total, result)``, called in this process as each episode
        finishes (in completion order).
    record_inputs : bool
        Keep each episode's input rows (:attr:`EpisodeResult.inputs`).
    backend : {'process', 'ray'}
        ``'ray'`` runs one Ray task per seed (``pip install 'umbra[ray]'``); each task
        loads the level from its path, so on a multi-node cluster the level file and
        this package must exist at the same path on every node. Ray is imported only
        here, only for this backend.
    ray_address : str, optional
        With ``backend="ray"``: an existing cluster to join (``"auto"``, ``"host:port"``,
        ``"ray://host:10001"``). None starts a local Ray for this call (and shuts it down
        afterwards) unless Ray is already initialized in this process, which is reused
        as is.

    Returns
    -------
    list of EpisodeResult
        In the order of ``seeds``, identical for any ``workers`` and either backend.

    Raises
    ------
    ImportError
        ``backend="ray"`` without Ray installed (the message names the extra).
    """
    seeds = [int(s) for s in seeds]
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if policy not in POLICIES:
        raise ValueError(f"unknown policy {policy!r}; expected one of {', '.join(POLICIES)}")
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; expected one of {', '.join(BACKENDS)}")
    if ray_address is not None and backend != "ray":
        raise ValueError("ray_address is only used with backend='ray'")
    for s in seeds:
        check_seed(s)   # before any worker or Ray starts
    load_arena(level_path)  # fail early on a bad level, before any worker starts
    path = str(Path(level_path).resolve())
    total = len(seeds)
    if backend == "ray":
        return _run_ray(path, policy, seeds, workers, max_seconds, progress, record_inputs,
                        ray_address)
    results: list[EpisodeResult | None] = [None] * total
    if workers == 1 or total <= 1:
        for i, s in enumerate(seeds):
            results[i] = run_episode(path, policy, s, max_seconds, record_inputs)
            if progress:
                progress(i + 1, total, results[i])
        return results
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(max_workers=min(workers, total)) as pool:
        futures = {pool.submit(_job, path, policy, s, max_seconds, record_inputs): i for i, s in enumerate(seeds)}
        for n, fut in enumerate(as_completed(futures), 1):
            i = futures[fut]
            results[i] = fut.result()
            if progress:
                progress(n, total, results[i])
    return results


def _import_ray():
    try:
        import ray
    except ImportError as exc:
        raise ImportError("backend='ray' needs Ray, which is not installed: "
                          "pip install 'umbra[ray]'") from exc
    return ray


def _run_ray(path: str, policy: str, seeds: list[int], workers: int, max_seconds: float,
             progress, record_inputs: bool, ray_address: str | None) -> list[EpisodeResult]:
    """:func:`run_many` on Ray: one task per seed, gathered with ``ray.wait``."""
    import logging

    ray = _import_ray()
    started = not ray.is_initialized()
    if started:
        kw = dict(include_dashboard=False, log_to_driver=False, ignore_reinit_error=True,
                  logging_level=logging.WARNING)
        if ray_address:
            ray.init(address=ray_address, **kw)
        else:
            # Workers import this package from the same place as this process does (an
            # editable install elsewhere on the worker's sys.path must not win).
            root = str(Path(__file__).resolve().parent.parent)
            pp = os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)
            ray.init(address=None, num_cpus=workers,
                     runtime_env={"env_vars": {"PYTHONPATH": pp}}, **kw)
    try:
        task = ray.remote(num_cpus=1)(_job)
        refs = {task.remote(path, policy, s, max_seconds, record_inputs): i
                for i, s in enumerate(seeds)}
        total = len(seeds)
        results: list[EpisodeResult | None] = [None] * total
        pending = list(refs)
        done = 0
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                r = ray.get(ref)
                if r.inputs is not None:
                    # ray.get may hand back a read-only view into Ray's shared-memory
                    # store; keep an own copy, valid after ray.shutdown().
                    r = replace(r, inputs=np.array(r.inputs, float))
                i = refs[ref]
                results[i] = r
                done += 1
                if progress:
                    progress(done, total, r)
        return results
    finally:
        if started:
            ray.shutdown()


def summarize(results: list[EpisodeResult]) -> dict:
    """Counts per outcome and the mean game time of the won episodes (None if none)."""
    won = [r for r in results if r.won]
    return {"episodes": len(results), "won": len(won),
            "caught": sum(r.status == "caught" for r in results),
            "timeout": sum(r.status == "timeout" for r in results),
            "mean_time_won": (sum(r.time for r in won) / len(won)) if won else None,
            "mean_time": (sum(r.time for r in results) / len(results)) if results else None}


# -- input files ----------------------------------------------------------------------
def check_inputs(rows, what: str = "inputs") -> np.ndarray:
    """``rows`` as a (T, 4) float64 array of finite ``[move_x, move_z, sprint, sneak]``.

    Raises
    ------
    ValueError
        With a one-line message naming ``what`` when the shape is not (T, 4), the
        values are not numbers, or any is NaN or infinite.
    """
    try:
        a = np.asarray(rows)
    except Exception as exc:  # ragged lists and the like
        raise ValueError(f"{what}: not an array ({type(exc).__name__})") from None
    if a.dtype == object or not (np.issubdtype(a.dtype, np.number) or a.dtype == bool):
        raise ValueError(f"{what}: expected numbers, got dtype {a.dtype}")
    if a.ndim != 2 or a.shape[1] != 4:
        raise ValueError(f"{what}: expected shape (T, 4) rows [move_x, move_z, sprint, sneak], "
                         f"got {a.shape}")
    if np.iscomplexobj(a):
        raise ValueError(f"{what}: expected real numbers, got dtype {a.dtype}")
    a = a.astype(float)
    bad = ~np.isfinite(a)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise ValueError(f"{what}: row {r} column {c} is {a[r, c]} (values must be finite)")
    return a


def save_inputs(path, rows) -> Path:
    """Write input rows as a ``.npy`` file (checked with :func:`check_inputs`); returns the path."""
    p = Path(path)
    np.save(p, check_inputs(rows), allow_pickle=False)
    return p


def load_inputs(path) -> np.ndarray:
    """Read and check a ``.npy`` file of input rows.

    Raises
    ------
    ValueError
        One line: the file is missing or unreadable, is not a ``.npy`` array (pickled
        objects are refused), or fails :func:`check_inputs`.
    """
    p = Path(path)
    try:
        a = np.load(p, allow_pickle=False)
    except FileNotFoundError:
        raise ValueError(f"{p}: no such file") from None
    except IsADirectoryError:
        raise ValueError(f"{p}: is a folder, not a .npy file") from None
    except OSError as exc:
        raise ValueError(f"{p}: cannot read: {exc.strerror or exc}") from None
    except (ValueError, EOFError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(f"{p}: not a .npy array of input rows ({msg})") from None
    if not isinstance(a, np.ndarray):   # an .npz archive
        raise ValueError(f"{p}: not a .npy array of input rows (an .npz archive)")
    return check_inputs(a, str(p))


def replay_inputs(level, rows, seed: int = 0) -> World:
    """Step ``rows`` from ``new_world(level, seed)``, one per 60 Hz step, stopping when the
    episode ends; returns the last world (the window's ``--replay`` does the same steps)."""
    world = new_world(load_arena(level), seed=seed)
    for r in check_inputs(rows):
        if world.status != "playing":
            break
        world = step(world, r)
    return world


__all__ = ["POLICIES", "OUTCOMES", "BACKENDS", "EpisodeResult", "make_policy", "load_arena", "run_episode",
           "run_many", "summarize", "check_inputs", "save_inputs", "load_inputs", "replay_inputs"]

"""Many headless episodes: :func:`run_many` over batched worlds, worker processes or Ray tasks.

Episodes are played in chunks of up to ``batch_size`` worlds, each chunk one batched
world (:func:`umbra.game.sim.batched.run_batch`: one compiled step per tick for all its
episodes). A chunk runs in this process, in a worker process, or as one Ray task, so a
task carries a batch of episodes rather than one. :func:`run_many` returns the same
results, in seed order, for any chunking, worker count and backend (the batched world is
bit-identical to single worlds). Ray is an optional extra, imported only for that
backend; its tasks carry the level's content (TOML text and mesh bytes), not its path,
and the game's packages travel with the job (``runtime_env`` ``py_modules``), so
cluster nodes need neither the checkout nor the level files. No GL here.
"""

from __future__ import annotations

import hashlib
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from umbra.game.agents.scripted import POLICIES
from umbra.game.sim.batched import run_batch
from umbra.game.sim.episodes import EpisodeResult, load_arena
from umbra.game.world import check_seed

BACKENDS = ("process", "ray")
"""Backends of :func:`run_many`: worker processes, or Ray tasks (optional extra ``ray``)."""

BATCH_SIZE = 256
"""Default largest number of episodes stepped together in one batched world."""


def _job(path: str, policy: str, seeds: list[int], max_seconds: float,
         record_inputs: bool = False) -> list[EpisodeResult]:
    return run_batch(path, policy, seeds, max_seconds, record_inputs)


# -- level content for tasks that do not share this disk -----------------------------
def level_package(path) -> dict:
    """A level file and the mesh files it uses, as bytes (what a remote task needs)."""
    from umbra.game.level.loader import load_level

    path = Path(path).resolve()
    level = load_level(path)
    files = {}
    for m in level.meshes:
        mp = Path(m.path).resolve()
        try:
            rel = mp.relative_to(path.parent)
        except ValueError:   # the loader keeps meshes inside the level's folder
            raise ValueError(f"{path}: mesh {mp} is outside the level's folder") from None
        files[str(rel)] = mp.read_bytes()
    return {"name": path.name, "toml": path.read_bytes(), "files": files}


_UNPACKED: dict[str, str] = {}


def unpack_level(pkg: dict) -> str:
    """Write a :func:`level_package` into a temporary folder (once per content per
    process) and return the level file's path there."""
    h = hashlib.sha256(pkg["toml"])
    for k in sorted(pkg["files"]):
        h.update(k.encode())
        h.update(pkg["files"][k])
    key = h.hexdigest()
    if key not in _UNPACKED:
        root = Path(tempfile.mkdtemp(prefix="umbra-level-"))
        (root / pkg["name"]).write_bytes(pkg["toml"])
        for rel, data in pkg["files"].items():
            f = root / rel
            f.parent.mkdir(parents=True, exist_ok=True)
            f.write_bytes(data)
        _UNPACKED[key] = str(root / pkg["name"])
    return _UNPACKED[key]


def _remote_job(pkg: dict, policy: str, seeds: list[int], max_seconds: float,
                record_inputs: bool = False) -> list[EpisodeResult]:
    return run_batch(unpack_level(pkg), policy, seeds, max_seconds, record_inputs)


def _chunks(seeds: list[int], batch_size: int, parts: int) -> list[list[int]]:
    n = len(seeds)
    k = min(n, max(parts, -(-n // batch_size)))
    bounds = np.linspace(0, n, k + 1).round().astype(int)
    return [seeds[a:b] for a, b in zip(bounds[:-1], bounds[1:]) if b > a]


def run_many(level_path, policy: str = "planner", seeds: Iterable[int] = (0,), workers: int = 1,
             max_seconds: float = 120.0,
             progress: Callable[[int, int, EpisodeResult | None], None] | None = None,
             record_inputs: bool = False, backend: str = "process",
             ray_address: str | None = None, batch_size: int = BATCH_SIZE) -> list[EpisodeResult]:
    """Play one episode per seed, in batched worlds here, in worker processes or as Ray tasks.

    Parameters
    ----------
    level_path : str or Path
        Level file (loaded and checked here first, so a broken level fails before
        any worker starts).
    policy : str
    seeds : iterable of int
    workers : int
        Worker processes (:class:`concurrent.futures.ProcessPoolExecutor`); 1 runs every
        chunk in this process. With ``backend="ray"`` and a local Ray started here,
        the CPUs that Ray gets (``num_cpus``); ignored when joining an existing cluster.
        The seeds are cut into at least ``workers`` chunks.
    max_seconds : float
    progress : callable, optional
        ``progress(done, total, result)``, called in this process once per episode as
        it finishes (completion order). In this process (``workers=1``) a chunk's
        episodes finish inside one step loop, and ``result`` is None there.
    record_inputs : bool
        Keep each episode's input rows (:attr:`EpisodeResult.inputs`).
    backend : {'process', 'ray'}
        ``'ray'`` runs one Ray task per chunk (``pip install 'umbra[ray]'``); a task
        gets the level's content, not its path. Ray is imported only here.
    ray_address : str, optional
        With ``backend="ray"``: an existing cluster to join (``"auto"``, ``"host:port"``,
        ``"ray://host:10001"``). None starts a local Ray for this call (and shuts it down
        afterwards) unless Ray is already initialized in this process, which is reused
        as is.
    batch_size : int
        Most episodes per batched world.

    Returns
    -------
    list of EpisodeResult
        In the order of ``seeds``, identical for any ``workers``, ``batch_size`` and
        either backend.

    Raises
    ------
    ImportError
        ``backend="ray"`` without Ray installed (the message names the extra).
    """
    seeds = [int(s) for s in seeds]
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if batch_size < 1:
        raise ValueError(f"batch_size must be >= 1, got {batch_size}")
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
    if not total:
        return []
    if backend == "ray":
        chunks = _chunks(seeds, batch_size, workers)
        return _run_ray(path, policy, chunks, workers, max_seconds, progress, record_inputs,
                        ray_address, total)
    if workers == 1 or total <= 1:
        return _run_here(path, policy, seeds, batch_size, max_seconds, progress, record_inputs)
    return _run_processes(path, policy, seeds, batch_size, workers, max_seconds, progress,
                          record_inputs)


def _run_here(path, policy, seeds, batch_size, max_seconds, progress, record_inputs):
    """:func:`run_many`'s chunks one after another in this process."""
    total = len(seeds)
    results: list[EpisodeResult | None] = [None] * total
    done, start = 0, 0
    for chunk in _chunks(seeds, batch_size, 1):
        def tick(d, _n, base=done):
            if progress:
                progress(base + d, total, None)
        got = run_batch(path, policy, chunk, max_seconds, record_inputs, progress=tick)
        results[start:start + len(chunk)] = got
        start += len(chunk)
        done += len(chunk)
    return results


def _run_processes(path, policy, seeds, batch_size, workers, max_seconds, progress,
                   record_inputs):
    """:func:`run_many`'s chunks over worker processes (results in seed order)."""
    from concurrent.futures import ProcessPoolExecutor, as_completed

    total = len(seeds)
    results: list[EpisodeResult | None] = [None] * total
    chunks = _chunks(seeds, batch_size, workers)
    starts = np.concatenate([[0], np.cumsum([len(c) for c in chunks])[:-1]])
    with ProcessPoolExecutor(max_workers=min(workers, len(chunks))) as pool:
        futures = {pool.submit(_job, path, policy, c, max_seconds, record_inputs): int(a)
                   for c, a in zip(chunks, starts)}
        n = 0
        for fut in as_completed(futures):
            a = futures[fut]
            for j, r in enumerate(fut.result()):
                results[a + j] = r
                n += 1
                if progress:
                    progress(n, total, r)
    return results


def _import_ray():
    try:
        import ray
    except ImportError as exc:
        raise ImportError("backend='ray' needs Ray, which is not installed: "
                          "pip install 'umbra[ray]'") from exc
    return ray


def runtime_env() -> dict:
    """Ray ``runtime_env`` that ships this game's packages (``engine``, ``game``) with the job."""
    root = Path(__file__).resolve().parent.parent.parent
    return {"py_modules": [str(root / "engine"), str(root / "game")],
            "excludes": ["__pycache__", "*.pyc"]}


def _run_ray(path: str, policy: str, chunks: list[list[int]], workers: int, max_seconds: float,
             progress, record_inputs: bool, ray_address: str | None,
             total: int) -> list[EpisodeResult]:
    """:func:`run_many` on Ray: one task per chunk of seeds, gathered with ``ray.wait``."""
    import logging

    ray = _import_ray()
    started = not ray.is_initialized()
    if started:
        kw = dict(include_dashboard=False, log_to_driver=False, ignore_reinit_error=True,
                  logging_level=logging.WARNING, runtime_env=runtime_env())
        if ray_address:
            ray.init(address=ray_address, **kw)
        else:
            ray.init(address=None, num_cpus=workers, **kw)
    try:
        pkg = ray.put(level_package(path))
        task = ray.remote(num_cpus=1)(_remote_job)
        starts = np.concatenate([[0], np.cumsum([len(c) for c in chunks])[:-1]])
        refs = {task.remote(pkg, policy, c, max_seconds, record_inputs): int(a)
                for c, a in zip(chunks, starts)}
        results: list[EpisodeResult | None] = [None] * total
        pending = list(refs)
        done = 0
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                a = refs[ref]
                for j, r in enumerate(ray.get(ref)):
                    if r.inputs is not None:
                        # ray.get may hand back a read-only view into Ray's shared-memory
                        # store; keep an own copy, valid after ray.shutdown().
                        r = replace(r, inputs=np.array(r.inputs, float))
                    results[a + j] = r
                    done += 1
                    if progress:
                        progress(done, total, r)
        return results
    finally:
        if started:
            ray.shutdown()


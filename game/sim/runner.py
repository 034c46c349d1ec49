"""Many headless episodes: :func:`run_many` over worker processes or Ray tasks.

:func:`run_many` returns the same results, in seed order, for any number of worker
processes, and the same again with ``backend="ray"`` (Ray is an optional extra,
imported only for that backend). No GL here.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from game.agents.scripted import POLICIES
from game.sim.episodes import EpisodeResult, load_arena, run_episode
from game.world import check_seed

BACKENDS = ("process", "ray")
"""Backends of :func:`run_many`: worker processes, or Ray tasks (optional extra ``ray``)."""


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

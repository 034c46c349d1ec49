"""Kernels on parts of a batch in threads at the same time.

The step's kernels are compiled with ``nogil`` and a world's stages read and write only
its own rows, so a batch cut into runs of worlds can have each run's call in its own
thread: the same bits as one call over the whole batch, in less wall time where the
process has more than one CPU. :func:`threads` says how many (``UMBRA_THREADS``, else
the CPUs this process may use); :func:`parts_of` cuts B worlds, :func:`split_runs` cuts a
mixed batch's runs of levels (:mod:`umbra.game.world.compiled.mixed`) at run
boundaries; :func:`run_parts` makes the calls, the last in the calling thread.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

MIN_PART = 64
"""Fewest worlds a thread takes (handing a call to a thread costs about what 5-10
worlds' step does)."""

_POOL: list = [None, 0, 0]   # the worker threads, how many, the process that made them


def threads() -> int:
    """Threads a batch's kernels may use: the environment variable ``UMBRA_THREADS``,
    else the CPUs this process may use.

    Raises
    ------
    ValueError
        ``UMBRA_THREADS`` is not a whole number >= 1.
    """
    got = os.environ.get("UMBRA_THREADS")
    if got is None:
        cpus = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
        return max(1, len(cpus) if cpus is not None else (os.cpu_count() or 1))
    try:
        n = int(got)
    except ValueError:
        n = 0
    if n < 1:
        raise ValueError(f"UMBRA_THREADS must be a whole number >= 1, got {got!r}")
    return n


def parts_of(B: int, n: int) -> list:
    """``B`` worlds cut into at most ``n`` runs of at least :data:`MIN_PART` (slices, in
    order, covering ``0 .. B - 1``; one run where ``B`` is small)."""
    k = max(1, min(n, B // MIN_PART))
    cuts = [B * i // k for i in range(k + 1)]
    return [slice(cuts[i], cuts[i + 1]) for i in range(k)]


def split_runs(runs: np.ndarray, slots: np.ndarray, n: int) -> list:
    """A mixed batch's runs (``runs`` (R + 1,) each run's first world and the end,
    ``slots`` (R,)) cut at run boundaries into at most ``n`` parts of about equal worlds
    (no more parts than ``B // MIN_PART``; each cut at the run boundary nearest its
    share, so long runs make parts uneven): a list of ``(runs, slots)`` views, one part
    where the batch is small."""
    B = int(runs[-1])
    k = max(1, min(n, B // MIN_PART, len(slots)))
    if k == 1:
        return [(runs, slots)]
    want = np.array([B * i // k for i in range(1, k)])
    at = np.searchsorted(runs, want)   # the first run starting at or after each cut...
    at -= (want - runs[at - 1]) < (runs[at] - want)   # ...or the one before, if nearer
    cuts = [0] + sorted(set(int(a) for a in at if 0 < a < len(slots))) + [len(slots)]
    return [(runs[a:b + 1], slots[a:b]) for a, b in zip(cuts[:-1], cuts[1:])]


def run_parts(kernel, calls: list) -> list:
    """``kernel(*call)`` of each call, the last in this thread and the others in worker
    threads at the same time; their results in order."""
    if len(calls) == 1:
        return [kernel(*calls[0])]
    pool, size, pid = _POOL
    # A new pool where none is big enough, and in a forked child (its parent's
    # threads did not come with it: a full pool's queue would never be served).
    if pool is None or size < len(calls) - 1 or pid != os.getpid():
        pool = ThreadPoolExecutor(max_workers=len(calls) - 1, thread_name_prefix="umbra-step")
        _POOL[:] = pool, len(calls) - 1, os.getpid()
    futures = [pool.submit(kernel, *c) for c in calls[:-1]]
    last = kernel(*calls[-1])
    return [f.result() for f in futures] + [last]


def run_mixed(kernel, runs: np.ndarray, slots: np.ndarray, *args, n: int) -> list:
    """A mixed driver ``kernel(runs, slots, *args)`` on the parts :func:`split_runs`
    makes for ``n`` threads, at the same time; each part's result in order."""
    parts = split_runs(runs, slots, n)
    return run_parts(kernel, [(r, s) + args for r, s in parts])

"""Keeps numba's disk cache of the step's kernels true to their sources.

numba keys a cached kernel on its own file only: a kernel that calls a helper from
another file (the box tests of :mod:`umbra.game.world.compiled.common`, the cone of
:mod:`umbra.game.world.compiled.sight` that :mod:`umbra.game.rl.jit_observe` uses) would go on running the
helper's old code after the helper's file was edited, with nothing to show for it but
wrong numbers. :func:`refresh` hashes every kernel source file together and, when the
hash differs from the one stored beside the cache, deletes the cached kernels of all of
them (the next call recompiles, ~15 s, once). :mod:`umbra.game.world` calls it on import, before
any kernel can be loaded.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]

SOURCES = ("game/world/compiled/common.py", "game/world/compiled/move.py",
           "game/world/compiled/mesh_walls.py", "game/world/compiled/sight.py",
           "game/world/compiled/gridline.py", "game/world/compiled/lamps.py",
           "game/world/compiled/paths.py", "game/world/compiled/mixed.py",
           "game/world/compiled/padded.py",
           "game/rl/jit_observe.py", "game/rl/jit_step.py")
"""Every file with kernels, relative to the package root: an edit to any of them clears
the cached kernels of all of them (the simple rule; a finer one would track calls)."""

STAMP = "game/world/compiled/__pycache__/jit_sources.sha256"


def sources_digest(root: Path = ROOT) -> str:
    """SHA-256 of the kernel source files (their paths and bytes, in order)."""
    h = hashlib.sha256()
    for rel in SOURCES:
        h.update(rel.encode())
        h.update(b"\0")
        h.update((root / rel).read_bytes())
    return h.hexdigest()


def refresh(root: Path = ROOT) -> bool:
    """Delete the cached kernels if any kernel source changed since the last call.

    Parameters
    ----------
    root : Path
        The tree holding :data:`SOURCES` and their ``__pycache__`` folders.

    Returns
    -------
    bool
        True when the cache was cleared (the sources changed, or no stamp was stored).
        False when nothing changed, and also where the tree cannot be written (a
        read-only install: numba then caches in its user-wide directory, which this
        does not reach).
    """
    try:
        digest = sources_digest(root)
    except OSError:       # a source missing (an installed tree without them): nothing to guard
        return False
    stamp = root / STAMP
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    tmp = stamp.with_name(f"{stamp.name}.{os.getpid()}.tmp")   # one per process (xdist)
    try:
        for rel in SOURCES:   # numba names a file's cached kernels after it, beside it
            src = root / rel
            for f in (src.parent / "__pycache__").glob(src.stem + ".*.nb[ic]"):
                f.unlink(missing_ok=True)
        stamp.parent.mkdir(parents=True, exist_ok=True)
        # Written last, whole (rename): an interrupted clear is redone on the next import.
        tmp.write_text(digest)
        tmp.replace(stamp)
    except OSError:
        tmp.unlink(missing_ok=True)
        return False
    return True

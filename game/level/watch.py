"""Watching a level file (and the mesh files it names) for changes while it is edited.

``umbra level watch`` re-checks and redraws the map, and ``umbra play --watch`` reloads
the level, whenever :meth:`FileWatch.changed` says so. Polling ``stat`` (modification
time and size of each file) needs no extra dependency and works the same on every
system and editor, including those that save by writing a new file and renaming it.
"""

from __future__ import annotations

import time
import tomllib
from pathlib import Path

from umbra.game.level.limits import MAX_LEVEL_BYTES


def level_files(path) -> list[Path]:
    """The level file and every mesh file its ``[[mesh]]`` tables name (as written,
    relative to the level's folder; missing ones included, so creating one counts as a
    change). A file that does not parse yields only itself."""
    path = Path(path)
    files = [path]
    try:
        if path.stat().st_size > MAX_LEVEL_BYTES:
            return files
        doc = tomllib.loads(path.read_text("utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
        return files
    meshes = doc.get("mesh", [])
    if isinstance(meshes, list):
        for t in meshes:
            f = t.get("file") if isinstance(t, dict) else None
            if isinstance(f, str) and f and not Path(f).is_absolute():
                files.append(path.parent / f)
    return files


def _stamp(p: Path):
    try:
        st = p.stat()
    except OSError:
        return None
    return (st.st_mtime_ns, st.st_size)


class FileWatch:
    """Change detector for a level and its meshes.

    Parameters
    ----------
    path : path-like
        The level file.
    min_interval : float
        Seconds between two looks at the files (:meth:`changed` returns False in
        between without touching the disk), so a game loop may call it every frame.
    """

    def __init__(self, path, min_interval: float = 0.25):
        self.path = Path(path)
        self.min_interval = float(min_interval)
        self._next = 0.0
        self.files = level_files(self.path)
        self._stamps = [_stamp(p) for p in self.files]

    def changed(self) -> bool:
        """Whether any watched file was written, created or removed since the last call
        that returned True (or since construction). The list of mesh files is re-read
        after each change."""
        now = time.monotonic()
        if now < self._next:
            return False
        self._next = now + self.min_interval
        stamps = [_stamp(p) for p in self.files]
        if stamps == self._stamps:
            return False
        self.files = level_files(self.path)
        self._stamps = [_stamp(p) for p in self.files]
        return True

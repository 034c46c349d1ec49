"""Saved progress: finished levels, best times and settings, as versioned JSON.

The file is ``progress.json`` in the user's data folder (:func:`data_dir`:
``platformdirs.user_data_path("umbra")``, or ``$UMBRA_DATA_DIR``). It is written
atomically (a temporary file in the same folder, flushed, then renamed over the old
one), so a crash mid-write leaves the previous file whole.

Nothing here may stop the game: a file that is not JSON, is cut short, has the wrong
shape or was written by a newer Umbra (``version`` above :data:`VERSION`) is moved
aside (``progress.json.bad-<stamp>``) with a one-line warning and the game starts from
defaults; a folder that cannot be written gives a warning and the game plays on
without saving. No pygame or GL here.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

VERSION = 1
"""The file format's version; a file with a higher one is set aside, never misread."""

FILE_NAME = "progress.json"
ENV_DATA_DIR = "UMBRA_DATA_DIR"
QUALITIES = ("low", "medium", "high")
FPS_TARGETS = (0.0, 20.0, 30.0, 45.0, 60.0)


def data_dir() -> Path:
    """The folder of the progress file and the player's own levels (``levels/``)."""
    override = os.environ.get(ENV_DATA_DIR)
    if override:
        return Path(override).expanduser()
    import platformdirs

    return Path(platformdirs.user_data_path("umbra", appauthor=False))


@dataclass(frozen=True)
class Settings:
    """What the Settings menu changes.

    Attributes
    ----------
    quality : str
        Renderer preset of the levels started from the menu (one of :data:`QUALITIES`).
    fps : float
        Frame-rate target of the adaptive resolution (0: off).
    volume : float
        Master volume, 0..1.
    muted : bool
        M toggles it.
    mouse_sensitivity : float
        Camera turn (radians) per 100 pixels of mouse motion with a button held.
    """

    quality: str = "medium"
    fps: float = 30.0
    volume: float = 0.7
    muted: bool = False
    mouse_sensitivity: float = 0.5

    @classmethod
    def from_dict(cls, d: dict) -> "Settings":
        """Settings from stored values; a missing or out-of-range value takes its default."""
        base = cls()
        out = {}
        q = d.get("quality")
        out["quality"] = q if q in QUALITIES else base.quality
        out["fps"] = _number(d.get("fps"), base.fps, 0.0, 240.0)
        out["volume"] = _number(d.get("volume"), base.volume, 0.0, 1.0)
        out["muted"] = d["muted"] if isinstance(d.get("muted"), bool) else base.muted
        out["mouse_sensitivity"] = _number(d.get("mouse_sensitivity"), base.mouse_sensitivity, 0.05, 5.0)
        return cls(**out)


def _number(v, default: float, lo: float, hi: float) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
        return default
    return float(v)


@dataclass(frozen=True)
class LevelRecord:
    """One level's record: runs started, escapes, the best escape time (s) or None."""

    attempts: int = 0
    escapes: int = 0
    best_time: float | None = None

    @property
    def finished(self) -> bool:
        return self.escapes > 0


@dataclass
class Progress:
    """Everything saved: a record per level (by key: a campaign level's name or a
    file path) and the settings."""

    levels: dict = field(default_factory=dict)
    settings: Settings = field(default_factory=Settings)

    def record_of(self, key: str) -> LevelRecord:
        return self.levels.get(key, LevelRecord())

    def finished(self, key: str) -> bool:
        return self.record_of(key).finished

    def record_run(self, key: str, status: str, seconds: float) -> tuple[float | None, bool]:
        """Count one ended run; returns (the best time before it, whether it beat that)."""
        old = self.record_of(key)
        escaped = status == "escaped"
        beat = escaped and (old.best_time is None or seconds < old.best_time)
        self.levels[key] = LevelRecord(
            attempts=old.attempts + 1, escapes=old.escapes + int(escaped),
            best_time=round(float(seconds), 4) if beat else old.best_time)
        return old.best_time, beat

    def to_json(self) -> dict:
        return {"version": VERSION,
                "levels": {k: asdict(r) for k, r in sorted(self.levels.items())},
                "settings": asdict(self.settings)}

    @classmethod
    def from_json(cls, data) -> "Progress":
        """Decode a stored file's data.

        Raises
        ------
        ValueError
            When it is not a progress file of this or an older version (the message says
            why, in a few words).
        """
        if not isinstance(data, dict) or not isinstance(data.get("version"), int):
            raise ValueError("not a progress file")
        if data["version"] > VERSION:
            raise ValueError(f"written by a newer Umbra (format {data['version']}, this one reads {VERSION})")
        levels = data.get("levels", {})
        if not isinstance(levels, dict):
            raise ValueError("'levels' is not a table")
        out = {}
        for key, rec in levels.items():
            if not isinstance(rec, dict):
                raise ValueError(f"level {key!r} is not a table")
            best = rec.get("best_time")
            out[str(key)] = LevelRecord(
                attempts=_count(rec.get("attempts")), escapes=_count(rec.get("escapes")),
                best_time=float(best) if isinstance(best, (int, float)) and not isinstance(best, bool)
                and best > 0 else None)
        settings = data.get("settings", {})
        return cls(levels=out, settings=Settings.from_dict(settings if isinstance(settings, dict) else {}))


def _count(v) -> int:
    return int(v) if isinstance(v, int) and not isinstance(v, bool) and v >= 0 else 0


class ProgressStore:
    """Loads and saves :class:`Progress` in one folder, never raising.

    Parameters
    ----------
    folder : Path, optional
        Default :func:`data_dir`.
    warn : callable, optional
        Called with each one-line warning (default: print to stderr); every warning is
        also kept in :attr:`warnings` for the menu to show.
    """

    def __init__(self, folder: Path | None = None, warn=None):
        self.folder = Path(folder) if folder is not None else data_dir()
        self.path = self.folder / FILE_NAME
        self.warnings: list[str] = []
        self._warn = warn or (lambda line: print(f"umbra: {line}", file=sys.stderr))
        self.can_save = True

    def warn(self, line: str) -> None:
        self.warnings.append(line)
        self._warn(line)

    def load(self) -> Progress:
        """The stored progress, or defaults (missing, unreadable or bad file: see module)."""
        try:
            text = self.path.read_text(encoding="utf-8")
        except (FileNotFoundError, NotADirectoryError):   # nothing saved yet (or no folder)
            return Progress()
        except (OSError, UnicodeDecodeError) as exc:
            return self._set_aside(f"cannot be read ({getattr(exc, 'strerror', None) or exc})")
        try:
            return Progress.from_json(json.loads(text))
        except json.JSONDecodeError:
            return self._set_aside("is not valid JSON (corrupt or cut short)")
        except ValueError as exc:
            return self._set_aside(str(exc))

    def _set_aside(self, why: str) -> Progress:
        stamp = time.strftime("%Y%m%d-%H%M%S")
        aside = self.path.with_name(f"{FILE_NAME}.bad-{stamp}")
        n = 1
        while aside.exists():
            aside, n = self.path.with_name(f"{FILE_NAME}.bad-{stamp}-{n}"), n + 1
        try:
            os.replace(self.path, aside)
            self.warn(f"{self.path}: {why}; moved aside to {aside.name}, starting from defaults")
        except OSError as exc:
            self.can_save = False   # never overwrite a file we could not keep a copy of
            self.warn(f"{self.path}: {why}, and cannot be moved aside ({exc.strerror or exc}); "
                      f"starting from defaults without saving")
        return Progress()

    def save(self, progress: Progress) -> bool:
        """Write atomically; False (after one warning) when the folder cannot be written."""
        if not self.can_save:
            return False
        text = json.dumps(progress.to_json(), indent=1)
        tmp = None
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=".progress-", suffix=".tmp", dir=self.folder)
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(text)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, self.path)
            return True
        except OSError as exc:
            if tmp is not None:
                Path(tmp).unlink(missing_ok=True)
            self.can_save = False
            self.warn(f"cannot save progress in {self.folder} ({exc.strerror or exc}); "
                      f"playing on without saving")
            return False


def with_settings(progress: Progress, **changes) -> Progress:
    """``progress`` with some settings changed (validated like a stored file)."""
    merged = {**asdict(progress.settings), **changes}
    return Progress(levels=dict(progress.levels), settings=Settings.from_dict(merged))


__all__ = ["VERSION", "FILE_NAME", "ENV_DATA_DIR", "QUALITIES", "FPS_TARGETS", "data_dir",
           "Settings", "LevelRecord", "Progress", "ProgressStore", "with_settings"]

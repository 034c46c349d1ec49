"""The campaign: the bundled levels in the order they are played (``levels/campaign.toml``).

Each entry names a level file beside it, a one-line briefing shown before the level,
its measured difficulty (the number the order follows, see
:func:`umbra.game.sim.difficulty.difficulty` and ``docs/gameplay.md``, "Campaign") and
optional on-screen hints: a text shown while the player is within ``radius`` metres
of ``at`` (the tutorial teaches the controls and the light meter where they matter).

Errors are one line each, naming the file, the field and the problem, as the level
loader's are (raised as :class:`umbra.game.level.LevelError`). No GL here.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from umbra.game.level.checker import LevelError

MAX_BRIEFING = 120   # characters: one line under the level's name


@dataclass(frozen=True)
class Hint:
    """An on-screen hint: ``text`` while the player is within ``radius`` m of ``at`` (x, z)."""

    at: tuple[float, float]
    radius: float
    text: str

    def active(self, player_pos) -> bool:
        return math.hypot(player_pos[0] - self.at[0], player_pos[1] - self.at[1]) <= self.radius


@dataclass(frozen=True)
class CampaignLevel:
    """One campaign entry: its key (the file's stem), path, briefing, difficulty, hints."""

    key: str
    path: Path
    briefing: str
    difficulty: float
    hints: tuple[Hint, ...] = ()


@dataclass(frozen=True)
class Campaign:
    """The levels in play order."""

    path: Path
    levels: tuple[CampaignLevel, ...]

    def keys(self) -> list[str]:
        return [c.key for c in self.levels]

    def index_of(self, key: str) -> int | None:
        keys = self.keys()
        return keys.index(key) if key in keys else None

    def entry(self, key: str) -> CampaignLevel | None:
        i = self.index_of(key)
        return None if i is None else self.levels[i]

    def next_after(self, key: str) -> CampaignLevel | None:
        i = self.index_of(key)
        return self.levels[i + 1] if i is not None and i + 1 < len(self.levels) else None

    def unlocked(self, finished) -> list[bool]:
        """Per level: playable? The first always; each next one once the one before it
        was finished (``finished(key)`` -> bool)."""
        out, prev_done = [], True
        for c in self.levels:
            out.append(prev_done or finished(c.key))
            prev_done = finished(c.key)
        return out

    def first_unfinished(self, finished) -> CampaignLevel:
        """Continue's level: the first not finished (the last when all are)."""
        for c in self.levels:
            if not finished(c.key):
                return c
        return self.levels[-1]


def _hints(where: str, raw, errors: list[str]) -> tuple[Hint, ...]:
    out = []
    if not isinstance(raw, list):
        errors.append(f"{where}.hint: expected an array of tables")
        return ()
    for j, h in enumerate(raw):
        w = f"{where}.hint[{j}]"
        if not isinstance(h, dict) or set(h) - {"at", "radius", "text"}:
            errors.append(f"{w}: expected a table with at, radius and text")
            continue
        at, radius, text = h.get("at"), h.get("radius", 2.0), h.get("text")
        if (not isinstance(at, list) or len(at) != 2
                or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in at)):
            errors.append(f"{w}.at: expected [x, z], got {at!r}")
            continue
        if not isinstance(radius, (int, float)) or not 0 < radius <= 100:
            errors.append(f"{w}.radius: expected a number in (0, 100], got {radius!r}")
            continue
        if not isinstance(text, str) or not text.strip() or "\n" in text:
            errors.append(f"{w}.text: expected one line of text")
            continue
        out.append(Hint((float(at[0]), float(at[1])), float(radius), text.strip()))
    return tuple(out)


def _entry(folder: Path, i: int, e, errors: list[str]) -> CampaignLevel | None:
    where = f"level[{i}]"
    if not isinstance(e, dict):
        errors.append(f"{where}: expected a table")
        return None
    unknown = set(e) - {"file", "briefing", "difficulty", "hint"}
    if unknown:
        errors.append(f"{where}: unknown key {sorted(unknown)[0]!r}")
        return None
    file, briefing, diff = e.get("file"), e.get("briefing"), e.get("difficulty")
    n_before = len(errors)
    if not isinstance(file, str) or not (folder / file).is_file():
        errors.append(f"{where}.file: no level file {file!r} beside the campaign")
    if not isinstance(briefing, str) or not briefing.strip() or "\n" in briefing \
            or len(briefing) > MAX_BRIEFING:
        errors.append(f"{where}.briefing: expected one line of at most {MAX_BRIEFING} characters")
    if isinstance(diff, bool) or not isinstance(diff, (int, float)) or not math.isfinite(diff) \
            or diff < 0:
        errors.append(f"{where}.difficulty: expected a number >= 0, got {diff!r}")
    hints = _hints(where, e.get("hint", []), errors)
    if len(errors) > n_before:
        return None
    return CampaignLevel(Path(file).stem, folder / file, briefing.strip(), float(diff), hints)


def load_campaign(path) -> Campaign:
    """Read and check a campaign file.

    Raises
    ------
    LevelError
        One line per problem: unreadable or bad TOML, an entry naming no file, a
        missing briefing or difficulty, a level listed twice, a bad hint.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise LevelError([f"{path}: cannot read ({exc.strerror or exc})"], path) from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise LevelError([f"{path}: not valid TOML ({exc})"], path) from None
    errors: list[str] = []
    raw = data.get("level")
    if set(data) - {"level"} or not isinstance(raw, list) or not raw:
        raise LevelError([f"{path}: level: expected one or more [[level]] tables and nothing else"], path)
    levels = [_entry(path.parent, i, e, errors) for i, e in enumerate(raw)]
    seen: set[str] = set()
    for i, c in enumerate(levels):
        if c is not None and c.key in seen:
            errors.append(f"level[{i}].file: {c.key!r} is listed twice")
        seen.add(c.key if c is not None else "")
    if errors:
        raise LevelError([f"{path}: {e}" for e in errors], path)
    return Campaign(path, tuple(levels))

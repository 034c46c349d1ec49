"""Level files (TOML) -> validated, immutable :class:`umbra.game.level.model.Level`.

The format is documented in ``docs/levels.md``. Validation collects *every* problem it
finds, not only the first, and reports each as one line::

    levels/warehouse.toml: guard[2].patrol[1]: point (14.0, 3.0) is inside box 'crate-3'

i.e. ``<file>: <field path>: <what is wrong>``. Field paths use the TOML names, with
0-based indices for arrays of tables and arrays: ``box[0].min``, ``guard[1].light.pitch``,
``guard[0].patrol[2]``; a patrol *segment* is written ``guard[0].patrol[2->3]``.

Validation runs in two stages: first the structure of each table (unknown / missing keys,
types, finite numbers, ranges), then, for the elements that passed, the geometry
(points inside boxes or outside the world, patrol segments crossing boxes, the exit
reachable on foot). An element with structural errors is left out of the geometric
checks, so one typo does not produce a cascade of follow-up errors.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from umbra.game.level.checker import LevelError, Checker
from umbra.game.level.limits import (  # noqa: F401 (re-exported)
    TUNING_BOUNDS,
    GUARD_LIGHT_DEFAULTS,
    MAX_COORD,
    MAX_LEVEL_BYTES,
    MAX_WORLD_SIZE,
)
from umbra.game.level.model import Level
from umbra.game.level.sections import build
from umbra.game.level.walkgrid import BLOCK_HEIGHT


# ---------------------------------------------------------------------------------------
def load_level(path) -> Level:
    """Load and validate the level file at ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        A TOML level file (format in ``docs/levels.md``); mesh files it names are
        resolved relative to its folder.

    Returns
    -------
    Level
        Validated and immutable; angles in radians.

    Raises
    ------
    LevelError
        For every problem with the file (unreadable, not UTF-8, bad TOML, bad values,
        impossible geometry), listing all of them.
    """
    path = Path(path)
    display = str(path)
    if not path.exists():
        raise LevelError([f"{display}: no such file"], path)
    if path.is_dir():
        raise LevelError([f"{display}: is a directory, not a level file"], path)
    try:
        size = path.stat().st_size
        if size > MAX_LEVEL_BYTES:
            raise LevelError([f"{display}: file is {size} bytes; a level file may be at most "
                              f"{MAX_LEVEL_BYTES} bytes ({MAX_LEVEL_BYTES / 2**20:g} MiB)"], path)
        raw = path.read_bytes()
    except OSError as exc:
        raise LevelError([f"{display}: cannot read: {exc.strerror or exc}"], path) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise LevelError([f"{display}: line {line}: not valid UTF-8 text "
                          f"(byte {exc.start})"], path) from None
    return load_level_text(text, path)


def load_level_text(text: str, path) -> Level:
    """Validate level source ``text`` as if read from ``path``.

    Parameters
    ----------
    text : str
        TOML source of a level.
    path : str or os.PathLike
        Where the text claims to come from: used in error messages, as
        ``Level.path``, and to resolve mesh files relative to its folder (need not
        exist itself).

    Returns
    -------
    Level

    Raises
    ------
    LevelError
        On a TOML syntax error, or listing every invalid value and impossible geometry
        found.
    """
    path = Path(path)
    ck = Checker(str(path))
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise LevelError([f"{ck.display}: TOML syntax error: {exc}"], path) from None
    except RecursionError:   # tomllib parses nested arrays / inline tables recursively
        raise LevelError([f"{ck.display}: TOML nesting too deep (arrays or inline tables "
                          f"nested hundreds of levels)"], path) from None
    level = build(ck, doc, path)
    if ck.errors:
        raise LevelError(ck.errors, path, ck.places, getattr(ck, "partial", None))
    return level




__all__ = ["LevelError", "load_level", "load_level_text", "GUARD_LIGHT_DEFAULTS",
           "BLOCK_HEIGHT"]

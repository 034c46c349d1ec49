"""Level files (TOML) -> validated, immutable :class:`game.level.Level`.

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

import difflib
import math
import tomllib
import unicodedata
from dataclasses import fields as dc_fields
from pathlib import Path
from typing import Any

import numpy as np

from engine.cone import Spotlight
from game.level import Box, Guard, GuardLight, Lamp, Level, MeshInstance, _ro
from game.tuning import Tuning
from game.walkgrid import (BLOCK_HEIGHT, DEFAULT_CELL, PLAYER_RADIUS, Footprint, WalkGrid,
                           blocks_walking, box_footprint, mesh_footprint)

MAX_WORLD_SIZE = 500.0
"""Largest world side (m): keeps the walk grid (and a typo like 1e9) bounded."""

MAX_COORD = 1.0e5
"""Largest absolute coordinate accepted anywhere (m)."""

MAX_NAME_LENGTH = 80
"""Longest level name or object name (characters)."""
MAX_DESCRIPTION_LENGTH = 500
"""Longest level description (characters)."""
MAX_PATH_LENGTH = 1024
"""Longest mesh file name (characters)."""

DEFAULT_BOX_COLOR = (0.5, 0.5, 0.5)
DEFAULT_FLOOR_COLOR = (0.45, 0.44, 0.42)
DEFAULT_LAMP_COLOR = (1.0, 1.0, 1.0)
DEFAULT_MESH_COLOR = (0.6, 0.6, 0.6)

GUARD_LIGHT_DEFAULTS: dict[str, Any] = {
    "outer_angle": 22.0,      # degrees
    "inner_angle": 14.0,      # degrees
    "range": 9.0,             # m
    "intensity": 18.0,
    "height": 1.4,            # m above the floor
    "pitch": 25.0,            # degrees below horizontal
    "color": (1.0, 0.95, 0.85),
    "sweep_angle": 15.0,      # degrees, amplitude of the side-to-side sweep
    "sweep_period": 4.0,      # s
}
"""Defaults of the ``[guard.light]`` table (the whole table may be omitted)."""

GUARD_DEFAULT_SPEED = 1.2
GUARD_MAX_SPEED = 10.0

_MISSING = object()


class LevelError(Exception):
    """A level file that cannot be used.

    Attributes
    ----------
    errors : list of str
        One message per problem, each ``"<file>: <field path>: <what is wrong>"``.
    path : pathlib.Path or None
        The level file.

    ``str(error)`` is all messages, one per line.
    """

    def __init__(self, errors, path=None):
        if isinstance(errors, str):
            errors = [errors]
        self.errors = list(errors)
        self.path = Path(path) if path is not None else None
        super().__init__("\n".join(self.errors))


def _fmt(v: float) -> str:
    return repr(round(float(v), 3) + 0.0)


def _pt(p) -> str:
    return "(" + ", ".join(_fmt(v) for v in p) + ")"


def _typename(v) -> str:
    if isinstance(v, bool):
        return "boolean"
    if isinstance(v, (int, float)):
        return "number"
    if isinstance(v, str):
        return "string"
    if isinstance(v, list):
        return "array"
    if isinstance(v, dict):
        return "table"
    return type(v).__name__


def _show(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    s = repr(v) if not isinstance(v, dict) else "{...}"
    return s if len(s) <= 40 else s[:37] + "..."


class _Checker:
    """Collects errors for one file; helpers return the value or ``None`` when bad."""

    def __init__(self, display: str):
        self.display = display
        self.errors: list[str] = []

    def err(self, path: str, msg: str) -> None:
        self.errors.append(f"{self.display}: {path}: {msg}" if path else f"{self.display}: {msg}")

    # -- tables -----------------------------------------------------------------------
    def keys(self, table: dict, path: str, allowed, required=()) -> None:
        allowed = list(allowed)
        for k in table:
            if k not in allowed:
                close = difflib.get_close_matches(k, allowed, n=1, cutoff=0.6)
                hint = f"; did you mean '{close[0]}'?" if close else \
                    f" (allowed: {', '.join(allowed)})"
                what = "key" if path else "table"
                self.err(f"{path}.{k}" if path else k, f"unknown {what}{hint}")
        for k in required:
            if k not in table:
                self.err(path, f"missing required key '{k}'")

    def table(self, doc: dict, key: str, path: str, required=True):
        v = doc.get(key, _MISSING)
        if v is _MISSING:
            if required:
                self.err(path, f"missing required table [{key}]")
            return None
        if not isinstance(v, dict):
            self.err(path, f"expected a table [{key}], got {_typename(v)}")
            return None
        return v

    def table_array(self, doc: dict, key: str) -> list:
        v = doc.get(key, _MISSING)
        if v is _MISSING:
            return []
        if not isinstance(v, list) or not all(isinstance(t, dict) for t in v):
            self.err(key, f"expected an array of tables [[{key}]], got {_typename(v)}")
            return []
        return v

    # -- values -----------------------------------------------------------------------
    def number(self, table: dict, key: str, path: str, default=_MISSING, *, gt=None, ge=None,
               lt=None, le=None, integer=False):
        p = f"{path}.{key}"
        v = table.get(key, _MISSING)
        if v is _MISSING:
            if default is _MISSING:
                return None  # reported by keys()
            return default
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.err(p, f"expected a number, got {_typename(v)} {_show(v)}")
            return None
        if integer and not isinstance(v, int):
            self.err(p, f"expected an integer, got {_show(v)}")
            return None
        v = float(v) if not integer else v
        if not math.isfinite(v):
            self.err(p, f"value {v} is not finite")
            return None
        if abs(v) > MAX_COORD:
            self.err(p, f"value {v:g} is out of range (|value| <= {MAX_COORD:g})")
            return None
        if gt is not None and not v > gt:
            self.err(p, f"must be > {gt:g}, got {v:g}")
            return None
        if ge is not None and not v >= ge:
            self.err(p, f"must be >= {ge:g}, got {v:g}")
            return None
        if lt is not None and not v < lt:
            self.err(p, f"must be < {lt:g}, got {v:g}")
            return None
        if le is not None and not v <= le:
            self.err(p, f"must be <= {le:g}, got {v:g}")
            return None
        return v

    def vector(self, value, p: str, n: int, what: str):
        if not isinstance(value, list):
            self.err(p, f"expected {what}, got {_typename(value)} {_show(value)}")
            return None
        if len(value) != n:
            self.err(p, f"expected {what}, got {len(value)} value{'s' * (len(value) != 1)}")
            return None
        for x in value:
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                self.err(p, f"expected {what}, got an element of type {_typename(x)} {_show(x)}")
                return None
        arr = np.array(value, float)
        if not np.isfinite(arr).all():
            self.err(p, f"{_show(value)} has a non-finite value")
            return None
        if np.abs(arr).max() > MAX_COORD:
            self.err(p, f"{_show(value)} is out of range (|value| <= {MAX_COORD:g})")
            return None
        return arr

    def vec(self, table, key, path, n, default=_MISSING):
        v = table.get(key, _MISSING)
        if v is _MISSING:
            return None if default is _MISSING else np.array(default, float)
        what = {2: "2 numbers [x, z]", 3: "3 numbers [x, y, z]"}[n]
        return self.vector(v, f"{path}.{key}", n, what)

    def color(self, table, key, path, default):
        v = table.get(key, _MISSING)
        if v is _MISSING:
            return np.array(default, float)
        p = f"{path}.{key}"
        arr = self.vector(v, p, 3, "a colour of 3 numbers [r, g, b] in 0..1")
        if arr is not None and ((arr < 0).any() or (arr > 1).any()):
            self.err(p, f"colour components must be in 0..1, got {_show(v)}")
            return None
        return arr

    def string(self, table, key, path, default=_MISSING, nonempty=True,
               max_len=MAX_NAME_LENGTH):
        """A string of at most ``max_len`` characters with no control characters."""
        v = table.get(key, _MISSING)
        if v is _MISSING:
            return None if default is _MISSING else default
        p = f"{path}.{key}"
        if not isinstance(v, str):
            self.err(p, f"expected a string, got {_typename(v)} {_show(v)}")
            return None
        if nonempty and not v.strip():
            self.err(p, "must not be empty")
            return None
        if len(v) > max_len:
            self.err(p, f"is {len(v)} characters long; at most {max_len} are allowed")
            return None
        bad = next((i for i, c in enumerate(v) if unicodedata.category(c) == "Cc"), None)
        if bad is not None:
            self.err(p, f"contains a control character U+{ord(v[bad]):04X} at position {bad} "
                        f"(tabs, newlines and NUL are not allowed in strings)")
            return None
        return v

    def choice(self, table, key, path, options, default):
        v = self.string(table, key, path, default)
        if v is not None and v not in options:
            close = difflib.get_close_matches(v, options, n=1, cutoff=0.5)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            self.err(f"{path}.{key}", f"must be one of {', '.join(map(repr, options))}, "
                                      f"got {v!r}{hint}")
            return None
        return v

    def angles(self, table, path, outer_default=_MISSING, inner_default=_MISSING):
        """Outer/inner half-angles in degrees: 0 < inner <= outer < 90."""
        outer = self.number(table, "outer_angle", path, outer_default, gt=0.0, lt=90.0)
        if "inner_angle" not in table and inner_default is _MISSING and outer is not None:
            inner = 0.75 * outer
        else:
            inner = self.number(table, "inner_angle", path, inner_default, gt=0.0, lt=90.0)
        if outer is not None and inner is not None and inner > outer:
            self.err(f"{path}.inner_angle",
                     f"inner angle {inner:g} is larger than the outer angle {outer:g}")
            return None, None
        return outer, inner


# ---------------------------------------------------------------------------------------
def load_level(path) -> "Level":  # noqa: F821 (Level imported lazily below)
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


def load_level_text(text: str, path) -> "Level":  # noqa: F821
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
    ck = _Checker(str(path))
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise LevelError([f"{ck.display}: TOML syntax error: {exc}"], path) from None
    except RecursionError:   # tomllib parses nested arrays / inline tables recursively
        raise LevelError([f"{ck.display}: TOML nesting too deep (arrays or inline tables "
                          f"nested hundreds of levels)"], path) from None
    level = _build(ck, doc, path)
    if ck.errors:
        raise LevelError(ck.errors, path)
    return level


_TOP = ("level", "world", "player", "exit", "box", "mesh", "lamp", "guard", "tuning")
_LEVEL_KEYS = ("name", "description", "ambient")
_WORLD_KEYS = ("min", "max", "floor_color")
_BOX_KEYS = ("name", "min", "max", "color")
_MESH_KEYS = ("name", "file", "position", "yaw", "scale", "color")
_LAMP_KEYS = ("name", "position", "direction", "target", "outer_angle", "inner_angle",
              "range", "intensity", "color")
_GUARD_KEYS = ("name", "patrol", "mode", "speed", "light")
_GUARD_LIGHT_KEYS = tuple(GUARD_LIGHT_DEFAULTS)

# Tuning fields that may be 0 (the others must be > 0, or >= their lower bound below).
_TUNING_MAY_BE_ZERO = {"see_threshold", "decay_rate", "peripheral_margin", "close_radius",
                       "noise_radius", "search_time", "suspicious_at"}

PLAYER_MAX_SPEED = 20.0
"""Fastest player speed (m/s) a level may set: walk, sneak and sprint."""

# Accepted range (lo, hi) of every [tuning] field, both ends inclusive, except that a
# lower bound of 0 is exclusive for the fields not in _TUNING_MAY_BE_ZERO. Units as in
# game.tuning: m, m/s, s, degrees, meter levels; docs/levels.md lists the same table.
_TUNING_BOUNDS: dict[str, tuple[float, float]] = {
    "see_threshold": (0.0, 1000.0),       # irradiance
    "fill_rate": (0.0, 100.0),            # meter per s
    "decay_rate": (0.0, 100.0),           # meter per s
    "falloff_distance": (0.0, 1000.0),    # m
    "suspicious_at": (0.0, 1000.0),       # meter level (also <= alert_at)
    "alert_at": (0.0, 1000.0),            # meter level
    "peripheral_margin": (0.0, 90.0),     # degrees
    "view_distance": (0.0, 1000.0),       # m
    "close_radius": (0.0, 100.0),         # m
    "noise_radius": (0.0, 1000.0),        # m
    "search_time": (0.0, 3600.0),         # s
    "walk_speed": (0.0, PLAYER_MAX_SPEED),    # m/s
    "sneak_speed": (0.0, PLAYER_MAX_SPEED),   # m/s
    "sprint_speed": (0.0, PLAYER_MAX_SPEED),  # m/s
    "sneak_visibility": (0.0, 100.0),     # fill-rate multiplier
    "walk_visibility": (0.0, 100.0),
    "sprint_visibility": (0.0, 100.0),
    "player_radius": (0.05, 2.0),         # m
    "player_height": (0.2, 3.0),          # m (the head point is 0.1 m below the top)
    "sneak_height": (0.2, 3.0),           # m
    "guard_eye_height": (0.1, 3.0),       # m
    "guard_turn_rate": (0.0, 3600.0),     # degrees per s
    "guard_turn_stop": (0.0, 180.0),      # degrees
    "investigate_speed": (0.0, GUARD_MAX_SPEED),  # m/s, as a guard's patrol speed
    "suspicious_pause": (0.0, 60.0),      # s
    "search_radius": (0.0, 100.0),        # m
}


def _build(ck: _Checker, doc: dict, path: Path):
    ck.keys(doc, "", _TOP)

    # [level] ----------------------------------------------------------------------------
    name, description, ambient = path.stem, "", 0.05
    t = ck.table(doc, "level", "level")
    if t is not None:
        ck.keys(t, "level", _LEVEL_KEYS, required=("name",))
        name = ck.string(t, "name", "level") or path.stem
        description = ck.string(t, "description", "level", "", nonempty=False,
                                max_len=MAX_DESCRIPTION_LENGTH) or ""
        ambient = ck.number(t, "ambient", "level", 0.05, ge=0.0, le=1.0)

    # [world] ----------------------------------------------------------------------------
    world_ok = False
    wmin = wmax = None
    floor_color = np.array(DEFAULT_FLOOR_COLOR)
    t = ck.table(doc, "world", "world")
    if t is not None:
        ck.keys(t, "world", _WORLD_KEYS, required=("min", "max"))
        wmin = ck.vec(t, "min", "world", 2)
        wmax = ck.vec(t, "max", "world", 2)
        floor_color = ck.color(t, "floor_color", "world", DEFAULT_FLOOR_COLOR)
        if wmin is not None and wmax is not None:
            size = wmax - wmin
            if (size <= 0).any():
                ck.err("world", f"max {_pt(wmax)} must be greater than min {_pt(wmin)} "
                                f"on both axes")
            elif (size > MAX_WORLD_SIZE).any():
                ck.err("world", f"world is {_fmt(size[0])} x {_fmt(size[1])} m; "
                                f"at most {MAX_WORLD_SIZE:g} m per side is supported")
            else:
                world_ok = True

    # [player] ---------------------------------------------------------------------------
    start = None
    t = ck.table(doc, "player", "player")
    if t is not None:
        ck.keys(t, "player", ("start",), required=("start",))
        start = ck.vec(t, "start", "player", 2)

    # [exit] -----------------------------------------------------------------------------
    emin = emax = None
    t = ck.table(doc, "exit", "exit")
    if t is not None:
        ck.keys(t, "exit", ("min", "max"), required=("min", "max"))
        emin = ck.vec(t, "min", "exit", 2)
        emax = ck.vec(t, "max", "exit", 2)
        if emin is None or emax is None:
            emin = emax = None
        elif ((emax - emin) <= 0).any():
            ck.err("exit", f"max {_pt(emax)} must be greater than min {_pt(emin)} on both axes")
            emin = emax = None

    names: dict[str, str] = {}

    def claim(nm, p):
        if nm is None:
            return
        if nm in names:
            ck.err(f"{p}.name", f"duplicate name {nm!r} (already used by {names[nm]})")
        else:
            names[nm] = p

    # [[box]] ----------------------------------------------------------------------------
    boxes: list = []
    box_ok: list[bool] = []
    for i, t in enumerate(ck.table_array(doc, "box")):
        p = f"box[{i}]"
        n0 = len(ck.errors)
        ck.keys(t, p, _BOX_KEYS, required=("name", "min", "max"))
        nm = ck.string(t, "name", p)
        bmin = ck.vec(t, "min", p, 3)
        bmax = ck.vec(t, "max", p, 3)
        col = ck.color(t, "color", p, DEFAULT_BOX_COLOR)
        claim(nm, p)
        if bmin is not None and bmax is not None:
            if ((bmax - bmin) <= 0).any():
                axes = ", ".join("xyz"[k] for k in range(3) if bmax[k] - bmin[k] <= 0)
                ck.err(p, f"max {_pt(bmax)} must be greater than min {_pt(bmin)} "
                          f"(zero or negative size along {axes})")
            elif bmax[1] <= 0:
                ck.err(p, f"box is entirely below the floor (max y = {_fmt(bmax[1])})")
            elif world_ok and ((bmax[[0, 2]] < wmin).any() or (bmin[[0, 2]] > wmax).any()):
                ck.err(p, f"box {_pt(bmin)}-{_pt(bmax)} lies entirely outside the world")
        if len(ck.errors) == n0:
            boxes.append(Box(name=nm, min=_ro(bmin), max=_ro(bmax), color=_ro(col)))
            box_ok.append(True)

    # [[mesh]] ---------------------------------------------------------------------------
    meshes: list = []
    for i, t in enumerate(ck.table_array(doc, "mesh")):
        p = f"mesh[{i}]"
        n0 = len(ck.errors)
        ck.keys(t, p, _MESH_KEYS, required=("name", "file", "position"))
        nm = ck.string(t, "name", p)
        file = ck.string(t, "file", p, max_len=MAX_PATH_LENGTH)
        pos = ck.vec(t, "position", p, 3)
        yaw = ck.number(t, "yaw", p, 0.0, ge=-360.0, le=360.0)
        scale = ck.number(t, "scale", p, 1.0, gt=0.0, le=1000.0)
        col = ck.color(t, "color", p, DEFAULT_MESH_COLOR)
        claim(nm, p)
        verts = faces = None
        mesh_path = None
        if file is not None:
            mesh_path = (path.parent / file)
            verts, faces = _load_mesh(ck, mesh_path, f"{p}.file", file)
        if len(ck.errors) == n0 and verts is not None:
            c, s = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
            # Rotation about +y by `yaw` (right-hand rule), then scale, then translate.
            rot = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
            world_v = (verts * scale) @ rot.T + pos
            meshes.append(MeshInstance(name=nm, path=mesh_path, position=_ro(pos),
                                       yaw=math.radians(yaw), scale=scale, color=_ro(col),
                                       vertices=_ro(world_v), faces=_ro(faces, np.int64)))

    # [[lamp]] ---------------------------------------------------------------------------
    lamps: list = []
    for i, t in enumerate(ck.table_array(doc, "lamp")):
        p = f"lamp[{i}]"
        n0 = len(ck.errors)
        ck.keys(t, p, _LAMP_KEYS, required=("name", "position", "outer_angle", "range",
                                             "intensity"))
        nm = ck.string(t, "name", p)
        pos = ck.vec(t, "position", p, 3)
        has_dir, has_tgt = "direction" in t, "target" in t
        direction = None
        if has_dir and has_tgt:
            ck.err(p, "give either 'direction' or 'target', not both")
        elif not has_dir and not has_tgt:
            ck.err(p, "missing required key 'direction' or 'target'")
        elif has_dir:
            direction = ck.vec(t, "direction", p, 3)
            if direction is not None and np.linalg.norm(direction) == 0:
                ck.err(f"{p}.direction", "direction must not be the zero vector")
                direction = None
        else:
            tgt = ck.vec(t, "target", p, 3)
            if tgt is not None and pos is not None:
                direction = tgt - pos
                if np.linalg.norm(direction) < 1e-9:
                    ck.err(f"{p}.target", "target is the lamp's own position")
                    direction = None
        outer, inner = ck.angles(t, p)
        rng = ck.number(t, "range", p, gt=0.0, le=1000.0)
        inten = ck.number(t, "intensity", p, gt=0.0)
        col = ck.color(t, "color", p, DEFAULT_LAMP_COLOR)
        claim(nm, p)
        if len(ck.errors) == n0 and all(v is not None for v in (pos, direction, outer, inner, rng, inten)):
            try:
                light = Spotlight(position=tuple(pos), direction=tuple(direction),
                                  outer_angle=math.radians(outer), inner_angle=math.radians(inner),
                                  range=rng, intensity=inten, color=tuple(col))
            except ValueError as exc:
                ck.err(p, f"invalid spotlight: {exc}")
                continue
            lamps.append(Lamp(name=nm, light=light))

    # [[guard]] --------------------------------------------------------------------------
    guards: list = []
    for i, t in enumerate(ck.table_array(doc, "guard")):
        p = f"guard[{i}]"
        n0 = len(ck.errors)
        ck.keys(t, p, _GUARD_KEYS, required=("name", "patrol"))
        nm = ck.string(t, "name", p)
        patrol = _patrol(ck, t.get("patrol", _MISSING), f"{p}.patrol")
        mode = ck.choice(t, "mode", p, ("loop", "pingpong"), "loop")
        speed = ck.number(t, "speed", p, GUARD_DEFAULT_SPEED, gt=0.0, le=GUARD_MAX_SPEED)
        claim(nm, p)
        light = _guard_light(ck, t.get("light", {}), f"{p}.light")
        if len(ck.errors) == n0 and patrol is not None and light is not None:
            guards.append(Guard(name=nm, patrol=_ro(patrol), mode=mode, speed=speed,
                                light=GuardLight(**light)))

    # [tuning] ---------------------------------------------------------------------------
    tuning = Tuning()
    t = ck.table(doc, "tuning", "tuning", required=False)
    if t is not None:
        tfields = [f.name for f in dc_fields(Tuning)]
        ck.keys(t, "tuning", tfields)
        values = {}
        for k in tfields:
            if k in t:
                lo, hi = _TUNING_BOUNDS[k]
                if lo == 0.0 and k not in _TUNING_MAY_BE_ZERO:
                    v = ck.number(t, k, "tuning", gt=lo, le=hi)
                else:
                    v = ck.number(t, k, "tuning", ge=lo, le=hi)
                if v is not None:
                    values[k] = v
        tuning = Tuning(**values)
        if tuning.suspicious_at > tuning.alert_at:
            ck.err("tuning.suspicious_at", f"must be <= alert_at ({tuning.alert_at:g}), "
                                           f"got {tuning.suspicious_at:g}")

    # Geometry ---------------------------------------------------------------------------
    if world_ok:
        _check_geometry(ck, wmin, wmax, start, emin, emax, boxes, meshes, lamps, guards,
                        doc, getattr(tuning, "player_radius", PLAYER_RADIUS))

    if ck.errors:
        return None
    return Level(path=path, name=name, description=description, world_min=_ro(wmin),
                 world_max=_ro(wmax), floor_color=_ro(floor_color), ambient=float(ambient),
                 boxes=tuple(boxes), meshes=tuple(meshes), lamps=tuple(lamps),
                 player_start=_ro(start), exit_min=_ro(emin), exit_max=_ro(emax),
                 guards=tuple(guards), tuning=tuning)


def _patrol(ck: _Checker, v, p: str):
    if v is _MISSING:
        return None
    if not isinstance(v, list):
        ck.err(p, f"expected an array of [x, z] points, got {_typename(v)} {_show(v)}")
        return None
    if len(v) < 2:
        ck.err(p, f"a patrol needs at least 2 points, got {len(v)}")
        return None
    pts, ok = [], True
    for k, q in enumerate(v):
        arr = ck.vector(q, f"{p}[{k}]", 2, "a point [x, z]")
        if arr is None:
            ok = False
        pts.append(arr)
    if not ok:
        return None
    pts = np.array(pts)
    for k in range(1, len(pts)):
        if np.allclose(pts[k], pts[k - 1], atol=1e-6):
            ck.err(f"{p}[{k}]", f"point {_pt(pts[k])} repeats the previous point")
            ok = False
    return pts if ok else None


def _guard_light(ck: _Checker, t, p: str):
    if not isinstance(t, dict):
        ck.err(p, f"expected a table [guard.light], got {_typename(t)}")
        return None
    n0 = len(ck.errors)
    ck.keys(t, p, _GUARD_LIGHT_KEYS)
    d = GUARD_LIGHT_DEFAULTS
    inner_default = d["inner_angle"] if "outer_angle" not in t else _MISSING
    outer, inner = ck.angles(t, p, d["outer_angle"], inner_default)
    out = dict(
        outer_angle=outer, inner_angle=inner,
        range=ck.number(t, "range", p, d["range"], gt=0.0, le=1000.0),
        intensity=ck.number(t, "intensity", p, d["intensity"], gt=0.0),
        height=ck.number(t, "height", p, d["height"], gt=0.0, le=3.0),
        pitch=ck.number(t, "pitch", p, d["pitch"], gt=-90.0, lt=90.0),
        color=ck.color(t, "color", p, d["color"]),
        sweep_angle=ck.number(t, "sweep_angle", p, d["sweep_angle"], ge=0.0, lt=90.0),
        sweep_period=ck.number(t, "sweep_period", p, d["sweep_period"], gt=0.0),
    )
    if len(ck.errors) != n0 or any(v is None for v in out.values()):
        return None
    for k in ("outer_angle", "inner_angle", "pitch", "sweep_angle"):
        out[k] = math.radians(out[k])
    out["color"] = _ro(out["color"])
    return out


def _load_mesh(ck: _Checker, mesh_path: Path, p: str, file: str):
    if mesh_path.is_dir():
        ck.err(p, f"mesh file {file!r} is a directory ({mesh_path}), not a mesh file")
        return None, None
    if not mesh_path.is_file():
        ck.err(p, f"mesh file {file!r} not found (looked for {mesh_path})")
        return None, None
    try:
        import trimesh

        mesh = trimesh.load(str(mesh_path), force="mesh")
        verts = np.asarray(mesh.vertices, float).reshape(-1, 3)
        faces = np.asarray(mesh.faces, np.int64).reshape(-1, 3)
    except Exception as exc:  # trimesh raises many types for broken files
        ck.err(p, f"cannot load mesh {file!r}: {type(exc).__name__}: {exc}")
        return None, None
    if len(verts) == 0 or len(faces) == 0:
        ck.err(p, f"mesh {file!r} has no triangles")
        return None, None
    if not np.isfinite(verts).all():
        ck.err(p, f"mesh {file!r} has non-finite vertex coordinates")
        return None, None
    return verts, faces


def _inside_world(q, wmin, wmax) -> bool:
    return bool((q >= wmin).all() and (q <= wmax).all())


def _check_point(ck, p, q, wmin, wmax, footprints, radius, who) -> bool:
    """Point must be inside the world and at least `radius` from every footprint."""
    if not _inside_world(q, wmin, wmax):
        ck.err(p, f"point {_pt(q)} is outside the world {_pt(wmin)}-{_pt(wmax)}")
        return False
    ok = True
    for fp in footprints:
        d = float(fp.distance(q))
        if d == 0.0:
            ck.err(p, f"point {_pt(q)} is inside {fp.label}")
            ok = False
        elif d < radius - 1e-9:
            ck.err(p, f"point {_pt(q)} is {d:.2f} m from {fp.label}; "
                      f"{who} needs {radius:.2f} m of clearance")
            ok = False
    edge = min(q[0] - wmin[0], q[1] - wmin[1], wmax[0] - q[0], wmax[1] - q[1])
    if ok and edge < radius - 1e-9:
        ck.err(p, f"point {_pt(q)} is {edge:.2f} m from the edge of the world; "
                  f"{who} needs {radius:.2f} m of clearance")
        ok = False
    return ok


def _check_geometry(ck, wmin, wmax, start, emin, emax, boxes, meshes, lamps, guards, doc,
                    radius):
    fps: list[Footprint] = [box_footprint(b.name, b.min, b.max) for b in boxes
                            if blocks_walking(b.min, b.max)]
    fps += [mesh_footprint(m.name, m.vertices) for m in meshes if blocks_walking(*m.bounds)]

    for i, m in enumerate(meshes):
        lo, hi = m.bounds
        if (hi[[0, 2]] < wmin).any() or (lo[[0, 2]] > wmax).any():
            ck.err(f"mesh[{i}]", f"mesh '{m.name}' lies entirely outside the world")

    start_ok = start is not None and _check_point(ck, "player.start", start, wmin, wmax, fps,
                                                  radius, "the player")

    exit_ok = False
    if emin is not None:
        if not (_inside_world(emin, wmin, wmax) and _inside_world(emax, wmin, wmax)):
            ck.err("exit", f"exit zone {_pt(emin)}-{_pt(emax)} extends outside the world "
                           f"{_pt(wmin)}-{_pt(wmax)}")
        else:
            exit_ok = True
            if start is not None and (start >= emin).all() and (start <= emax).all():
                ck.err("player.start", f"point {_pt(start)} is inside the exit zone")

    for i, lamp in enumerate(lamps):
        q = np.asarray(lamp.light.position, float)
        for b in boxes:
            if (q > b.min).all() and (q < b.max).all():
                ck.err(f"lamp[{i}].position", f"lamp {_pt(q)} is inside box '{b.name}'")

    for g, guard in enumerate(guards):
        p = f"guard[{g}].patrol"
        pts = guard.patrol
        pts_ok = [_check_point(ck, f"{p}[{k}]", q, wmin, wmax, fps, radius, "a guard")
                  for k, q in enumerate(pts)]
        segs = [(k, k + 1) for k in range(len(pts) - 1)]
        if guard.mode == "loop" and len(pts) > 2:
            segs.append((len(pts) - 1, 0))
        for a, b in segs:
            if not (pts_ok[a] and pts_ok[b]):
                continue
            for fp in fps:
                d = fp.segment_distance(pts[a], pts[b])
                if d == 0.0:
                    ck.err(f"{p}[{a}->{b}]", f"segment {_pt(pts[a])} -> {_pt(pts[b])} "
                                             f"crosses {fp.label}")
                elif d < radius - 1e-9:
                    ck.err(f"{p}[{a}->{b}]", f"segment {_pt(pts[a])} -> {_pt(pts[b])} passes "
                                             f"{d:.2f} m from {fp.label}; a guard needs "
                                             f"{radius:.2f} m of clearance")

    if start_ok and exit_ok:
        grid = WalkGrid.from_footprints(wmin, wmax, fps, cell=DEFAULT_CELL, radius=radius)
        labels = grid.rect_labels(emin, emax)
        if not (labels > 0).any():
            ck.err("exit", f"exit zone {_pt(emin)}-{_pt(emax)} has no walkable floor "
                           f"(covered by geometry)")
        elif grid.component(start) == 0:
            ck.err("player.start", f"point {_pt(start)} has no walkable floor around it")
        elif not grid.reachable_rect(start, emin, emax):
            ck.err("exit", f"exit zone {_pt(emin)}-{_pt(emax)} cannot be reached on foot "
                           f"from the player start {_pt(start)} (walk grid {DEFAULT_CELL:g} m, "
                           f"player radius {radius:g} m)")


__all__ = ["LevelError", "load_level", "load_level_text", "GUARD_LIGHT_DEFAULTS",
           "BLOCK_HEIGHT"]

"""Structural checks of a parsed level table, collecting every error: :class:`LevelError`.

Each message is one line ``<file>: <field path>: <what is wrong>``; :class:`Checker`
reads typed values out of TOML tables and records a message instead of raising, so one
load reports every problem.
"""

from __future__ import annotations

import difflib
import math
import unicodedata
from pathlib import Path

import numpy as np

from umbra.game.level.limits import MAX_ARRAY, MAX_COORD, MAX_NAME_LENGTH

MISSING = object()


class LevelError(Exception):
    """A level file that cannot be used.

    Attributes
    ----------
    errors : list of str
        One message per problem, each ``"<file>: <field path>: <what is wrong>"``.
    path : pathlib.Path or None
        The level file.

    ``str(error)`` is all messages, one per line.


    places : list
        One entry per message: where on the floor the problem is, or None. A place is
        ``("point", (x, z))``, ``("segment", ((x0, z0), (x1, z1)))`` or
        ``("rect", ((x0, z0), (x1, z1)))`` (a box's or zone's floor rectangle).
    partial : umbra.game.level.model.Level or None
        What did parse: a :class:`Level` of the elements that passed their structural
        checks (``player_start`` / ``exit_min`` / ``exit_max`` may be None), for drawing
        the errors on a map (``umbra level map``); None when nothing parsed.
    """

    def __init__(self, errors, path=None, places=None, partial=None):
        if isinstance(errors, str):
            errors = [errors]
        self.errors = list(errors)
        self.path = Path(path) if path is not None else None
        places = list(places) if places is not None else []
        self.places = (places + [None] * len(self.errors))[:len(self.errors)]
        self.partial = partial
        super().__init__("\n".join(self.errors))


def format_number(v: float) -> str:
    return repr(round(float(v), 3) + 0.0)


def point_str(p) -> str:
    return "(" + ", ".join(format_number(v) for v in p) + ")"


def type_name(v) -> str:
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


def show_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    s = repr(v) if not isinstance(v, dict) else "{...}"
    return s if len(s) <= 40 else s[:37] + "..."


def _plain(v):
    """Nested tuples of Python floats (a place's coordinates, free of numpy scalars)."""
    if isinstance(v, (tuple, list, np.ndarray)):
        return tuple(_plain(x) for x in v)
    return float(v)


class Checker:
    """Collects errors for one file; helpers return the value or ``None`` when bad."""

    def __init__(self, display: str):
        self.display = display
        self.errors: list[str] = []
        self.places: list = []
        self.partial = None   # set by sections.build when there are errors

    def err(self, path: str, msg: str, where=None) -> None:
        """Record one message; ``where`` is its place on the floor (see LevelError.places)."""
        self.errors.append(f"{self.display}: {path}: {msg}" if path else f"{self.display}: {msg}")
        self.places.append(None if where is None else (where[0], _plain(where[1])))

    def place_since(self, n0: int, where) -> None:
        """Give the messages recorded since ``n0`` that have no place the place ``where``
        (the element they belong to: a lamp's position, a box's rectangle)."""
        if where is None:
            return
        for k in range(n0, len(self.places)):
            if self.places[k] is None:
                self.places[k] = (where[0], _plain(where[1]))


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
        v = doc.get(key, MISSING)
        if v is MISSING:
            if required:
                self.err(path, f"missing required table [{key}]")
            return None
        if not isinstance(v, dict):
            self.err(path, f"expected a table [{key}], got {type_name(v)}")
            return None
        return v

    def table_array(self, doc: dict, key: str) -> list:
        v = doc.get(key, MISSING)
        if v is MISSING:
            return []
        if not isinstance(v, list) or not all(isinstance(t, dict) for t in v):
            self.err(key, f"expected an array of tables [[{key}]], got {type_name(v)}")
            return []
        cap = MAX_ARRAY.get(key)
        if cap is not None and len(v) > cap:
            self.err(key, f"{len(v)} [[{key}]] tables; at most {cap} are allowed")
            return []
        return v

    # -- values -----------------------------------------------------------------------
    def number(self, table: dict, key: str, path: str, default=MISSING, *, gt=None, ge=None,
               lt=None, le=None, integer=False):
        p = f"{path}.{key}"
        v = table.get(key, MISSING)
        if v is MISSING:
            if default is MISSING:
                return None  # reported by keys()
            return default
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.err(p, f"expected a number, got {type_name(v)} {show_value(v)}")
            return None
        if integer and not isinstance(v, int):
            self.err(p, f"expected an integer, got {show_value(v)}")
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
            self.err(p, f"expected {what}, got {type_name(value)} {show_value(value)}")
            return None
        if len(value) != n:
            self.err(p, f"expected {what}, got {len(value)} value{'s' * (len(value) != 1)}")
            return None
        for x in value:
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                self.err(p, f"expected {what}, got an element of type {type_name(x)} {show_value(x)}")
                return None
        arr = np.array(value, float)
        if not np.isfinite(arr).all():
            self.err(p, f"{show_value(value)} has a non-finite value")
            return None
        if np.abs(arr).max() > MAX_COORD:
            self.err(p, f"{show_value(value)} is out of range (|value| <= {MAX_COORD:g})")
            return None
        return arr

    def vec(self, table, key, path, n, default=MISSING):
        v = table.get(key, MISSING)
        if v is MISSING:
            return None if default is MISSING else np.array(default, float)
        what = {2: "2 numbers [x, z]", 3: "3 numbers [x, y, z]"}[n]
        return self.vector(v, f"{path}.{key}", n, what)

    def color(self, table, key, path, default):
        v = table.get(key, MISSING)
        if v is MISSING:
            return np.array(default, float)
        p = f"{path}.{key}"
        arr = self.vector(v, p, 3, "a colour of 3 numbers [r, g, b] in 0..1")
        if arr is not None and ((arr < 0).any() or (arr > 1).any()):
            self.err(p, f"colour components must be in 0..1, got {show_value(v)}")
            return None
        return arr

    def string(self, table, key, path, default=MISSING, nonempty=True,
               max_len=MAX_NAME_LENGTH):
        """A string of at most ``max_len`` characters with no control characters."""
        v = table.get(key, MISSING)
        if v is MISSING:
            return None if default is MISSING else default
        p = f"{path}.{key}"
        if not isinstance(v, str):
            self.err(p, f"expected a string, got {type_name(v)} {show_value(v)}")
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

    def boolean(self, table, key, path, default):
        """A TOML boolean (``true`` / ``false``); strings and numbers are errors."""
        v = table.get(key, MISSING)
        if v is MISSING:
            return default
        if not isinstance(v, bool):
            self.err(f"{path}.{key}",
                     f"expected true or false, got {type_name(v)} {show_value(v)}")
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

    def angles(self, table, path, outer_default=MISSING, inner_default=MISSING):
        """Outer/inner half-angles in degrees: 0 < inner <= outer < 90."""
        outer = self.number(table, "outer_angle", path, outer_default, gt=0.0, lt=90.0)
        if "inner_angle" not in table and inner_default is MISSING and outer is not None:
            inner = 0.75 * outer
        else:
            inner = self.number(table, "inner_angle", path, inner_default, gt=0.0, lt=90.0)
        if outer is not None and inner is not None and inner > outer:
            self.err(f"{path}.inner_angle",
                     f"inner angle {inner:g} is larger than the outer angle {outer:g}")
            return None, None
        return outer, inner

"""The edited level: a ``tomlkit`` document, an undo stack, validation, save, autosave.

The file the user wrote is the document. Every edit changes only the values it names in
the ``tomlkit`` tree (an array's changed numbers one by one, a new table appended to its
array of tables), so comments, key order, blank lines and the spelling of every number
not edited stay as they were: an unchanged document saves back to the same bytes.

Undo keeps the document's text before each change (a level file is a few kB): undoing
parses that text back, so an undo restores the bytes exactly, whatever the change was.
After every change the text is validated by the loader
(:func:`umbra.game.level.loader.load_level_text`), with the messages of ``umbra level check``.

Saving goes through a temporary file in the same folder and a rename, so a crash leaves
the old file or the new one, never half of one. It refuses an invalid level unless
forced, and a read-only file (``SaveRefused``). An autosave (``<file>.autosave`` beside
the file) is written every few seconds while there are unsaved changes and removed by a
save; :func:`find_autosave` offers it back on the next start.
"""

from __future__ import annotations

import math
import os
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import tomlkit
from tomlkit.exceptions import TOMLKitError

from umbra.game.level.checker import LevelError
from umbra.game.level.loader import load_level_text

AUTOSAVE_SUFFIX = ".autosave"
AUTOSAVE_SECONDS = 30.0
DIGITS = 3              # decimals written for an edited coordinate (millimetres)
TABLES = ("box", "mesh", "lamp", "guard")   # the arrays of tables the editor adds to


class DocumentError(Exception):
    """A level file the editor cannot open, or an edit it cannot make (one line)."""


class SaveRefused(Exception):
    """A save that was not done: ``reason`` is 'invalid', 'read-only' or 'io'."""

    def __init__(self, reason: str, message: str):
        super().__init__(message)
        self.reason = reason


@dataclass
class Validation:
    """The loader's verdict on the current text.

    ``level`` is the valid :class:`~umbra.game.level.Level` (None when there are
    errors); ``errors`` and ``places`` are :class:`LevelError`'s; ``partial`` is what
    parsed of an invalid level (for drawing)."""

    level: object = None
    errors: list = field(default_factory=list)
    places: list = field(default_factory=list)
    partial: object = None

    @property
    def ok(self) -> bool:
        return not self.errors


def new_level_text(name: str = "New level") -> str:
    """A minimal valid level: a 12 m x 8 m floor, the start and the exit."""
    return (f"# Made with umbra edit.\n\n[level]\nname = {tomlkit.item(name).as_string()}\n\n"
            "[world]\nmin = [0.0, 0.0]\nmax = [12.0, 8.0]\n\n"
            "[player]\nstart = [1.5, 1.5]\n\n"
            "[exit]\nmin = [10.0, 6.0]\nmax = [11.5, 7.5]\n")


def validate_text(text: str, path) -> Validation:
    """:func:`load_level_text` as a :class:`Validation` (never raises)."""
    try:
        return Validation(level=load_level_text(text, path))
    except LevelError as exc:
        return Validation(errors=list(exc.errors), places=list(exc.places), partial=exc.partial)


def autosave_path(path) -> Path:
    """Where the autosave of ``path`` goes: ``<file>.autosave`` beside it."""
    path = Path(path)
    return path.with_name(path.name + AUTOSAVE_SUFFIX)


def find_autosave(path) -> str | None:
    """The autosaved text of ``path`` when one exists and differs from the file."""
    auto = autosave_path(path)
    try:
        text = auto.read_text("utf-8")
    except (OSError, UnicodeDecodeError):
        return None
    try:
        current = Path(path).read_text("utf-8")
    except (OSError, UnicodeDecodeError):
        current = None
    return None if text == current else text


def _number(value, old=None):
    """A float (or an int where the old value was an int and the new one is whole),
    rounded to :data:`DIGITS` decimals; -0 written as 0."""
    v = round(float(value), DIGITS) + 0.0
    if isinstance(old, int) and not isinstance(old, bool) and v == int(v):
        return int(v)
    return v


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _same(old, new) -> bool:
    if _is_number(old) and _is_number(new):
        return float(old) == float(new)
    return type(old) is type(new) and old == new


def _assign_array(arr, value) -> None:
    """Change ``arr`` (a tomlkit Array) into ``value`` element by element, so unchanged
    elements keep their spelling and a multi-line array its layout."""
    for k, new in enumerate(value[:len(arr)]):
        old = arr[k]
        if isinstance(old, list) and isinstance(new, (list, tuple)):
            _assign_array(old, list(new))
        elif not _same(old, new):
            arr[k] = _number(new, old) if _is_number(new) else new
    while len(arr) > len(value):
        del arr[len(arr) - 1]
    for new in value[len(arr):]:
        arr.append(_plain_value(new))


def _plain_value(v):
    if isinstance(v, (list, tuple)):
        return [_plain_value(x) for x in v]
    return _number(v) if _is_number(v) else v


def _assign(container, key, value) -> None:
    old = container.get(key) if hasattr(container, "get") else None
    if isinstance(old, list) and isinstance(value, (list, tuple)):
        _assign_array(old, list(value))
    elif old is not None and _same(old, value):
        return
    else:
        container[key] = _plain_value(value)


class LevelDocument:
    """One level file open in the editor.

    Parameters
    ----------
    text : str
        The TOML source.
    path : path-like
        The file (errors name it; meshes resolve from its folder; the default save target).
    saved : bool
        Whether ``text`` is what the file holds (False for ``--new`` and a recovered
        autosave).

    Raises
    ------
    DocumentError
        When the text is not TOML (the editor edits a parsed document).
    """

    def __init__(self, text: str, path, saved: bool = True):
        self.path = Path(path)
        self._stamp, self._cached = 0, (-1, "")
        self.doc = self._parse(text)
        self.saved_text = text if saved else None
        self.undo_stack: list[tuple[str, str]] = []
        self.redo_stack: list[tuple[str, str]] = []
        self.revision = 0
        self._group = None
        self.last_autosave = time.monotonic()
        self.autosaved_revision = 0
        self.validation = validate_text(text, self.path)

    # -- opening ----------------------------------------------------------------------
    @classmethod
    def open(cls, path) -> "LevelDocument":
        """Read ``path`` (one-line :class:`DocumentError` when missing or unreadable)."""
        path = Path(path)
        if not path.exists():
            raise DocumentError(f"{path}: no such file (umbra edit --new {path} starts one)")
        if path.is_dir():
            raise DocumentError(f"{path}: is a directory, not a level file")
        try:
            text = path.read_bytes().decode("utf-8")
        except OSError as exc:
            raise DocumentError(f"{path}: cannot read: {exc.strerror or exc}") from None
        except UnicodeDecodeError as exc:
            raise DocumentError(f"{path}: not valid UTF-8 text (byte {exc.start})") from None
        return cls(text, path)

    def _parse(self, text: str):
        try:
            return tomlkit.parse(text)
        except TOMLKitError as exc:
            raise DocumentError(f"{self.path}: TOML syntax error: {exc}") from None

    # -- reading ----------------------------------------------------------------------
    @property
    def doc(self):
        """The ``tomlkit`` document (edit it only inside :meth:`change`)."""
        return self._doc

    @doc.setter
    def doc(self, value) -> None:
        self._doc = value
        self._stamp += 1

    @property
    def text(self) -> str:
        """The document's TOML text (kept until the next edit: the panel asks every frame)."""
        if self._cached[0] != self._stamp:
            self._cached = (self._stamp, tomlkit.dumps(self._doc))
        return self._cached[1]

    @property
    def dirty(self) -> bool:
        return self.text != self.saved_text

    def get(self, *keys, default=None):
        """The plain value at ``keys`` (``"box", 2, "min"``), or ``default``."""
        node = self.doc
        try:
            for k in keys:
                node = node[k]
        except (KeyError, IndexError, TypeError):
            return default
        return node.unwrap() if hasattr(node, "unwrap") else node

    def count(self, kind: str) -> int:
        """How many ``[[kind]]`` tables there are."""
        tables = self.doc.get(kind)
        return len(tables) if isinstance(tables, list) else 0

    def item_text(self, *keys) -> str | None:
        """The TOML spelling of the value at ``keys`` (for the panel)."""
        node = self.doc
        try:
            for k in keys:
                node = node[k]
        except (KeyError, IndexError, TypeError):
            return None
        if hasattr(node, "as_string"):
            return node.as_string().strip()
        return tomlkit.item(node).as_string()

    # -- changing ---------------------------------------------------------------------
    @contextmanager
    def change(self, label: str):
        """Group the edits inside into one undo step named ``label``."""
        if self._group is not None:   # nested: part of the outer change
            try:
                yield
            finally:
                self._stamp += 1      # the edits inside changed the text
            return
        self.begin(label)
        try:
            yield
        except Exception:
            self._stamp += 1
            self.cancel()   # a failed edit leaves nothing half done
            raise
        self._stamp += 1
        self.commit()

    def begin(self, label: str) -> None:
        """Open a change that lasts across frames (a mouse drag): edits until
        :meth:`commit` are one undo step, validated once at the end."""
        if self._group is None:
            self._group = (label, self.text)

    def commit(self) -> None:
        if self._group is not None:
            (label, before), self._group = self._group, None
            self._record(label, before)

    def cancel(self) -> None:
        """Drop the open change's edits."""
        if self._group is not None:
            (_, before), self._group = self._group, None
            self.doc = self._parse(before)

    @property
    def in_change(self) -> bool:
        return self._group is not None

    def _record(self, label: str, before: str) -> None:
        if self.text == before:
            return
        self.undo_stack.append((label, before))
        self.redo_stack.clear()
        self._changed()

    def _changed(self) -> None:
        self.revision += 1
        self.validation = validate_text(self.text, self.path)

    def _table(self, keys, create: bool):
        node = self.doc
        for k in keys:
            if isinstance(k, str) and k not in node:
                if not create:
                    raise DocumentError(f"{self._name(keys)}: no such table")
                node[k] = tomlkit.table()
            try:
                node = node[k]
            except (IndexError, KeyError, TypeError):
                raise DocumentError(f"{self._name(keys)}: no such table") from None
        return node

    @staticmethod
    def _name(keys) -> str:
        out = ""
        for k in keys:
            out += f"[{k}]" if isinstance(k, int) else (("." if out else "") + k)
        return out

    def set(self, keys, value, label: str | None = None) -> None:
        """Set the value at ``keys`` (a tuple; the last is the key or an array index)."""
        keys = tuple(keys)
        with self.change(label or f"set {self._name(keys)}"):
            container = self._table(keys[:-1], create=True)
            if isinstance(keys[-1], int):
                if not isinstance(container, list) or not 0 <= keys[-1] < len(container):
                    raise DocumentError(f"{self._name(keys)}: no such element")
                _assign_array(container, [*container[:keys[-1]], value,
                                          *container[keys[-1] + 1:]])
            else:
                _assign(container, keys[-1], value)

    def set_literal(self, keys, literal: str) -> None:
        """Set from TOML text typed in the panel (``[1.0, 2.0]``, ``"name"``, ``3``)."""
        try:
            value = tomlkit.parse(f"v = {literal}\n")["v"]
        except TOMLKitError:
            raise DocumentError(f"{self._name(keys)}: {literal!r} is not a TOML value") from None
        self.set(keys, value.unwrap() if hasattr(value, "unwrap") else value)

    def remove_key(self, keys) -> None:
        """Delete the key at ``keys`` (an optional field going back to its default)."""
        keys = tuple(keys)
        with self.change(f"remove {self._name(keys)}"):
            container = self._table(keys[:-1], create=False)
            if keys[-1] in container:
                del container[keys[-1]]

    def add_table(self, kind: str, values: dict) -> int:
        """Append a ``[[kind]]`` table with ``values`` (in order); returns its index."""
        if kind not in TABLES:
            raise DocumentError(f"cannot add a [[{kind}]]")
        with self.change(f"add {kind}"):
            table = tomlkit.table()
            for k, v in values.items():
                if isinstance(v, dict):
                    sub = tomlkit.table()
                    for k2, v2 in v.items():
                        sub[k2] = _plain_value(v2)
                    table[k] = sub
                else:
                    table[k] = _plain_value(v)
            table.add(tomlkit.nl())   # a blank line before whatever follows, as by hand
            if kind not in self.doc:
                if not self.text.endswith("\n\n"):
                    self.doc.add(tomlkit.nl())
                self.doc[kind] = tomlkit.aot()
            self.doc[kind].append(table)
        return self.count(kind) - 1

    def delete_table(self, kind: str, index: int) -> None:
        """Delete ``[[kind]]`` number ``index``."""
        if not 0 <= index < self.count(kind):
            raise DocumentError(f"{kind}[{index}]: no such table")
        with self.change(f"delete {kind}[{index}]"):
            del self.doc[kind][index]
            if self.count(kind) == 0:
                del self.doc[kind]

    def unique_name(self, stem: str) -> str:
        """``stem-N`` not used by any box, mesh, lamp or guard."""
        used = {self.get(kind, i, "name") for kind in TABLES for i in range(self.count(kind))}
        n = 1
        while f"{stem}-{n}" in used:
            n += 1
        return f"{stem}-{n}"

    # -- patrols ----------------------------------------------------------------------
    def patrol(self, guard: int) -> list:
        pts = self.get("guard", guard, "patrol", default=[])
        return pts if isinstance(pts, list) else []

    def insert_patrol_point(self, guard: int, at: int, xz) -> None:
        """Insert a point before index ``at`` (``at`` = length appends)."""
        arr = self._patrol_array(guard)
        with self.change(f"add guard[{guard}].patrol[{at}]"):
            arr.insert(max(0, min(at, len(arr))), [_number(v) for v in xz])

    def delete_patrol_point(self, guard: int, k: int) -> None:
        arr = self._patrol_array(guard)
        if not 0 <= k < len(arr):
            raise DocumentError(f"guard[{guard}].patrol[{k}]: no such point")
        with self.change(f"delete guard[{guard}].patrol[{k}]"):
            del arr[k]

    def move_patrol_point(self, guard: int, k: int, to: int) -> None:
        """Reorder: point ``k`` goes to index ``to`` (the others keep their order)."""
        pts = self.patrol(guard)
        if not (0 <= k < len(pts) and 0 <= to < len(pts)) or k == to:
            return
        p = pts.pop(k)
        pts.insert(to, p)
        self.set(("guard", guard, "patrol"), pts, f"reorder guard[{guard}].patrol[{k}]")

    def _patrol_array(self, guard: int):
        arr = None
        if 0 <= guard < self.count("guard"):
            arr = self.doc["guard"][guard].get("patrol")
        if not isinstance(arr, list):
            raise DocumentError(f"guard[{guard}].patrol: not an array of points")
        return arr

    # -- undo -------------------------------------------------------------------------
    def undo(self) -> str | None:
        """Undo the last change; returns its label (None when there is none)."""
        if not self.undo_stack:
            return None
        label, before = self.undo_stack.pop()
        self.redo_stack.append((label, self.text))
        self.doc = self._parse(before)
        self._changed()
        return label

    def redo(self) -> str | None:
        if not self.redo_stack:
            return None
        label, after = self.redo_stack.pop()
        self.undo_stack.append((label, self.text))
        self.doc = self._parse(after)
        self._changed()
        return label

    def replace_text(self, text: str, label: str) -> None:
        """Replace the whole text as one undoable change (a recovered autosave)."""
        before = self.text
        self.doc = self._parse(text)
        self._record(label, before)

    # -- saving -----------------------------------------------------------------------
    def save(self, path=None, force: bool = False) -> Path:
        """Write the text to ``path`` (default: the document's file), atomically.

        Raises
        ------
        SaveRefused
            'invalid' when the level has errors and not ``force``; 'read-only' when the
            file (or its folder) cannot be written; 'io' when writing failed.
        """
        target = Path(path) if path is not None else self.path
        if self.validation.errors and not force:
            n = len(self.validation.errors)
            raise SaveRefused("invalid", f"{target}: not saved: the level has {n} "
                                         f"error{'s' * (n != 1)} (save anyway: Ctrl+Shift+S)")
        if target.exists() and not _writable(target):
            raise SaveRefused("read-only", f"{target}: the file is read-only; "
                                           f"save as another file (F2)")
        folder = target.parent if str(target.parent) else Path(".")
        if not os.access(folder, os.W_OK | os.X_OK):
            raise SaveRefused("read-only", f"{target}: cannot write in {folder}; "
                                           f"save as another file (F2)")
        write_atomic(target, self.text)
        if target.resolve() == self.path.resolve():
            self.saved_text = self.text
            autosave_path(self.path).unlink(missing_ok=True)
        return target

    def autosave(self, now: float | None = None, every: float = AUTOSAVE_SECONDS) -> bool:
        """Write the autosave when there are unsaved changes and ``every`` s have passed
        since the last one; returns whether it wrote."""
        now = time.monotonic() if now is None else now
        if now - self.last_autosave < every or self.revision == self.autosaved_revision:
            return False
        self.last_autosave, self.autosaved_revision = now, self.revision
        if not self.dirty:
            return False
        try:
            write_atomic(autosave_path(self.path), self.text)
        except SaveRefused:
            return False   # a read-only folder: the editor says so when saving
        return True

    def discard_autosave(self) -> None:
        autosave_path(self.path).unlink(missing_ok=True)


def write_atomic(target: Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``target``, then rename it over
    ``target`` (keeping its permission bits when it exists).

    Raises
    ------
    SaveRefused
        'io' with the reason when any step failed (the old file is untouched)."""
    target = Path(target)
    folder = target.parent if str(target.parent) else Path(".")
    fd, tmp = None, None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
        with os.fdopen(fd, "wb") as f:
            fd = None
            f.write(text.encode("utf-8"))
            f.flush()
            os.fsync(f.fileno())
        if target.exists():
            os.chmod(tmp, target.stat().st_mode & 0o7777)
        else:
            os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
        tmp = None
    except OSError as exc:
        raise SaveRefused("io", f"{target}: cannot write: {exc.strerror or exc}") from None
    finally:
        if fd is not None:
            os.close(fd)
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)


def _writable(path: Path) -> bool:
    """Whether ``path`` may be written: its write bits (a file the user marked read-only
    stays so even for root) and the process's access."""
    return bool(path.stat().st_mode & 0o222) and os.access(path, os.W_OK)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def finite(*values) -> bool:
    """Whether all values are finite numbers (a half-typed field is not)."""
    return all(_is_number(v) and math.isfinite(v) for v in values)

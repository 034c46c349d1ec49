"""The editor's side panel: the selected object's fields as editable TOML values, the
level's errors, the coverage and fairness status, the keys. pygame inside functions.

:func:`fields` (pure) lists the rows: the keys of the selected table as the file names
them, in the file's order (a guard's ``[guard.light]`` keys as ``light.KEY``). A row is
edited by typing its TOML value (``[3.0, 0.0, 4.0]``, ``"crate"``, ``1.2``); Enter sets it
through :meth:`LevelDocument.set_literal`, so a typed value is one undo step, validated
like any other change.
"""

from __future__ import annotations

PANEL_W = 380
BG = (30, 32, 38)
TEXT = (232, 232, 232)
DIM = (150, 150, 160)
FOCUS = (90, 200, 255)
ERROR = (255, 90, 90)
OK = (110, 230, 130)

KEYS_HELP = ("drag: move, resize, new box   Alt: no snap   F3: grid",
             "guard selected: click adds a point   [ ]: reorder",
             "Shift+drag a point: the whole patrol",
             "G / L: new guard / lamp   Del: delete   Shift+Del: guard",
             "Tab: next field   Enter: set   O: coverage   K: stance",
             "W: walk grid   F4: 3D view   F: fairness   P: play",
             "Ctrl+Z / Ctrl+Y: undo / redo   Ctrl+S: save   F2: save as")


def fields(doc, selection) -> list[tuple[str, tuple]]:
    """``(label, keys)`` rows of the panel for ``selection`` (None: the level's own)."""
    s = selection
    if s is None:
        rows = [(f"level.{k}", ("level", k)) for k in _keys(doc, ("level",))]
        rows += [(f"world.{k}", ("world", k)) for k in _keys(doc, ("world",))]
        return rows + [(f"tuning.{k}", ("tuning", k)) for k in _keys(doc, ("tuning",))]
    if s.kind == "start":
        return [("player.start", ("player", "start"))]
    if s.kind == "exit":
        return [(f"exit.{k}", ("exit", k)) for k in _keys(doc, ("exit",))]
    return _table_rows(doc, s) + [(NEW_FIELD, (s.kind, s.index, None))]


NEW_FIELD = "+ key = value"
"""The last row of a table: type ``key = value`` (``light.pitch = 30``) to add a field."""


def _table_rows(doc, s) -> list:
    rows = []
    if s.kind == "guard" and s.part == "point" and s.sub >= 0:
        rows.append((f"patrol[{s.sub}]", ("guard", s.index, "patrol", s.sub)))
    for k in _keys(doc, (s.kind, s.index)):
        if s.kind == "guard" and k == "light":
            rows += [(f"light.{k2}", ("guard", s.index, "light", k2))
                     for k2 in _keys(doc, ("guard", s.index, "light"))]
        else:
            rows.append((k, (s.kind, s.index, k)))
    return rows


def _keys(doc, keys) -> list[str]:
    node = doc.get(*keys)
    return list(node.keys()) if isinstance(node, dict) else []


def title(selection, doc) -> str:
    s = selection
    if s is None:
        return "level (nothing selected)"
    if s.kind in ("start", "exit"):
        return {"start": "player start", "exit": "exit zone"}[s.kind]
    name = doc.get(s.kind, s.index, "name", default="?")
    return f"{s.kind}[{s.index}] {name!s}"


class Panel:
    """Focus and typed text of the field being edited."""

    def __init__(self):
        self.focus = None          # index into the rows
        self.buffer = ""
        self.rows: list = []
        self.row_rects: list = []
        self.fresh = False         # the value shown whole: the first typed text replaces it

    def set_rows(self, rows) -> None:
        if rows != self.rows:
            self.rows, self.focus, self.buffer = rows, None, ""

    def next_field(self, doc) -> None:
        if not self.rows:
            return
        self.focus = 0 if self.focus is None else (self.focus + 1) % len(self.rows)
        self.buffer = doc.item_text(*self.rows[self.focus][1]) or ""
        self.fresh = True

    def click(self, pos, doc) -> bool:
        for k, r in enumerate(self.row_rects):
            if r.collidepoint(pos):
                self.focus = k
                self.buffer = doc.item_text(*self.rows[k][1]) or ""
                self.fresh = True
                return True
        return False

    def type(self, text: str) -> None:
        """Typed text: replaces a freshly focused value, else appends."""
        self.buffer = text if self.fresh else self.buffer + text
        self.fresh = False

    def backspace(self) -> None:
        self.buffer = "" if self.fresh else self.buffer[:-1]
        self.fresh = False

    def commit(self, doc) -> str | None:
        """Set the focused field from the buffer; returns an error message or None."""
        from umbra.game.view.editor.document import DocumentError

        if self.focus is None:
            return None
        keys = self.rows[self.focus][1]
        text = self.buffer
        if keys[-1] is None:   # the new-field row: "key = value"
            name, eq, text = self.buffer.partition("=")
            parts = [p.strip() for p in name.split(".")]
            if not eq or not all(p.replace("_", "").isalnum() for p in parts):
                return f"type a new field as key = value (e.g. light.pitch = 30), got {self.buffer!r}"
            keys = (*keys[:-1], *parts)
        try:
            doc.set_literal(keys, text.strip())
        except DocumentError as exc:
            return str(exc)
        return None

    def draw(self, surf, rect, app) -> None:
        """Draw into ``rect`` of ``surf``; ``app`` supplies doc, tools, status."""
        import pygame

        pygame.draw.rect(surf, BG, rect)
        pygame.draw.line(surf, (80, 80, 90), rect.topleft, rect.bottomleft)
        big, small = pygame.font.Font(None, 26), pygame.font.Font(None, 18)
        x, y = rect.x + 10, rect.y + 8
        doc = app.doc
        y = _line(surf, big, f"{doc.get('level', 'name', default='?')}{' *' if doc.dirty else ''}",
                  x, y, TEXT, 24)
        y = _line(surf, small, str(doc.path), x, y, DIM)
        y = _line(surf, small, f"grid {app.tools.grid:g} m (Alt: free)   view: {app.mode}   "
                               f"undo {len(doc.undo_stack)} / redo {len(doc.redo_stack)}", x, y, DIM)
        y += 6
        y = _line(surf, big, title(app.tools.selection, doc), x, y, FOCUS, 24)
        self.row_rects = []
        for k, (label, keys) in enumerate(self.rows):
            on = k == self.focus
            value = self.buffer + "_" if on else (doc.item_text(*keys) or "")
            r = pygame.Rect(x - 4, y - 1, rect.width - 12, 17)
            self.row_rects.append(r)
            if on:
                pygame.draw.rect(surf, (50, 70, 90), r)
            _line(surf, small, f"{label} =", x, y, FOCUS if on else DIM)
            y = _line(surf, small, _clip(small, value, rect.width - 170), x + 150, y, TEXT)
        y += 8
        y = self._errors(surf, rect, x, y, app, big, small)
        y = app.status_lines(surf, x, y, small)
        y = rect.bottom - 16 * len(KEYS_HELP) - 6
        for line in KEYS_HELP:
            y = _line(surf, small, line, x, y, DIM)

    def _errors(self, surf, rect, x, y, app, big, small) -> int:
        from umbra.game.view.levelmap import wrap_text

        errors = app.doc.validation.errors
        if not errors:
            return _line(surf, big, "valid: no errors", x, y, OK, 24)
        y = _line(surf, big, f"{len(errors)} error{'s' * (len(errors) != 1)}", x, y, ERROR, 24)
        prefix = f"{app.doc.path}: "
        for k, m in enumerate(errors[:12]):
            m = m[len(prefix):] if m.startswith(prefix) else m
            for line in wrap_text(small, f"{k + 1}. {m}", rect.width - 24)[:3]:
                y = _line(surf, small, line, x, y, ERROR)
        if len(errors) > 12:
            y = _line(surf, small, f"... and {len(errors) - 12} more", x, y, ERROR)
        return y + 6


def _clip(font, s: str, width: int) -> str:
    if font.size(s)[0] <= width:
        return s
    while s and font.size(s + "...")[0] > width:
        s = s[:-1]
    return s + "..."


def _line(surf, font, s, x, y, color, step: int = 16) -> int:
    surf.blit(font.render(s, True, color), (x, y))
    return y + step

"""The editor panel's rows and typed values (no window)."""

from __future__ import annotations

from umbra.game.view.editor.document import LevelDocument
from umbra.game.view.editor.panel import NEW_FIELD, Panel, fields
from umbra.game.view.editor.tools import Pick
from umbra.paths import level_dir


def _doc():
    return LevelDocument.open(level_dir() / "tutorial.toml")


def test_rows_are_the_tables_keys_in_file_order_with_the_guards_light():
    doc = _doc()
    rows = fields(doc, Pick("guard", 0, "point", 1))
    labels = [r[0] for r in rows]
    assert labels[:6] == ["patrol[1]", "name", "patrol", "mode", "speed", "light.outer_angle"]
    assert labels[-1] == NEW_FIELD and "light.sweep_period" in labels
    assert fields(doc, Pick("start")) == [("player.start", ("player", "start"))]
    assert [r[0] for r in fields(doc, None)][:3] == ["level.name", "level.description", "level.ambient"]


def test_typing_replaces_the_focused_value_and_enter_sets_it():
    doc, p = _doc(), Panel()
    p.set_rows(fields(doc, Pick("box", 5)))
    p.next_field(doc), p.next_field(doc)                   # name, then min
    assert p.buffer == "[3.0, 0.0, 4.0]"
    p.type("[3.0, 0.0, 4.2")
    p.type("5]")
    assert p.commit(doc) is None and doc.get("box", 5, "min") == [3.0, 0.0, 4.25]
    assert doc.undo_stack[-1][0] == "set box[5].min"


def test_the_new_field_row_adds_a_key_and_bad_text_is_a_message():
    doc, p = _doc(), Panel()
    p.set_rows(fields(doc, Pick("guard", 0)))
    p.focus = len(p.rows) - 1
    p.type("light.height = 1.2")
    assert p.commit(doc) is None and doc.get("guard", 0, "light", "height") == 1.2
    p.buffer = "height 1.2"
    assert "key = value" in p.commit(doc)
    p.focus = 0
    p.buffer = "1,2"
    assert "is not a TOML value" in p.commit(doc)

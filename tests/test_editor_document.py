"""The editor's document model: byte-exact round trips, line-local edits, undo/redo,
validation with the loader's messages, atomic save, read-only refusal, autosave."""

from __future__ import annotations

import difflib
import os
import stat
from pathlib import Path

import pytest

from umbra.game.level import LevelError, load_level
from umbra.game.view.editor.document import (DocumentError, LevelDocument, SaveRefused,
                                             autosave_path, find_autosave, new_level_text,
                                             validate_text)
from umbra.paths import bundled_levels, level_dir

BUNDLED = [level_dir() / f"{name}.toml" for name in bundled_levels()]   # not campaign.toml


def _changed_lines(a: str, b: str) -> tuple[list[str], list[str]]:
    """(removed, added) lines of the diff a -> b."""
    rem, add = [], []
    for line in difflib.unified_diff(a.splitlines(), b.splitlines(), lineterm="", n=0):
        if line.startswith(("---", "+++", "@@")):
            continue
        (rem if line.startswith("-") else add).append(line[1:])
    return rem, add


def _copy(tmp_path, name="tutorial") -> Path:
    dst = tmp_path / f"{name}.toml"
    dst.write_bytes((level_dir() / f"{name}.toml").read_bytes())
    return dst


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.stem)
def test_saving_an_unchanged_bundled_level_gives_the_same_bytes(path, tmp_path):
    doc = LevelDocument.open(path)
    out = doc.save(tmp_path / path.name)
    assert out.read_bytes() == path.read_bytes()
    assert doc.validation.ok and not doc.dirty


def test_moving_a_box_changes_only_its_two_corner_lines(tmp_path):
    doc = LevelDocument.open(_copy(tmp_path))
    i = [doc.get("box", k, "name") for k in range(doc.count("box"))].index("crate-a")
    before = doc.text
    doc.set(("box", i, "min"), [3.5, 0.0, 4.25])
    doc.set(("box", i, "max"), [5.0, 1.2, 5.75])
    rem, add = _changed_lines(before, doc.text)
    assert rem == ["min = [3.0, 0.0, 4.0]", "max = [4.5, 1.2, 5.5]"]
    assert add == ["min = [3.5, 0.0, 4.25]", "max = [5.0, 1.2, 5.75]"]


def test_an_edit_keeps_the_comment_on_its_line_and_unedited_number_spellings():
    text = 'x = [1.50, 2e0, 3]   # keep me\ny = 7\n'
    doc = LevelDocument(text, "x.toml")
    doc.set(("x",), [1.5, 2.0, 4.0])
    assert doc.text == 'x = [1.50, 2e0, 4]   # keep me\ny = 7\n'   # int stays int
    doc.set(("x", 0), 0.1 + 0.2)
    assert doc.text.startswith("x = [0.3, 2e0, 4]")               # rounded to mm


def test_adding_a_patrol_point_changes_only_the_patrol_line(tmp_path):
    doc = LevelDocument.open(_copy(tmp_path))
    before = doc.text
    doc.insert_patrol_point(0, 2, (11.0, 8.8))
    rem, add = _changed_lines(before, doc.text)
    assert rem == ["patrol = [[13.0, 6.1], [9.2, 6.1]]"]
    assert add == ["patrol = [[13.0, 6.1], [9.2, 6.1], [11.0, 8.8]]"]


def test_patrol_points_delete_and_reorder():
    doc = LevelDocument.open(level_dir() / "warehouse.toml")
    start = doc.patrol(0)
    doc.move_patrol_point(0, 0, 2)
    assert doc.patrol(0) == [start[1], start[2], start[0], start[3]]
    doc.delete_patrol_point(0, 1)
    assert doc.patrol(0) == [start[1], start[0], start[3]]
    with pytest.raises(DocumentError, match=r"guard\[0\]\.patrol\[7\]: no such point"):
        doc.delete_patrol_point(0, 7)
    doc.undo(), doc.undo()
    assert doc.patrol(0) == start


def test_added_box_is_a_new_table_after_the_last_box_and_deletion_removes_it(tmp_path):
    doc = LevelDocument.open(_copy(tmp_path))
    before = doc.text
    n = doc.count("box")
    name = doc.unique_name("box")
    k = doc.add_table("box", {"name": name, "min": [5.0, 0.0, 1.0], "max": [6.0, 1.0, 2.0]})
    assert k == n and name == "box-1"
    rem, add = _changed_lines(before, doc.text)
    assert rem == [] and add == ["[[box]]", 'name = "box-1"', "min = [5.0, 0.0, 1.0]",
                                 "max = [6.0, 1.0, 2.0]", ""]
    level = doc.validation.level
    assert level is not None and level.boxes[-1].name == "box-1"
    doc.delete_table("box", k)
    assert doc.text == before


def test_undo_and_redo_restore_every_change_byte_for_byte(tmp_path):
    doc = LevelDocument.open(_copy(tmp_path, "warehouse"))
    texts = [doc.text]
    doc.set(("player", "start"), [2.5, 2.0]); texts.append(doc.text)
    doc.add_table("guard", {"name": "g-new", "patrol": [[5.0, 2.0], [8.0, 2.0]]}); texts.append(doc.text)
    doc.delete_table("box", 3); texts.append(doc.text)
    doc.set(("guard", 0, "light", "pitch"), 30.0); texts.append(doc.text)
    doc.set(("exit", "min"), [21.5, 13.0]); texts.append(doc.text)
    for want in reversed(texts[:-1]):
        assert doc.undo() is not None and doc.text == want
    assert doc.undo() is None and not doc.dirty
    for want in texts[1:]:
        assert doc.redo() is not None and doc.text == want
    assert doc.redo() is None


def test_a_new_change_after_undo_clears_redo():
    doc = LevelDocument.open(level_dir() / "tutorial.toml")
    doc.set(("player", "start"), [2.0, 2.0])
    doc.undo()
    doc.set(("player", "start"), [2.5, 2.0])
    assert doc.redo() is None and doc.get("player", "start") == [2.5, 2.0]


def test_setting_an_unchanged_value_makes_no_undo_step():
    doc = LevelDocument.open(level_dir() / "tutorial.toml")
    doc.set(("player", "start"), [1.5, 2.0])
    assert doc.undo_stack == [] and doc.revision == 0


def test_grouped_edits_undo_as_one_step():
    doc = LevelDocument.open(level_dir() / "tutorial.toml")
    before = doc.text
    with doc.change("move crate"):
        doc.set(("box", 5, "min"), [3.5, 0.0, 4.0])
        doc.set(("box", 5, "max"), [5.0, 1.2, 5.5])
    assert len(doc.undo_stack) == 1 and doc.undo() == "move crate" and doc.text == before


def test_validation_after_each_change_has_the_level_check_messages(tmp_path):
    path = _copy(tmp_path)
    doc = LevelDocument.open(path)
    doc.set(("player", "start"), [3.5, 4.5])          # inside crate-a
    doc.set(("guard", 0, "sped"), 2.0)
    path.write_text(doc.text)
    with pytest.raises(LevelError) as exc:
        load_level(path)
    assert doc.validation.errors == exc.value.errors
    assert any("player.start" in e and "crate-a" in e for e in doc.validation.errors)
    assert any("did you mean 'speed'" in e for e in doc.validation.errors)
    assert doc.validation.partial is not None      # the rest still parsed and drawn
    doc.undo(), doc.undo()
    assert doc.validation.ok


def test_panel_literals_set_typed_values_and_bad_ones_are_refused():
    doc = LevelDocument.open(level_dir() / "tutorial.toml")
    doc.set_literal(("guard", 0, "speed"), "1.25")
    doc.set_literal(("guard", 0, "mode"), '"loop"')
    assert doc.get("guard", 0, "speed") == 1.25 and doc.get("guard", 0, "mode") == "loop"
    with pytest.raises(DocumentError, match=r"guard\[0\]\.speed: '1,2' is not a TOML value"):
        doc.set_literal(("guard", 0, "speed"), "1,2")


def test_an_invalid_level_is_not_saved_unless_forced(tmp_path):
    path = _copy(tmp_path)
    original = path.read_bytes()
    doc = LevelDocument.open(path)
    doc.set(("player", "start"), [3.5, 4.5])
    with pytest.raises(SaveRefused) as exc:
        doc.save()
    assert exc.value.reason == "invalid" and "1 error" in str(exc.value)
    assert path.read_bytes() == original
    doc.save(force=True)
    assert path.read_text() == doc.text and not doc.dirty


def test_a_read_only_file_is_refused_and_save_as_works(tmp_path):
    path = _copy(tmp_path)
    path.chmod(stat.S_IRUSR)
    doc = LevelDocument.open(path)
    doc.set(("player", "start"), [2.0, 2.0])
    with pytest.raises(SaveRefused) as exc:
        doc.save()
    assert exc.value.reason == "read-only" and "save as" in str(exc.value)
    other = doc.save(tmp_path / "copy.toml")
    assert other.read_text() == doc.text and doc.dirty   # the file itself is unsaved


def test_a_file_the_process_cannot_write_is_refused(tmp_path, monkeypatch):
    path = _copy(tmp_path)
    doc = LevelDocument.open(path)
    doc.set(("player", "start"), [2.0, 2.0])
    real = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: False if Path(p) == path else real(p, mode))
    with pytest.raises(SaveRefused, match="read-only"):
        doc.save()


def test_save_replaces_the_file_through_a_rename_and_keeps_its_mode(tmp_path, monkeypatch):
    path = _copy(tmp_path)
    path.chmod(0o640)
    doc = LevelDocument.open(path)
    doc.set(("player", "start"), [2.0, 2.0])
    renames = []
    real = os.replace
    monkeypatch.setattr(os, "replace", lambda a, b: (renames.append((Path(a), Path(b))), real(a, b)))
    doc.save()
    assert len(renames) == 1 and renames[0][1] == path and renames[0][0].parent == tmp_path
    assert stat.S_IMODE(path.stat().st_mode) == 0o640
    assert [p.name for p in tmp_path.iterdir()] == [path.name]   # no temporary left


def test_a_failed_write_leaves_the_old_file(tmp_path, monkeypatch):
    path = _copy(tmp_path)
    original = path.read_bytes()
    doc = LevelDocument.open(path)
    doc.set(("player", "start"), [2.0, 2.0])

    def boom(a, b):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(SaveRefused, match="No space left") as exc:
        doc.save()
    assert exc.value.reason == "io" and path.read_bytes() == original
    assert [p.name for p in tmp_path.iterdir()] == [path.name]


def test_autosave_is_written_after_the_interval_offered_back_and_removed_by_save(tmp_path):
    path = _copy(tmp_path)
    doc = LevelDocument.open(path)
    assert not doc.autosave(now=doc.last_autosave + 100)       # nothing changed
    doc.set(("player", "start"), [2.0, 2.0])
    assert not doc.autosave(now=doc.last_autosave + 1, every=30)
    assert doc.autosave(now=doc.last_autosave + 31, every=30)
    assert autosave_path(path).read_text() == doc.text
    assert find_autosave(path) == doc.text                     # offered on the next start
    doc.save()
    assert not autosave_path(path).exists() and find_autosave(path) is None


def test_recovering_an_autosave_is_one_undoable_change(tmp_path):
    path = _copy(tmp_path)
    autosave_path(path).write_text(path.read_text().replace("[1.5, 2.0]", "[2.5, 2.0]"))
    doc = LevelDocument.open(path)
    doc.replace_text(find_autosave(path), "recover autosave")
    assert doc.get("player", "start") == [2.5, 2.0] and doc.dirty
    doc.undo()
    assert doc.get("player", "start") == [1.5, 2.0]


def test_opening_bad_files_gives_one_line_errors(tmp_path):
    with pytest.raises(DocumentError, match=r"nope\.toml: no such file"):
        LevelDocument.open(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[level\nname = 1\n")
    with pytest.raises(DocumentError) as exc:
        LevelDocument.open(bad)
    assert "bad.toml: TOML syntax error" in str(exc.value) and "\n" not in str(exc.value)


def test_the_new_level_template_is_valid():
    v = validate_text(new_level_text("Mine"), "mine.toml")
    assert v.ok and v.level.name == "Mine"


def test_autosave_in_a_folder_that_cannot_be_written_fails_quietly(tmp_path, monkeypatch):
    doc = LevelDocument.open(_copy(tmp_path))
    doc.set(("player", "start"), [2.0, 2.0])

    def refuse(*a, **k):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr("tempfile.mkstemp", refuse)
    assert doc.autosave(now=doc.last_autosave + 100) is False
    assert not autosave_path(doc.path).exists()

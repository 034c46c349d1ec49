"""Saved progress (umbra.game.view.progress): every way the file can be missing or bad."""

from __future__ import annotations

import json
import os

import pytest

from umbra.game.view import progress as pg
from umbra.game.view.progress import Progress, ProgressStore, Settings


def _store(folder):
    lines = []
    return ProgressStore(folder, warn=lines.append), lines


def test_missing_file_gives_defaults_and_no_warning(tmp_path):
    store, lines = _store(tmp_path / "new")
    p = store.load()
    assert p.levels == {} and p.settings == Settings() and lines == []


def test_saved_progress_loads_back_equal(tmp_path):
    store, lines = _store(tmp_path / "d")
    p = Progress()
    assert p.record_run("tutorial", "escaped", 14.25) == (None, True)
    assert p.record_run("tutorial", "escaped", 15.0) == (14.25, False)
    assert p.record_run("tutorial", "caught", 3.7) == (14.25, False)
    assert p.record_run("tutorial", "escaped", 12.5) == (14.25, True)
    p.settings = Settings(quality="low", fps=45.0, volume=0.3, muted=True)
    assert store.save(p) and lines == []
    back = ProgressStore(tmp_path / "d").load()
    assert back.record_of("tutorial") == pg.LevelRecord(attempts=4, escapes=3, best_time=12.5)
    assert back.settings == p.settings and back.finished("tutorial") and not back.finished("cellar")
    data = json.loads((tmp_path / "d" / "progress.json").read_text())
    assert data["version"] == pg.VERSION
    # Atomic write: no temporary file is left beside it.
    assert sorted(f.name for f in (tmp_path / "d").iterdir()) == ["progress.json"]


@pytest.mark.parametrize("content, why", [
    ("{not json", "not valid JSON"),
    ('{"version": 1, "levels": {"tutorial": {"attempts": 2, "esc', "not valid JSON"),   # truncated
    ("", "not valid JSON"),
    ("[1, 2]", "not a progress file"),
    ('{"version": 1, "levels": [3]}', "'levels' is not a table"),
    ('{"version": 99, "levels": {}}', "written by a newer Umbra (format 99"),
    (b"\xff\xfe\x00garbage", "cannot be read"),
])
def test_bad_file_is_moved_aside_with_one_warning(tmp_path, content, why):
    path = tmp_path / "progress.json"
    (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
    store, lines = _store(tmp_path)
    p = store.load()
    assert p.levels == {} and p.settings == Settings()
    assert len(lines) == 1 and "\n" not in lines[0] and why in lines[0] and "moved aside" in lines[0]
    aside = [f for f in tmp_path.iterdir() if f.name.startswith("progress.json.bad-")]
    assert len(aside) == 1
    assert aside[0].read_bytes() == (content if isinstance(content, bytes) else content.encode())
    assert not path.exists()
    # The game goes on and saves afresh.
    p.record_run("cellar", "escaped", 20.0)
    assert store.save(p) and ProgressStore(tmp_path).load().record_of("cellar").best_time == 20.0


def test_out_of_range_settings_take_defaults(tmp_path):
    (tmp_path / "progress.json").write_text(json.dumps({
        "version": 1, "levels": {"x": {"attempts": -3, "escapes": "many", "best_time": True}},
        "settings": {"quality": "ultra", "fps": 1e9, "volume": 0.25, "muted": 1}}))
    store, lines = _store(tmp_path)
    p = store.load()
    assert lines == []
    assert p.record_of("x") == pg.LevelRecord(0, 0, None)
    assert p.settings == Settings(volume=0.25)


def test_unwritable_folder_warns_once_and_plays_on(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    store, lines = _store(blocker / "umbra")    # a folder under a file cannot be made
    p = store.load()
    assert p.levels == {} and lines == []
    p.record_run("tutorial", "escaped", 14.0)
    assert store.save(p) is False and store.save(p) is False
    assert len(lines) == 1 and "cannot save progress" in lines[0] and "without saving" in lines[0]


def test_read_only_folder_warns_and_plays_on(tmp_path, monkeypatch):
    folder = tmp_path / "ro"
    folder.mkdir()
    store, lines = _store(folder)
    p = store.load()
    folder.chmod(0o555)
    if os.geteuid() == 0:
        # root writes through permission bits; the file system's answer is the same error.
        def refuse(*a, **k):
            raise PermissionError(13, "Permission denied")
        monkeypatch.setattr(pg.tempfile, "mkstemp", refuse)
    try:
        assert store.save(p) is False
    finally:
        folder.chmod(0o755)
    assert len(lines) == 1 and "Permission denied" in lines[0] and "playing on without saving" in lines[0]
    assert list(folder.iterdir()) == []


def test_bad_file_that_cannot_be_moved_is_kept_and_never_overwritten(tmp_path, monkeypatch):
    (tmp_path / "progress.json").write_text("{bad")
    real_replace = os.replace

    def refuse(src, dst):
        if str(dst).startswith(str(tmp_path / "progress.json.bad")):
            raise PermissionError(13, "Permission denied")
        return real_replace(src, dst)
    monkeypatch.setattr(pg.os, "replace", refuse)
    store, lines = _store(tmp_path)
    p = store.load()
    assert len(lines) == 1 and "cannot be moved aside" in lines[0]
    assert store.save(p) is False
    assert (tmp_path / "progress.json").read_text() == "{bad"


def test_data_dir_override_and_platform_default(monkeypatch, tmp_path):
    monkeypatch.setenv(pg.ENV_DATA_DIR, str(tmp_path / "x"))
    assert pg.data_dir() == tmp_path / "x"
    monkeypatch.delenv(pg.ENV_DATA_DIR)
    import platformdirs

    assert pg.data_dir() == platformdirs.user_data_path("umbra", appauthor=False)

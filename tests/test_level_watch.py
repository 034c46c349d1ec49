"""`umbra level watch` and `umbra play --watch`: re-check when the level or a mesh changes."""

from __future__ import annotations

import os
import shutil
import threading
import time
import types
from pathlib import Path

from umbra.game.level.watch import FileWatch, level_files
from umbra.cli import main

LEVELS = Path(__file__).parent.parent / "levels"
BAD = Path(__file__).parent / "levels" / "bad"


def touch_later(path: Path, text: str | None = None):
    """Rewrite (or touch) ``path`` with a modification time surely different from before."""
    st = path.stat()
    if text is not None:
        path.write_text(text)
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))


def test_file_watch_sees_level_and_mesh_changes(tmp_path):
    shutil.copy(LEVELS / "courtyard.toml", tmp_path / "c.toml")
    (tmp_path / "meshes").mkdir()
    shutil.copy(LEVELS / "meshes" / "statue.obj", tmp_path / "meshes" / "statue.obj")
    lv = tmp_path / "c.toml"
    assert level_files(lv) == [lv, tmp_path / "meshes" / "statue.obj"]
    w = FileWatch(lv, min_interval=0.0)
    assert not w.changed()
    touch_later(tmp_path / "meshes" / "statue.obj")
    assert w.changed() and not w.changed()
    touch_later(lv, lv.read_text() + "\n# edited\n")
    assert w.changed() and not w.changed()
    (tmp_path / "meshes" / "statue.obj").unlink()
    assert w.changed()


def test_file_watch_rate_limit(tmp_path):
    lv = tmp_path / "t.toml"
    shutil.copy(LEVELS / "tutorial.toml", lv)
    w = FileWatch(lv, min_interval=3600.0)
    assert not w.changed()          # first look
    touch_later(lv)
    assert not w.changed()          # too soon to look again


def test_level_watch_rechecks_and_redraws_on_save(tmp_path, capsys):
    lv = tmp_path / "t.toml"
    good = (LEVELS / "tutorial.toml").read_text()
    lv.write_text(good)
    out = tmp_path / "map.png"
    rc = {}
    t = threading.Thread(target=lambda: rc.setdefault("rc", main(
        ["level", "watch", str(lv), "--out", str(out), "--interval", "0.01", "--checks", "2"])))
    t.start()
    deadline = time.monotonic() + 20
    while not out.exists() and time.monotonic() < deadline:
        time.sleep(0.02)
    assert out.exists()
    first = out.read_bytes()
    time.sleep(0.05)
    bad = good.replace("[player]", "[player]\nstart = [-5.0, 1.0]\n[bogus]", 1)
    touch_later(lv, bad)
    t.join(20)
    assert not t.is_alive()
    text = capsys.readouterr().out
    assert rc["rc"] == 1                              # the last check found errors
    assert "ok: 'Tutorial'" in text
    assert "error" in text and "bogus" in text
    assert text.count("map written to") == 2
    assert out.read_bytes() != first                 # redrawn, with the errors


def test_play_watch_reloads_like_f5(tmp_path):
    from umbra.game.view.session import Session

    lv = tmp_path / "t.toml"
    shutil.copy(LEVELS / "tutorial.toml", lv)
    reloads = []
    fake = types.SimpleNamespace(opts=types.SimpleNamespace(watch=True, level_path=lv),
                                 reload=lambda: reloads.append(1))
    Session.watch_files(fake)               # starts watching
    fake.file_watch.min_interval = 0.0
    Session.watch_files(fake)
    assert reloads == []
    touch_later(lv)
    Session.watch_files(fake)
    assert reloads == [1]
    fake.opts.watch = False
    touch_later(lv)
    Session.watch_files(fake)
    assert reloads == [1]

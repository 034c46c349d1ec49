"""``umbra edit`` in a real window under Xvfb, driven by scripted keys, mouse and text:
the saved file is compared with the expected TOML text, screenshots are read back."""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from umbra.game.level import LevelError, load_level
from umbra.game.view.editor.script import parse_editor_script

ROOT = Path(__file__).resolve().parent.parent
UMBRA = [sys.executable, "-c", "import sys; from umbra.cli import main; sys.exit(main(sys.argv[1:]))"]
TUTORIAL = (ROOT / "levels" / "tutorial.toml").read_text()

# Move crate-a by (1, 0.5) m, select the guard's first point and click beside it (a new
# point after it), undo, redo, save.
EDITS = [{"frame": 1, "mouse": "down", "at": [3.7, 4.7]},
         {"frame": 2, "mouse": "move", "at": [4.2, 4.9]},
         {"frame": 3, "mouse": "up", "at": [4.7, 5.2]},
         {"frame": 4, "mouse": "click", "at": [13.0, 6.1]},
         {"frame": 5, "mouse": "click", "at": [13.1, 4.9]},
         [6, "ctrl+z"], [7, "ctrl+y"], [8, "ctrl+s"]]
EXPECTED = (TUTORIAL.replace("min = [3.0, 0.0, 4.0]\nmax = [4.5, 1.2, 5.5]",
                             "min = [4.0, 0.0, 4.5]\nmax = [5.5, 1.2, 6.0]")
            .replace("patrol = [[13.0, 6.1], [9.2, 6.1]]",
                     "patrol = [[13.0, 6.1], [13.0, 5.0], [9.2, 6.1]]"))


def _need_xvfb():
    if shutil.which("xvfb-run") is None:
        if os.environ.get("UMBRA_REQUIRE_GL") == "1":
            pytest.fail("UMBRA_REQUIRE_GL=1 but xvfb-run is not installed")
        pytest.skip("xvfb-run not installed")


def _edit(tmp_path, level, script, frames, *extra, size="1100x700"):
    _need_xvfb()
    (tmp_path / "script.json").write_text(json.dumps(script))
    log = tmp_path / "log.json"
    r = subprocess.run(
        ["xvfb-run", "-a", "-s", "-screen 0 1400x900x24"] + UMBRA
        + ["edit", str(level), "--script", str(tmp_path / "script.json"), "--frames", str(frames),
           "--size", size, "--log", str(log), "--screenshot-dir", str(tmp_path), *extra],
        capture_output=True, text=True, cwd=ROOT, timeout=500,
        env={k: v for k, v in os.environ.items() if k != "SDL_VIDEODRIVER"})
    data = json.loads(log.read_text()) if log.exists() else None
    return r, data


def _rgb(png):
    import pygame

    return pygame.surfarray.array3d(pygame.image.load(str(png))).astype(int)   # (W, H, 3)


def _px(data, xz):
    v = data["view"]
    p = (np.asarray(xz, float) - v["origin"]) * v["scale"] + v["margin"]
    return int(round(p[0])), int(round(p[1]))


def test_script_events_parse_keys_mouse_and_text():
    ev = parse_editor_script([[3, "ctrl+z"], {"frame": 1, "mouse": "click", "at": [1, 2], "mods": ["Alt"]},
                              {"frame": 2, "text": "1.5"}, [4, "delete", "up"]])
    assert [(e.frame, e.kind, e.key or e.action or e.text) for e in ev] == [
        (1, "mouse", "down"), (1, "mouse", "up"), (2, "text", "1.5"), (3, "key", "z"),
        (3, "key", "z"), (4, "key", "delete")]
    assert ev[0].at == (1.0, 2.0) and ev[0].mods == {"alt"} and ev[3].mods == {"ctrl"} and ev[3].down
    assert not ev[4].down and not ev[5].down
    for bad in ([1.5, "z"], {"frame": 1, "mouse": "drag", "at": [0, 0]}, {"frame": 1, "mouse": "down"},
                [1, "hyper+z"], {"frame": 1, "text": 3}):
        with pytest.raises(ValueError, match="script event 0"):
            parse_editor_script([bad])


def test_a_missing_file_is_one_line(tmp_path):
    r = subprocess.run(UMBRA + ["edit", str(tmp_path / "nope.toml")], capture_output=True,
                       text=True, cwd=ROOT)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "nope.toml: no such level file" in lines[0] and "--new" in lines[0]


def test_new_refuses_an_existing_file(tmp_path):
    p = tmp_path / "x.toml"
    p.write_text(TUTORIAL)
    r = subprocess.run(UMBRA + ["edit", "--new", str(p)], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2 and "already exists" in r.stderr and len(r.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_move_add_point_undo_redo_save_gives_the_expected_toml(tmp_path):
    level = tmp_path / "tutorial.toml"
    level.write_text(TUTORIAL)
    out = tmp_path / "out.toml"
    r, data = _edit(tmp_path, level, EDITS, 10, "--save-as", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    assert level.read_text() == EXPECTED            # Ctrl+S
    assert out.read_text() == EXPECTED              # --save-as at the end
    assert data["undo"] == ["move box[5]", "add guard[0].patrol[1]"] and not data["dirty"]
    assert any(m.startswith("undo: add guard[0].patrol[1]") for m in data["messages"])
    assert not (tmp_path / "tutorial.toml.autosave").exists()


@pytest.mark.slow
def test_the_coverage_overlay_tints_watched_floor_and_leaves_safe_floor(tmp_path):
    from umbra.game.view.editor.coverage import compute

    level = tmp_path / "tutorial.toml"
    level.write_text(TUTORIAL)
    script = [[1, "o"], [3, "f12"], [4, "o"], [5, "f12"]]
    r, data = _edit(tmp_path, level, script, 7)
    assert r.returncode == 0, r.stdout + r.stderr
    on, off = (_rgb(p) for p in data["screenshots"])
    cov = compute(load_level(level), cell=0.5, every=6)
    share = np.nan_to_num(cov.share["walk"], nan=-1)
    j, i = np.unravel_index(np.argmax(share), share.shape)
    watched = cov.centres()[j, i]
    safe = (5.25, 1.25)                      # the dark north-west room, behind the divider
    assert share.max() > 0.4 and cov.at(safe) == 0.0
    magenta = lambda c: (c[0] - c[1]) + (c[2] - c[1])   # noqa: E731
    w, s = _px(data, watched), _px(data, safe)
    assert magenta(on[w]) > magenta(off[w]) + 60     # tinted where a guard sees you
    assert np.array_equal(on[s], off[s])             # untouched where none does


@pytest.mark.slow
def test_a_level_with_errors_opens_listed_and_stays_editable(tmp_path):
    level = tmp_path / "broken.toml"
    level.write_text(TUTORIAL.replace("start = [1.5, 2.0]", "start = [3.5, 4.5]"))   # in crate-a
    with pytest.raises(LevelError) as exc:
        load_level(level)
    # Ctrl+S is refused while it has errors; dragging the start out of the crate fixes it.
    script = [[1, "ctrl+s"], [2, "f12"],
              {"frame": 3, "mouse": "down", "at": [3.5, 4.5]}, {"frame": 4, "mouse": "up", "at": [1.5, 2.0]},
              [5, "ctrl+s"]]
    r, data = _edit(tmp_path, level, script, 7)
    assert r.returncode == 0, r.stdout + r.stderr
    assert any("not saved: the level has 1 error" in m for m in data["messages"])
    assert data["errors"] == [] and level.read_text() == TUTORIAL
    shot = _rgb(data["screenshots"][0])
    x, y = _px(data, (3.5, 4.5))                     # the error's red mark around the start
    ring = shot[x - 14:x + 15, y - 14:y + 15].reshape(-1, 3)
    assert ((ring[:, 0] > 200) & (ring[:, 1] < 80) & (ring[:, 2] < 80)).sum() > 20
    assert "player.start" in exc.value.errors[0]


@pytest.mark.slow
def test_a_read_only_file_refuses_to_save_and_offers_save_as(tmp_path):
    level = tmp_path / "ro.toml"
    level.write_text(TUTORIAL)
    level.chmod(stat.S_IRUSR | stat.S_IRGRP)
    script = [{"frame": 1, "mouse": "down", "at": [1.5, 2.0]}, {"frame": 2, "mouse": "up", "at": [2.0, 2.0]},
              [3, "ctrl+s"], [4, "return"]]          # the save-as prompt, prefilled: Enter
    r, data = _edit(tmp_path, level, script, 6)
    assert r.returncode == 0, r.stdout + r.stderr
    assert any("ro.toml: the file is read-only; save as another file" in m for m in data["messages"])
    assert level.read_text() == TUTORIAL
    copy = tmp_path / "ro-copy.toml"
    assert copy.read_text() == TUTORIAL.replace("start = [1.5, 2.0]", "start = [2.0, 2.0]")


@pytest.mark.slow
def test_a_mesh_that_fails_to_load_is_drawn_as_a_box_with_its_error(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "statue.obj").write_text("v 1 2\n")
    level = tmp_path / "courtyard.toml"
    level.write_text((ROOT / "levels" / "courtyard.toml").read_text())
    r, data = _edit(tmp_path, level, [[1, "f12"]], 3)
    assert r.returncode == 0, r.stdout + r.stderr
    assert len(data["errors"]) == 1 and "mesh[0].file: cannot load mesh" in data["errors"][0]
    shot = _rgb(data["screenshots"][0])
    x0, y0 = _px(data, (14.4, 10.4))
    x1, y1 = _px(data, (15.6, 11.6))                 # the 1.2 m placeholder (scale 1.2)
    edge = shot[x0 - 2:x1 + 3, y0 - 2:y0 + 3].reshape(-1, 3)
    assert ((edge[:, 0] > 200) & (edge[:, 1] < 110)).sum() > 10


@pytest.mark.slow
def test_play_from_the_editor_returns_with_the_unsaved_state(tmp_path):
    level = tmp_path / "tutorial.toml"
    level.write_text(TUTORIAL)
    out = tmp_path / "out.toml"
    play = [[0, "s", "down"], [40, "s", "up"], [42, "escape", "down"], [43, "escape", "up"],
            [44, "escape", "down"], [45, "escape", "up"]]
    script = EDITS[:3] + [{"frame": 4, "key": "p", "play": play}, [5, "f12"]]
    r, data = _edit(tmp_path, level, script, 7, "--save-as", str(out), size="640x400")
    assert r.returncode == 0, r.stdout + r.stderr
    assert len(data["played"]) == 1 and data["played"][0]["status"] == "playing"
    assert 40 <= data["played"][0]["frames"] <= 60
    assert data["undo"] == ["move box[5]"] and level.read_text() == TUTORIAL
    assert "min = [4.0, 0.0, 4.5]" in out.read_text()


@pytest.mark.slow
def test_check_fairness_runs_level_check_beatable_and_draws_the_planners_route(tmp_path):
    level = tmp_path / "tutorial.toml"
    level.write_text(TUTORIAL)
    r, data = _edit(tmp_path, level, [[1, "f"], [3, "f12"]], 5, "--seeds", "1", "--seconds", "60")
    assert r.returncode == 0, r.stdout + r.stderr
    f = data["fairness"]
    assert data["fairness_stages"] == ["planner", "rush", "idle", "random", "route"]
    assert f["line"] == "planner escapes 1/1, rush caught 1/1, idle caught 0/1 in 60 s, random escapes 0/1; the planner's escapes use no switch"
    assert f["fair"] and f["route_won"] and any(m == f"fairness: {f['line']}" for m in data["messages"])
    route = np.array(f["route"])
    assert np.allclose(route[0], (1.5, 2.0)) and 14.0 <= route[-1][0] <= 15.6
    shot = _rgb(data["screenshots"][0])
    x, y = _px(data, route[len(route) // 3])
    near = shot[x - 3:x + 4, y - 3:y + 4].reshape(-1, 3)
    assert ((near[:, 1] > 200) & (near[:, 0] < 140)).any()     # the green route line


@pytest.mark.slow
def test_an_autosave_is_offered_back_and_a_typed_field_value_is_saved(tmp_path):
    level = tmp_path / "tutorial.toml"
    level.write_text(TUTORIAL)
    auto = tmp_path / "tutorial.toml.autosave"
    auto.write_text(TUTORIAL.replace("start = [1.5, 2.0]", "start = [2.5, 2.0]"))
    script = [[1, "y"], {"frame": 2, "mouse": "click", "at": [3.7, 4.7]}, [3, "tab"], [4, "tab"],
              {"frame": 5, "text": "[3.0, 0.0, 4.25]"}, [6, "return"], [7, "ctrl+s"]]
    r, data = _edit(tmp_path, level, script, 9)
    assert r.returncode == 0, r.stdout + r.stderr
    assert data["messages"][0].startswith("an autosave with unsaved changes exists")
    assert level.read_text() == (TUTORIAL.replace("start = [1.5, 2.0]", "start = [2.5, 2.0]")
                                 .replace("min = [3.0, 0.0, 4.0]", "min = [3.0, 0.0, 4.25]"))
    assert data["undo"] == ["recover autosave", "set box[5].min"] and not auto.exists()


@pytest.mark.slow
def test_f4_shows_the_games_3d_view_of_the_edited_level(tmp_path):
    level = tmp_path / "tutorial.toml"
    level.write_text(TUTORIAL)
    script = EDITS[:3] + [[4, "f12"], [5, "f4"], [7, "f12"], [8, "f4"], [9, "f12"]]
    r, data = _edit(tmp_path, level, script, 11)
    assert r.returncode == 0, r.stdout + r.stderr
    flat, view3d, back = (_rgb(p) for p in data["screenshots"])
    map_w = data["size"][0] - 380
    m0, m1, m2 = flat[:map_w], view3d[:map_w], back[:map_w]
    assert np.array_equal(m0, m2)                           # F4 again: the same map
    assert np.abs(m1 - m0).mean() > 20                      # a different picture ...
    assert m1.std() > 10 and m1[:, :-30].mean() > 15        # ... of a lit level, not black


@pytest.mark.slow
def test_new_starts_a_valid_level_that_saves_to_the_new_file(tmp_path):
    path = tmp_path / "my_level.toml"
    script = [{"frame": 1, "mouse": "down", "at": [5.0, 3.0]}, {"frame": 2, "mouse": "up", "at": [6.0, 5.0]},
              [3, "ctrl+s"]]
    (tmp_path / "script.json").write_text(json.dumps(script))
    _need_xvfb()
    r = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1400x900x24"] + UMBRA
                       + ["edit", "--new", str(path), "--script", str(tmp_path / "script.json"),
                          "--frames", "5", "--size", "900x600"],
                       capture_output=True, text=True, cwd=ROOT, timeout=300,
                       env={k: v for k, v in os.environ.items() if k != "SDL_VIDEODRIVER"})
    assert r.returncode == 0, r.stdout + r.stderr
    level = load_level(path)
    assert level.name == "My level" and [b.name for b in level.boxes] == ["box-1"]
    assert level.boxes[0].min.tolist() == [5.0, 0.0, 3.0] and level.boxes[0].max.tolist() == [6.0, 1.2, 5.0]

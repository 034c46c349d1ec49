"""The whole game under Xvfb: menu -> first level (escaped by a replay) -> results ->
next level (caught by the rush's replay) -> results -> retry -> back to the menu -> Levels -> quit,
with a screenshot of each screen, the saved progress read back, and the sound silent
but running (SDL_AUDIODRIVER=dummy)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pygame
import pytest

ROOT = Path(__file__).resolve().parent.parent
UMBRA = [sys.executable, "-c", "import sys; from umbra.cli import main; sys.exit(main(sys.argv[1:]))"]


def _press(frame, key):
    return [[frame, key, "down"], [frame + 1, key, "up"]]


FLOW = {"screens": [
    _press(2, "f12") + _press(5, "return"),                 # menu: Continue (the tutorial)
    [],                                                     # tutorial: the replay escapes
    _press(2, "f12") + _press(5, "return"),                 # results: next level
    [],                                                     # granary: the replay is caught
    _press(2, "f12") + _press(5, "r"),                      # results: retry
    _press(10, "escape") + _press(13, "escape"),            # granary again: pause, leave
    _press(2, "down") + _press(4, "return") + _press(8, "f12")   # menu: Levels
    + _press(10, "escape") + _press(12, "escape"),          # back, quit
]}


def need_xvfb():
    import shutil

    if shutil.which("xvfb-run") is None:
        if os.environ.get("UMBRA_REQUIRE_GL") == "1":
            pytest.fail("UMBRA_REQUIRE_GL=1 but xvfb-run is not installed")
        pytest.skip("xvfb-run not installed")


def _image(path):
    surf = pygame.image.load(str(path))
    return np.transpose(pygame.surfarray.array3d(surf), (1, 0, 2)).astype(int)


def test_whole_game_flow_under_xvfb(tmp_path):
    need_xvfb()
    from umbra.game.sim import run_episode, save_inputs

    win = run_episode(ROOT / "levels/tutorial.toml", "planner", seed=0, record_inputs=True)
    lose = run_episode(ROOT / "levels/granary.toml", "rush", seed=0, record_inputs=True)
    assert win.status == "escaped" and lose.status == "caught"
    save_inputs(tmp_path / "win.npy", win.inputs)
    save_inputs(tmp_path / "lose.npy", lose.inputs)
    (tmp_path / "flow.json").write_text(json.dumps(FLOW))
    env = {k: v for k, v in os.environ.items() if k != "SDL_VIDEODRIVER"}   # a real window
    env.update(UMBRA_DATA_DIR=str(tmp_path / "data"), SDL_AUDIODRIVER="dummy",
               UMBRA_STEP="reference", PYTHONPATH=str(ROOT))
    r = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1280x720x24"] + UMBRA + [
        "play", "--script", "flow.json", "--replay", "win.npy", "--replay", "lose.npy",
        "--quality", "low", "--size", "480x270", "--screenshot-dir", "shots", "--log", "game.json"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    log = json.loads((tmp_path / "game.json").read_text())
    assert log["screens"] == ["menu", "level:tutorial", "results", "level:granary", "results",
                              "level:granary", "menu"]
    assert log["sound"] is True and log["saved"] is True and log["warnings"] == []
    # Not muted: the mixer played the tutorial's exit chime and the granary's alarm.
    assert log["muted"] is False and log["sounds_played"]["exit"] == 1
    assert log["sounds_played"]["alarm"] >= 1
    runs = log["runs"]
    # The window's worlds are the headless episodes' (same rows, same seed).
    assert runs[0]["final"]["status"] == "escaped" and runs[0]["final"]["frame"] == win.steps
    assert runs[0]["result"]["time"] == pytest.approx(win.time) and runs[0]["result"]["beaten"]
    assert runs[0]["result"]["times_seen"] == win.times_seen
    assert runs[1]["final"]["status"] == "caught" and runs[1]["final"]["frame"] == lose.steps
    assert runs[1]["result"]["caught_by"].startswith(lose.caught_by[0] + " saw you from ")
    assert runs[1]["result"]["times_seen"] == lose.times_seen
    assert runs[2]["status"] == "playing"      # the retry, left from the pause menu
    saved = json.loads((tmp_path / "data" / "progress.json").read_text())
    assert saved["levels"]["tutorial"] == {"attempts": 1, "escapes": 1, "best_time": round(win.time, 4)}
    assert saved["levels"]["granary"] == {"attempts": 1, "escapes": 0, "best_time": None}
    shots = sorted((tmp_path / "shots").iterdir())
    names = [p.name for p in shots]
    assert names == ["umbra-menu-001.png", "umbra-menu-004.png", "umbra-results-002.png",
                     "umbra-results-003.png"]
    menu, levels, escaped, caught = (_image(p) for p in shots)
    assert menu.shape == (270, 480, 3)
    # The menu's selected line (Continue) has the lit plate; the levels page shows the
    # second campaign level unlocked now, so the two menus differ.
    assert not np.array_equal(menu, levels)
    # Results: ESCAPED is drawn in green, CAUGHT in red, in the panel's top half.
    top = slice(40, 135)
    green = (escaped[top, :, 1] > 180) & (escaped[top, :, 0] < 160)
    red = (caught[top, :, 0] > 200) & (caught[top, :, 1] < 110)
    assert green.sum() > 200 and red.sum() > 200
    assert ((escaped[top, :, 0] > 200) & (escaped[top, :, 1] < 110)).sum() < 20

"""``umbra play`` in a real window under Xvfb, driven by scripted key events."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from game.play import (inputs_from_keys, light_meter_fraction, parse_script, project,
                       unblocked_eye)

ROOT = Path(__file__).resolve().parent.parent
UMBRA = [sys.executable, "-c", "import sys; from umbra.cli import main; sys.exit(main(sys.argv[1:]))"]

# A corridor: the player starts in the dark and walks north (W: the camera starts
# looking from the start toward the exit, due north) into a lamp's pool of light; a
# guard far away looks at the floor.
BEAM_LEVEL = """
[level]
name = "Beam test"
ambient = 0.05
[world]
min = [0.0, 0.0]
max = [8.0, 14.0]
[player]
start = [4.0, 1.5]
[exit]
min = [3.4, 12.5]
max = [4.6, 13.8]
[[box]]
name = "crate"
min = [0.5, 0.0, 4.0]
max = [2.0, 1.2, 5.5]
color = [0.55, 0.38, 0.2]
[[lamp]]
name = "lamp"
position = [4.0, 3.0, 7.0]
direction = [0.0, -1.0, 0.0]
outer_angle = 35.0
inner_angle = 25.0
range = 6.0
intensity = 12.0
[[guard]]
name = "far"
patrol = [[7.0, 13.0], [7.4, 13.0]]
speed = 0.05
[guard.light]
pitch = 60.0
[tuning]
alert_at = 100.0
"""


def test_script_parsing_and_keys():
    ev = parse_script([[3, "W", "down"], {"frame": 1, "key": "shift", "down": True}, [9, "w", "up"]])
    assert [(e.frame, e.key, e.down) for e in ev] == [(1, "left shift", True), (3, "w", True),
                                                      (9, "w", False)]
    with pytest.raises(ValueError):
        parse_script([[1, "w", "sideways"]])
    with pytest.raises(ValueError):
        parse_script({"nope": 1})
    # W walks along the camera's yaw, D to its right (right-handed, y up).
    inp = inputs_from_keys({"w"}, np.pi / 2)
    assert (inp.move_x, inp.move_z) == pytest.approx((0.0, 1.0))
    inp = inputs_from_keys({"d", "left shift"}, np.pi / 2)
    assert (inp.move_x, inp.move_z) == pytest.approx((-1.0, 0.0)) and inp.sprint
    inp = inputs_from_keys({"w", "d", "c"}, 0.0)
    assert np.hypot(inp.move_x, inp.move_z) == pytest.approx(1.0) and inp.sneak


def test_camera_pulls_in_behind_walls():
    from engine.occlusion import Occluders

    # A tall wall between the player and the wanted eye: raising is not enough, pull in.
    occ = Occluders(np.array([[-5.0, 0.0, -1.0]]), np.array([[5.0, 30.0, -0.8]]))
    target = np.array([0.0, 0.9, 0.0])
    eye = unblocked_eye(occ, target, np.array([0.0, 5.0, -5.5]))
    assert occ.segment_visible(target[None], eye[None])[0] == 1.0
    assert eye[2] > -0.8
    # A low wall: the camera rises over it instead.
    occ = Occluders(np.array([[-5.0, 0.0, -2.5]]), np.array([[5.0, 3.0, -2.3]]))
    eye = unblocked_eye(occ, target, np.array([0.0, 5.0, -5.5]))
    assert eye[2] == -5.5 and eye[1] > 5.0
    assert occ.segment_visible(target[None], eye[None])[0] == 1.0


def test_project_centre():
    from engine.frame import Camera

    cam = Camera(eye=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0))
    px, front = project(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 10.0]]), cam, (200, 100))
    assert px[0] == pytest.approx((100.0, 50.0)) and front.tolist() == [True, False]


def test_reload_keeps_old_level_on_error(tmp_path):
    from game.play import reload_level

    p = tmp_path / "beam.toml"
    p.write_text(BEAM_LEVEL)
    arena, world, err = reload_level(p)
    assert err is None and world.level.name == "Beam test"
    p.write_text(BEAM_LEVEL.replace("speed = 0.05", "speed = -1"))
    arena2, world2, err = reload_level(p)
    assert arena2 is None and world2 is None
    assert "reload failed" in err and "guard[0].speed" in err


def test_no_display_is_one_line(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    r = subprocess.run(UMBRA + ["play"], capture_output=True, text=True, env=env, cwd=ROOT)
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert "umbra render" in lines[0] and "umbra sim" in lines[0]


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="xvfb-run not installed")
def test_play_under_xvfb(tmp_path):
    level = tmp_path / "beam.toml"
    level.write_text(BEAM_LEVEL)
    # Walk north for 4.5 s (from z = 1.5 to the lamp pool around z = 7 and beyond at
    # 2.5 m/s it reaches the pool's centre at ~2.2 s), then stop; screenshot in the pool.
    script = [[2, "w", "down"], [140, "w", "up"], [150, "f12", "down"], [151, "f12", "up"]]
    (tmp_path / "keys.json").write_text(json.dumps(script))
    log = tmp_path / "log.json"
    shots = tmp_path / "shots"
    r = subprocess.run(
        ["xvfb-run", "-a", "-s", "-screen 0 1280x720x24"] + UMBRA
        + ["play", str(level), "--quality", "low", "--size", "320x180", "--script",
           str(tmp_path / "keys.json"), "--frames", "200", "--log", str(log),
           "--screenshot-dir", str(shots)],
        capture_output=True, text=True, cwd=ROOT, timeout=500,
        # A dummy SDL video driver inherited from the caller would forbid the GL window.
        env={k: v for k, v in os.environ.items() if k != "SDL_VIDEODRIVER"})
    assert r.returncode == 0, r.stdout + r.stderr
    data = json.loads(log.read_text())
    frames = data["frames"]
    assert len(frames) == 200
    start = np.array(frames[0]["player"])
    end = np.array(frames[-1]["player"])
    assert end[1] - start[1] > 4.0          # moved north
    meters = np.array([f["meter"] for f in frames])
    exposures = np.array([f["exposure"] for f in frames])
    assert meters[:3].max() < 0.3           # starts in the dark
    assert meters.max() > 0.6               # the HUD meter rose in the pool of light
    assert exposures.max() > 0.5
    # The HUD meter is the game's own exposure, mapped.
    from game.tuning import Tuning

    assert meters[-1] == pytest.approx(light_meter_fraction(exposures[-1], Tuning()), abs=1e-5)
    assert len(data["screenshots"]) == 1
    png = Path(data["screenshots"][0])
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

"""``umbra play`` in a real window under Xvfb, driven by scripted key events."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from umbra.game.view.camera import project, unblocked_eye
from umbra.game.view.hud import light_meter_fraction, meter_bar_rect, meter_lit_width
from umbra.game.view.keys import inputs_from_keys, parse_script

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
    assert parse_script({"events": [{"frame": 0, "key": "esc", "down": "up"}]})[0].down is False


@pytest.mark.parametrize("event", [
    [1.7, "w", "down"], [True, "w", "down"], [False, "w", "up"], ["3", "w", "down"],
    [-1, "w", "down"], [2, "w", 1], [2, "", "down"], "w1d", {"frame": 2.5, "key": "w"},
])
def test_script_rejects_malformed_events(event):
    with pytest.raises(ValueError, match="script event 1:"):
        parse_script([[0, "w", "down"], event])


def test_script_unknown_key_names_it_and_suggests():
    with pytest.raises(ValueError) as info:
        parse_script([[0, "w", "down"], [5, "shfit", "down"]])
    msg = str(info.value)
    assert "script event 1" in msg and "'shfit'" in msg and "did you mean 'shift'?" in msg
    assert "valid keys:" in msg and "f12" in msg and "left shift" in msg and "\n" not in msg
    with pytest.raises(ValueError, match="unknown key 'y'"):
        parse_script([[0, "y", "down"]])
    # W walks along the camera's yaw, D to its right (right-handed, y up).
    inp = inputs_from_keys({"w"}, np.pi / 2)
    assert (inp.move_x, inp.move_z) == pytest.approx((0.0, 1.0))
    inp = inputs_from_keys({"d", "left shift"}, np.pi / 2)
    assert (inp.move_x, inp.move_z) == pytest.approx((-1.0, 0.0)) and inp.sprint
    inp = inputs_from_keys({"w", "d", "c"}, 0.0)
    assert np.hypot(inp.move_x, inp.move_z) == pytest.approx(1.0) and inp.sneak


def test_camera_pulls_in_behind_walls():
    from umbra.engine.occlusion import Occluders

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
    from umbra.engine.frame import Camera

    cam = Camera(eye=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0))
    px, front = project(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 10.0]]), cam, (200, 100))
    assert px[0] == pytest.approx((100.0, 50.0)) and front.tolist() == [True, False]


def test_reload_keeps_old_level_on_error(tmp_path):
    from umbra.game.view.reload import reload_level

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
    assert "umbra render" in lines[0]
    # `umbra sim` is named only where it is built.
    has_sim = importlib.util.find_spec("umbra.commands.sim") is not None
    assert ("umbra sim" in lines[0]) == has_sim


def test_no_display_hint_names_only_existing_commands(monkeypatch):
    import umbra.cli
    from umbra.commands.play import headless_hint

    monkeypatch.setattr(umbra.cli, "COMMAND_MODULES", ("play", "level", "render"))
    assert "umbra render" in headless_hint() and "umbra sim" not in headless_hint()
    real = importlib.util.find_spec
    monkeypatch.setattr(umbra.cli, "COMMAND_MODULES", ("play", "level", "render", "sim"))
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "umbra.commands.sim" else real(name, *a))
    assert "umbra sim" not in headless_hint()


@pytest.mark.parametrize("args, words", [
    (["--screenshot-dir", "/proc/nope"], ["--screenshot-dir", "/proc/nope"]),
    (["--log", "/proc/log.json"], ["--log", "/proc/log.json"]),
    (["--log", "DIR"], ["--log", "folder"]),
    (["--screenshot-dir", "FILE"], ["--screenshot-dir", "not a folder"]),
])
def test_unwritable_outputs_fail_before_the_window(tmp_path, monkeypatch, capsys, args, words):
    from umbra.cli import main

    # No display: were the outputs not checked first, this would end in "no display".
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    (tmp_path / "file").write_text("x")
    args = [{"DIR": str(tmp_path), "FILE": str(tmp_path / "file")}.get(a, a) for a in args]
    assert main(["play", "tutorial", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("umbra play:") and "\n" not in err and "no display" not in err
    for w in words:
        assert w in err


@pytest.mark.parametrize("seed, words", [
    ("-1", ["--seed must be in 0 .. 9223372036854775807", "got -1"]),
    (str(2**63), ["--seed must be in 0 .. 9223372036854775807", f"got {2**63}"]),
])
def test_bad_seed_fails_before_the_window(monkeypatch, capsys, seed, words):
    """--seed=-1 used to open the window and then die in np.random (a traceback)."""
    from umbra.cli import main

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["play", "tutorial", f"--seed={seed}"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("umbra play:") and "\n" not in err and "no display" not in err, err
    for w in words:
        assert w in err, err


def test_log_check_leaves_no_file_and_keeps_an_old_one(tmp_path):
    from umbra.commands.play import check_outputs

    check_outputs(tmp_path / "shots" / "deep", tmp_path / "logs" / "new.json")
    assert (tmp_path / "shots" / "deep").is_dir() and (tmp_path / "logs").is_dir()
    assert not (tmp_path / "logs" / "new.json").exists()
    old = tmp_path / "old.json"
    old.write_text("{}")
    check_outputs(tmp_path, old)
    assert old.read_text() == "{}"


def _open_window_with(monkeypatch, tmp_path, set_mode=None, from_window=None):
    """Run umbra.game.view.session.run with a pretend display and a patched window / context call."""
    import pygame

    import umbra.engine.gl.context
    from umbra.game.view import session as play

    monkeypatch.setattr(play, "has_display", lambda: True)
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")   # no OpenGL windows there
    if set_mode is not None:
        monkeypatch.setattr(pygame.display, "set_mode", set_mode)
    if from_window is not None:
        monkeypatch.setattr(umbra.engine.gl.context, "from_window", from_window)
    level = tmp_path / "beam.toml"
    level.write_text(BEAM_LEVEL)
    try:
        return play.run(play.PlayOptions(level_path=level, frames=1, screenshot_dir=tmp_path))
    finally:
        pygame.quit()


def test_window_failure_is_no_display_naming_gl_4_1(tmp_path, monkeypatch):
    import moderngl

    import umbra.game.view.window as window
    from umbra.game.view.session import NoDisplay, OldOpenGL

    with pytest.raises(NoDisplay, match="OpenGL 4.1 core"):
        _open_window_with(monkeypatch, tmp_path)     # the dummy driver has no OpenGL

    def too_old():
        raise moderngl.Error("OpenGL 4.1 required, got 3.3")

    # What the machine has is asked for and named, with what the game needs.
    monkeypatch.setattr(window, "_found_version", lambda: (330, "Mesa Intel(R) HD Graphics 3000"))
    with pytest.raises(OldOpenGL) as err:
        _open_window_with(monkeypatch, tmp_path, set_mode=lambda *a, **k: None,
                          from_window=too_old)
    assert str(err.value) == "OpenGL 3.3 found (Mesa Intel(R) HD Graphics 3000), OpenGL 4.1 core needed"


def test_programming_error_in_window_setup_is_not_no_display(tmp_path, monkeypatch):
    def broken():
        raise TypeError("a bug, not a missing display")

    with pytest.raises(TypeError, match="a bug"):
        _open_window_with(monkeypatch, tmp_path, set_mode=lambda *a, **k: None, from_window=broken)


@pytest.mark.slow
def test_preparing_the_next_frame_before_the_flip_changes_nothing_the_log_records(tmp_path):
    # UMBRA_PLAY_OFF=overlap: the next frame's events, steps and camera before this frame's
    # flip (the default) or at its start; the same keys on the same frames either way
    _need_xvfb()
    level = tmp_path / "beam.toml"
    level.write_text(BEAM_LEVEL)
    (tmp_path / "keys.json").write_text(json.dumps([[2, "w", "down"], [30, "d", "down"],
                                                    [45, "w", "up"], [50, "d", "up"]]))
    logs = {}
    for overlap in ("1", "0"):     # (1: on, 0: off)
        log = tmp_path / f"log{overlap}.json"
        env = {k: v for k, v in os.environ.items() if k != "SDL_VIDEODRIVER"}
        r = subprocess.run(
            ["xvfb-run", "-a", "-s", "-screen 0 1280x720x24"] + UMBRA
            + ["play", str(level), "--quality", "low", "--size", "320x180", "--script",
               str(tmp_path / "keys.json"), "--frames", "60", "--log", str(log)],
            capture_output=True, text=True, cwd=ROOT, timeout=300,
            env={**env, "UMBRA_PLAY_OFF": "" if overlap == "1" else "overlap"})
        assert r.returncode == 0, r.stdout + r.stderr
        data = json.loads(log.read_text())
        logs[overlap] = ([{k: f[k] for k in ("frame", "step", "player", "meter", "yaw")}
                          for f in data["frames"]], data["final"])
        assert ("flush" in data["frames"][30]["parts_ms"]["wall"]) == (overlap == "1")
    assert logs["1"] == logs["0"]
    assert len(logs["1"][0]) == 60 and logs["1"][1]["frame"] == 60


@pytest.mark.slow
def test_play_under_xvfb(tmp_path):
    _need_xvfb()
    level = tmp_path / "beam.toml"
    level.write_text(BEAM_LEVEL)
    # Screenshot in the dark at the start; walk north for 4.5 s (from z = 1.5 to the
    # lamp pool around z = 7 and beyond at 2.5 m/s it reaches the pool's centre at
    # ~2.2 s), then stop; screenshot in the pool.
    early, lit = 1, 150
    script = [[early, "f12", "down"], [early + 1, "f12", "up"], [2, "w", "down"], [140, "w", "up"],
              [lit, "f12", "down"], [lit + 1, "f12", "up"]]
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
    # each frame's parts (wall ms, umbra.game.view.frame_parts) lie inside its frame time
    parts = frames[50]["parts_ms"]["wall"]
    assert {"events", "step", "render", "window pass", "hud paint", "flip"} <= set(parts)
    assert 0.0 < sum(v for k, v in parts.items() if k != "adaptive") <= frames[50]["frame_ms"] + 0.01
    start = np.array(frames[0]["player"])
    end = np.array(frames[-1]["player"])
    assert end[1] - start[1] > 4.0          # moved north
    meters = np.array([f["meter"] for f in frames])
    exposures = np.array([f["exposure"] for f in frames])
    assert meters[:3].max() < 0.3           # starts in the dark
    assert meters.max() > 0.6               # the HUD meter rose in the pool of light
    assert exposures.max() > 0.5
    # The HUD meter is the game's own exposure, mapped.
    from umbra.game.level import Tuning

    assert meters[-1] == pytest.approx(light_meter_fraction(exposures[-1], Tuning()), abs=1e-5)
    assert len(data["screenshots"]) == 2
    for shot in data["screenshots"]:
        assert Path(shot).is_file() and Path(shot).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # The drawn HUD: the meter bar's filled part is as long as the logged meter says,
    # and it grew from the dark screenshot to the one in the beam.
    early_px = drawn_meter_width(data["screenshots"][0], data["size"])
    lit_px = drawn_meter_width(data["screenshots"][1], data["size"])
    assert early_px == pytest.approx(meter_lit_width(frames[early]["meter"]), abs=3)
    assert lit_px == pytest.approx(meter_lit_width(frames[lit]["meter"]), abs=3)
    assert frames[lit]["meter"] > 0.6 and lit_px > early_px + 0.3 * meter_bar_rect(data["size"])[2]


def drawn_meter_width(png, size) -> int:
    """Filled pixels of the HUD light meter bar in a screenshot: the run of fill-coloured
    pixels from the bar's left end along its middle row. The fill is warm (red above
    blue by 20 + 135 * meter, at alpha 240/255); the empty bar is neutral grey (40 at
    alpha 220/255 over a dark scene: about 39, red ~ blue)."""
    import pygame

    rgb = pygame.surfarray.array3d(pygame.image.load(str(png))).astype(int)   # (W, H, 3)
    assert rgb.shape[:2] == tuple(size)
    x, y, w, h = meter_bar_rect(size)
    row = rgb[x:x + w, y + h // 2]
    filled = (row[:, 0] - row[:, 2] > 15) & (row[:, 0] > 50)
    return int(w if filled.all() else np.argmin(filled))


# -- exact replays (umbra sim --save-inputs -> umbra play --replay) --------------------
TUTORIAL = ROOT / "levels" / "tutorial.toml"


def _need_xvfb():
    if shutil.which("xvfb-run") is None:
        if os.environ.get("UMBRA_REQUIRE_GL") == "1":
            pytest.fail("UMBRA_REQUIRE_GL=1 but xvfb-run is not installed")
        pytest.skip("xvfb-run not installed")


def _play_replay(tmp_path, rows, name, extra=()):
    from umbra.game.sim import save_inputs

    npy = save_inputs(tmp_path / f"{name}.npy", rows)
    log = tmp_path / f"{name}.json"
    r = subprocess.run(
        ["xvfb-run", "-a", "-s", "-screen 0 1280x720x24"] + UMBRA
        + ["play", "tutorial", "--replay", str(npy), "--quality", "low", "--size", "320x180",
           "--exit-on-end", "--screenshot-at-end", "--screenshot-dir", str(tmp_path / name),
           "--log", str(log), *extra],
        capture_output=True, text=True, cwd=ROOT, timeout=120,
        env={k: v for k, v in os.environ.items() if k != "SDL_VIDEODRIVER"})
    assert r.returncode == 0, r.stdout + r.stderr
    return json.loads(log.read_text())


@pytest.mark.slow
@pytest.mark.parametrize("kind, status", [("escape", "escaped"), ("capture", "caught")])
def test_replay_in_the_window_is_the_headless_episode(tmp_path, kind, status):
    """The planner's inputs, replayed in a real window, end exactly like headless."""
    _need_xvfb()
    from umbra.game.agents import plan_capture, plan_escape
    from umbra.game.sim import load_arena, replay_inputs

    arena = load_arena(TUTORIAL)
    plan = (plan_escape if kind == "escape" else plan_capture)(arena, seed=0)
    assert plan.status == status
    ref = replay_inputs(arena, plan.inputs, seed=0)
    assert ref.frame == plan.world.frame and np.array_equal(ref.player_pos, plan.world.player_pos)
    data = _play_replay(tmp_path, plan.inputs, kind)
    final = data["final"]
    assert data["status"] == final["status"] == status
    assert final["frame"] == ref.frame == plan.steps
    assert final["time"] == ref.time
    assert final["player"] == [float(v) for v in ref.player_pos]          # bit-identical
    assert final["guards"] == [[float(v) for v in p] for p in ref.guard_pos]
    assert data["replay"] == {"rows": plan.steps, "played": plan.steps, "steps_per_frame": 4}
    # 4 steps per frame, then END_HOLD_FRAMES more frames showing the message.
    from umbra.game.view.session import END_HOLD_FRAMES

    frames = data["frames"]
    assert len(frames) == -(-plan.steps // 4) + END_HOLD_FRAMES
    assert [f["step"] for f in frames[:3]] == [4, 8, 12]
    assert frames[-1]["status"] == status
    assert len(data["screenshots"]) == 1 and Path(data["screenshots"][0]).is_file()


@pytest.mark.parametrize("content, words", [
    ("shape", "expected shape (T, 5)"), ("nan", "must be finite"),
    ("text", "not a .npy array"), ("missing", "no such file"), ("object", "not a .npy array"),
])
def test_replay_file_is_checked_in_one_line(tmp_path, monkeypatch, capsys, content, words):
    from umbra.cli import main

    monkeypatch.delenv("DISPLAY", raising=False)   # checked before any window would open
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    p = tmp_path / "in.npy"
    if content == "shape":
        np.save(p, np.zeros((10, 3)))
    elif content == "nan":
        a = np.zeros((10, 4))
        a[3, 1] = np.nan
        np.save(p, a)
    elif content == "text":
        p.write_text("not numpy")
    elif content == "object":
        np.save(p, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    assert main(["play", "tutorial", "--replay", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("umbra play: --replay") and "\n" not in err and words in err


def test_steps_per_frame_needs_replay(capsys):
    from umbra.cli import main

    assert main(["play", "tutorial", "--steps-per-frame", "3"]) == 2
    assert "only applies with --replay" in capsys.readouterr().err


@pytest.mark.parametrize("level", ["tutorial", "warehouse", "courtyard", "stress"])
def test_start_camera_looks_into_the_level(level):
    """The first frame's view points from inside the walls toward the exit, tilted down
    enough that its top edge meets the far wall or the floor (no view out over the edge
    that the old clamp gave at a corner start)."""
    from umbra.game.level import load_level
    from umbra.game.view.camera import follow_camera, start_yaw
    from umbra.game.world import Arena

    arena = Arena.from_level(load_level(ROOT / "levels" / f"{level}.toml"))
    lv = arena.level
    yaw = start_yaw(lv)
    cam, _ = follow_camera(arena.occluders, np.asarray(lv.player_start, float), yaw,
                           bounds=(lv.world_min, lv.world_max))
    eye, target = np.array(cam.eye), np.array(cam.target)
    assert np.all(eye[[0, 2]] >= np.asarray(lv.world_min)) and np.all(eye[[0, 2]] <= np.asarray(lv.world_max))
    look = (target - eye)[[0, 2]]
    cosang = look @ np.array([np.cos(yaw), np.sin(yaw)]) / np.hypot(*look)
    assert cosang > np.cos(np.radians(20))        # toward the exit, not sideways
    # The tilt: the ray through the top edge's centre (fov_y / 2 above the view axis)
    # meets the floor inside the world, or a wall (a box) before it leaves the world.
    f = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(f, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, f)
    half = np.radians(cam.fov_y) / 2
    top = np.cos(half) * f + np.sin(half) * up
    lo, hi = np.asarray(lv.world_min, float), np.asarray(lv.world_max, float)
    with np.errstate(divide="ignore"):
        t_edge = np.min(np.where(top[[0, 2]] > 0, (hi - eye[[0, 2]]) / top[[0, 2]],
                                 np.where(top[[0, 2]] < 0, (lo - eye[[0, 2]]) / top[[0, 2]], np.inf)))
    t_floor = -eye[1] / top[1] if top[1] < 0 else np.inf
    meets_floor = t_floor <= t_edge
    meets_wall = not arena.occluders.segment_visible([eye], [eye + t_edge * top])[0]
    assert meets_floor or meets_wall, (level, eye, top, t_floor, t_edge)


LOADING_SCRIPT = r"""
import json, sys, threading, time
import numpy as np
from umbra.game.view import loading
from umbra.game.view.hud import HudLayer
from umbra.game.view.window import open_window

w = open_window((320, 180), "loading test")
hud = HudLayer(w.ctx, w.size)
frames, drawn = [], threading.Event()
flip = w.flip

def read_then_flip():
    data = w.ctx.screen.read(viewport=(0, 0, 320, 180), components=3, alignment=1)
    frames.append((job.done, np.frombuffer(data, np.uint8).reshape(180, 320, 3)[::-1]))
    drawn.set()
    flip()

w.flip = read_then_flip

def warm(progress):                       # stands in for the kernels' compile
    progress(2, 4, "perceive")
    drawn.wait(20)
    time.sleep(0.3)                       # a few more frames at 2 of 4
    progress(4, 4, "ready")
    return 1.5

t0 = time.perf_counter()
job = loading.WarmUp(warm)
ok = loading.warm_up_on_screen(w, hud, "Umbra - test", job)
np.save(sys.argv[1], [f for done, f in frames if done == 2][-1])

def closing(progress):                    # the window is closed while it compiles
    import pygame
    progress(0, 4, "move")
    pygame.event.post(pygame.event.Event(pygame.QUIT))
    time.sleep(30)
    return 0.0

t1 = time.perf_counter()
closed = loading.warm_up_on_screen(w, hud, "Umbra - test", loading.WarmUp(closing))
print(json.dumps({"ok": ok, "seconds": job.seconds, "frames": len(frames),
                  "closed": closed, "close_s": time.perf_counter() - t1,
                  "line": job.line()}))
"""


def test_the_loading_screen_shows_the_stage_and_its_progress_and_answers_close(tmp_path):
    # The kernels warm up in a thread while the window draws the loading line and a
    # bar of the stages done; closing the window then returns at once.
    _need_xvfb()
    from umbra.game.view.loading import BAR_COLOR, TEXT_COLOR

    out = tmp_path / "frame.npy"
    r = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 640x480x24", sys.executable, "-c",
                        LOADING_SCRIPT, str(out)], capture_output=True, text=True, cwd=ROOT,
                       timeout=120, env={k: v for k, v in os.environ.items()
                                         if k != "SDL_VIDEODRIVER"})
    assert r.returncode == 0, r.stdout + r.stderr
    got = json.loads(r.stdout.strip().splitlines()[-1])
    assert got["ok"] is True and got["seconds"] == 1.5 and got["frames"] >= 2
    assert got["closed"] is False and got["close_s"] < 5.0
    assert got["line"] == "preparing rules: ready (4 of 4)"
    img = np.load(out).astype(int)
    # A frame drawn at 2 of 4 done: the bar (280 px wide at 320 px) half full.
    bar = (np.abs(img - BAR_COLOR).sum(axis=2) < 30)
    rows = np.nonzero(bar.any(axis=1))[0]
    assert len(rows) == 8
    assert abs(bar[rows[0]].sum() - 140) <= 2
    text = (np.abs(img - TEXT_COLOR).sum(axis=2) < 60)
    assert text[: rows[0] - 3].sum() > 100       # the stage line above the bar


def test_an_aware_guard_behind_a_wall_does_not_pull_the_camera_into_it():
    """Decoy, 13 s into the planner's run: the door guard walks to relight a lamp in the
    next room (aware, so the camera leans toward it); the look point halfway there lay
    inside the wall, the eye was pulled in after it and the frame was all wall. The look
    point now stops where the player sees it: the player stays in the picture."""
    from umbra.game.level import load_level
    from umbra.game.view.camera import camera_occluders, follow_camera, look_target, start_yaw
    from umbra.game.world import Arena

    arena = Arena.from_level(load_level(ROOT / "levels" / "decoy.toml"))
    lv, occ = arena.level, camera_occluders(arena)
    player, guard = np.array([4.86, 10.36]), np.array([15.4, 3.3])
    cam, _ = follow_camera(occ, player, start_yaw(lv), bounds=(lv.world_min, lv.world_max),
                           ahead=np.zeros(2), focus=guard)
    eye, head = np.array(cam.eye), look_target(player)
    assert occ.segment_visible(head[None], eye[None])[0] > 0
    assert eye[1] > 3.0                                  # above the walls, not inside one
    px, front = project(head[None], cam, (960, 540))
    assert front[0] and 0 < px[0, 0] < 960 and 0 < px[0, 1] < 540

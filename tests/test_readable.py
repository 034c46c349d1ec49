"""A readable game: the exit is drawn, the HUD's light number and bar are one 0-1 value,
guards show their facing and (toggle) what they can see, the camera frames ahead."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from test_game_support import guard_toml, toml_level

from umbra.engine.cone import exposure
from umbra.game.level import load_level
from umbra.game.level.tuning import Tuning
from umbra.game.view.camera import camera_focus, follow_camera, look_point, project, start_yaw
from umbra.game.view.hud import (PLATE, awareness_rect, light_meter_fraction, offscreen_pointer,
                           place_label, sight_outline)
from umbra.game.view.scene import FLOOR_MARGIN, build_frame, default_camera, exit_beacon, exit_marker
from umbra.game.world import Arena, new_world

ROOT = Path(__file__).resolve().parent.parent
LEVELS = ["tutorial", "warehouse", "courtyard", "stress"]
SIZE = (960, 540)


@pytest.fixture(scope="module", params=LEVELS)
def level(request):
    return load_level(ROOT / "levels" / f"{request.param}.toml")


def test_exit_is_drawn_as_a_marker_and_a_light_column(level):
    frame = build_frame(level, default_camera(level), 0.0)
    emin, emax = exit_marker(level)
    n = len(level.boxes)
    np.testing.assert_array_equal(frame.box_min[n], emin[0])
    np.testing.assert_array_equal(frame.box_max[n], emax[0])
    assert np.all(emin[0, [0, 2]] >= level.exit_min) and np.all(emax[0, [0, 2]] <= level.exit_max)
    beacon = frame.spotlights[-1]
    assert beacon == exit_beacon(level)
    c = (level.exit_min + level.exit_max) / 2
    assert exposure(beacon, [[c[0], 3.0, c[1]]])[0] > 0.1       # a column of light above it
    # No sample point of a player outside the exit (heights 0..1.7 m) is in the column,
    # so detection, which does not count it, agrees with the picture.
    xs = np.linspace(level.exit_min[0] - 3, level.exit_max[0] + 3, 61)
    zs = np.linspace(level.exit_min[1] - 3, level.exit_max[1] + 3, 61)
    X, Z, Y = np.meshgrid(xs, zs, np.linspace(0.0, 1.7, 7))
    pts = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    outside = ~(np.all(pts[:, [0, 2]] >= level.exit_min, axis=1)
                & np.all(pts[:, [0, 2]] <= level.exit_max, axis=1))
    assert np.all(exposure(beacon, pts[outside]) == 0.0)


def test_floor_runs_past_the_walls(level):
    frame = build_frame(level, default_camera(level), 0.0)
    np.testing.assert_allclose(frame.floor_min, level.world_min - FLOOR_MARGIN)
    np.testing.assert_allclose(frame.floor_max, level.world_max + FLOOR_MARGIN)


def test_light_number_and_bar_are_one_0_1_scale():
    T = Tuning()
    e = np.array([0.0, T.see_threshold / 2, T.see_threshold, T.see_threshold + 0.5, 2.79, 3.71])
    f = np.array([light_meter_fraction(v, T) for v in e])
    assert np.all((f >= 0) & (f <= 1)) and np.all(np.diff(f) >= 0)
    assert f[2] == 0.5                     # the threshold is the tick at the bar's middle
    assert f[-1] == f[-2] == 1.0           # 2.79 and 3.71 both read a full 1.00


def test_start_camera_shows_15_to_20_m_and_no_void(level):
    arena = Arena.from_level(level)
    yaw = start_yaw(level)
    cam, _ = follow_camera(arena.occluders, np.asarray(level.player_start, float), yaw,
                           bounds=(level.world_min, level.world_max))
    # Floor points within 8 m ahead of the player, and 7 m to each side, are on screen
    # where the world is that big: about 15 m of floor across.
    f = np.array([np.cos(yaw), np.sin(yaw)])
    side = np.array([-f[1], f[0]])
    p = np.asarray(level.player_start, float)
    span = 0.5 * min(15.0, float(np.min(level.world_max - level.world_min)))
    pts = np.array([p + a * f + b * side for a in (0.0, 0.5 * span) for b in (-span, span)])
    px, front = project(np.column_stack([pts[:, 0], np.zeros(len(pts)), pts[:, 1]]), cam, SIZE)
    assert front.all()
    assert np.all((px[:, 0] >= 0) & (px[:, 0] <= SIZE[0]) & (px[:, 1] >= 0) & (px[:, 1] <= SIZE[1]))


def test_camera_leads_the_motion_and_keeps_an_aware_guard_in_frame(tmp_path):
    lv = toml_level(tmp_path, guard_toml([(16.0, 8.0), (16.0, 8.5)], speed=0.001),
                    world=(20.0, 10.0), start=(4.0, 2.0))
    w = new_world(lv)
    moving = SimpleNamespace(player_pos=np.array([4.0, 2.0]), player_vel=np.array([2.5, 0.0]),
                             guard_pos=w.guard_pos, guard_meter=np.zeros(1), guard_state=np.zeros(1, int))
    ahead, focus = camera_focus(moving)
    assert focus is None and ahead[0] == pytest.approx(2.0) and ahead[1] == 0.0
    aware = SimpleNamespace(**{**moving.__dict__, "player_vel": np.zeros(2), "guard_meter": np.array([0.2])})
    ahead, focus = camera_focus(aware)
    np.testing.assert_array_equal(focus, w.guard_pos[0])
    yaw = 0.0   # looking along +x, the guard far ahead and to the side
    plain, _ = follow_camera(w.arena.occluders, aware.player_pos, yaw, bounds=(lv.world_min, lv.world_max))
    framed, _ = follow_camera(w.arena.occluders, aware.player_pos, yaw, bounds=(lv.world_min, lv.world_max),
                              ahead=ahead, focus=focus)
    g3 = [[w.guard_pos[0, 0], 1.0, w.guard_pos[0, 1]]]
    p_plain, _ = project(g3, plain, SIZE)
    p_framed, front = project(g3, framed, SIZE)
    centre = np.array(SIZE) / 2
    assert front[0] and np.all((p_framed[0] >= 0) & (p_framed[0] <= SIZE))
    assert np.linalg.norm(p_framed[0] - centre) < np.linalg.norm(p_plain[0] - centre)
    np.testing.assert_allclose(look_point([0, 0], None, [100.0, 0.0]), [7.0, 0.0])   # capped


def test_offscreen_pointer():
    from umbra.engine.frame import Camera

    cam = Camera(eye=(0.0, 9.0, -7.0), target=(0.0, 0.9, 0.0), fov_y=60.0)
    assert offscreen_pointer([0.0, 0.5, 0.0], cam, SIZE) is None           # on screen
    x, y, ang = offscreen_pointer([40.0, 0.5, 0.0], cam, SIZE)              # far to one side
    assert (x <= 40.5 or x >= SIZE[0] - 40.5 or y <= 40.5 or y >= SIZE[1] - 40.5)
    back = offscreen_pointer([0.0, 0.5, -30.0], cam, SIZE)                  # behind the camera
    assert back is not None and back[1] > SIZE[1] / 2                       # points down/back


def test_the_exit_pointer_aims_at_the_zones_nearest_point():
    """A large zone whose centre is off screen but whose near part shows gets no pointer
    (it pointed at the centre, away from the part the player saw); off screen, the
    pointer aims at the zone's point nearest the player."""
    from umbra.engine.frame import Camera

    from umbra.game.view.hud import exit_pointer

    cam = Camera(eye=(0.0, 9.0, -7.0), target=(0.0, 0.9, 0.0), fov_y=60.0)
    player = (0.0, 0.0)
    assert offscreen_pointer([40.5, 0.5, 20.5], cam, SIZE) is not None     # the centre: off
    assert exit_pointer([1.0, 1.0], [80.0, 40.0], player, cam, SIZE) is None   # near part shows
    far = exit_pointer([30.0, -4.0], [33.0, 60.0], player, cam, SIZE)       # all of it off
    assert far == offscreen_pointer([30.0, 0.5, 0.0], cam, SIZE)


def _hits(a, b) -> bool:
    return a[0] < b[0] + b[2] and b[0] < a[0] + a[2] and a[1] < b[1] + b[3] and b[1] < a[1] + a[3]


@pytest.mark.parametrize("pointer", [(920.0, 270.0, 0.0), (480.0, 500.0, np.pi / 2),
                                     (40.0, 40.0, -2.5), (920.0, 500.0, 0.6)],
                         ids=["right", "bottom", "top-left", "bottom-right"])
def test_the_exit_label_keeps_clear_of_a_guards_bar(pointer):
    tw, th = 67, 13
    free = place_label(pointer, (tw, th), SIZE)
    plate = (free[0] - PLATE, free[1] - 2, tw + 2 * PLATE, th + 4)
    # Inside the window, near the arrow (behind it, towards the centre).
    assert 0 <= plate[0] and plate[0] + plate[2] <= SIZE[0]
    assert 0 <= plate[1] and plate[1] + plate[3] <= SIZE[1]
    assert np.hypot(free[0] + tw / 2 - pointer[0], free[1] + th / 2 - pointer[1]) < 60
    # A guard's bar (with its "?" mark) right where the label would go: the label moves
    # off it, stays in the window and stays close to its arrow.
    for marked in (False, True):
        bar = awareness_rect(int(free[0] + tw / 2), int(free[1] + th / 2 + 9), marked)
        assert _hits(plate, bar)
        moved = place_label(pointer, (tw, th), SIZE, avoid=[bar])
        mplate = (moved[0] - PLATE, moved[1] - 2, tw + 2 * PLATE, th + 4)
        assert not _hits(mplate, bar), (marked, moved)
        assert 0 <= mplate[0] and mplate[0] + mplate[2] <= SIZE[0]
        assert 0 <= mplate[1] and mplate[1] + mplate[3] <= SIZE[1]
        assert np.hypot(moved[0] - free[0], moved[1] - free[1]) < 200


def test_sight_outline_stops_at_walls(tmp_path):
    wall = """
[[box]]
name = "wall"
min = [8.0, 0.0, 0.0]
max = [8.3, 3.0, 8.0]
"""
    lv = toml_level(tmp_path, wall + guard_toml([(3.0, 5.0), (3.5, 5.0)], speed=0.001),
                    world=(20.0, 10.0), start=(1.0, 1.0))
    w = new_world(lv)
    poly = sight_outline(w, 0)
    np.testing.assert_array_equal(poly[0], w.guard_pos[0])
    np.testing.assert_array_equal(poly[-1], w.guard_pos[0])
    inner = poly[1:-1]
    low = inner[:, 1] <= 8.0                                  # rays that meet the wall (z < 8)
    assert low.sum() > 5 and np.all(inner[low, 0] <= 8.0 + 1e-9)   # never past it
    assert np.max(inner[low, 0]) == pytest.approx(8.0)        # and they reach it


def test_hud_draws_facing_and_exit_pointer(tmp_path, monkeypatch):
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")   # fonts only; never leaks into a later window
    pygame = pytest.importorskip("pygame")
    pygame.font.init()
    from umbra.engine.frame import Camera
    from umbra.game.view.hud import draw_hud

    lv = toml_level(tmp_path, guard_toml([(5.0, 5.0), (5.5, 5.0)], speed=0.001), start=(4.0, 3.0))
    w = new_world(lv)
    cam = Camera(eye=(4.0, 9.0, -3.0), target=(4.0, 0.9, 3.0), fov_y=60.0)   # exit far off screen
    surf = pygame.Surface(SIZE, pygame.SRCALPHA, 32)
    fonts = (pygame.font.Font(None, 24), pygame.font.Font(None, 44))
    draw_hud(surf, fonts, w, cam, SIZE, view="final", message=None, error=None, paused=False,
             fps=None, show_sight=True)
    rgba = np.transpose(pygame.surfarray.pixels3d(surf), (1, 0, 2)).astype(int)
    green = (rgba[..., 1] > 200) & (rgba[..., 0] < 100) & (rgba[..., 2] < 130)
    ys, xs = np.nonzero(green)
    assert len(xs) > 50                                           # the exit pointer
    assert np.all((xs < 80) | (xs > SIZE[0] - 80) | (ys < 80) | (ys > SIZE[1] - 80))
    # The facing wedge: a pale triangle just ahead (+x) of the guard's feet.
    tip, _ = project([[w.guard_pos[0, 0] + 0.8, 0.03, w.guard_pos[0, 1]]], cam, SIZE)
    x, y = int(tip[0, 0]), int(tip[0, 1])
    patch = rgba[y - 3:y + 4, x - 3:x + 4]
    assert np.any((patch[..., 0] > 230) & (patch[..., 1] > 210))


# -- F5: everything derived from the level follows the file ----------------------------
RELOAD_LEVEL = """
[level]
name = "reload"
ambient = 0.1
[world]
min = [0.0, 0.0]
max = [12.0, 10.0]
[player]
start = [1.0, 1.0]
[exit]
min = [10.5, 8.5]
max = [11.8, 9.8]
[[mesh]]
name = "statue"
file = "statue.obj"
position = [{x}, 0.0, 5.0]
yaw = {yaw}
scale = {scale}
color = {color}
[[lamp]]
name = "lamp"
position = [6.0, 3.5, 4.0]
target = [6.0, 0.0, 5.0]
outer_angle = 45.0
inner_angle = 30.0
range = 9.0
intensity = 12.0
"""
BEFORE = dict(x=6.0, yaw=0.0, scale=1.0, color=[0.7, 0.7, 0.7])


@pytest.mark.gl
@pytest.mark.parametrize("change", [dict(x=7.0), dict(yaw=40.0), dict(scale=1.5),
                                    dict(color=[0.9, 0.2, 0.2])], ids=["move", "rotate", "scale", "recolour"])
def test_reload_rebuilds_what_the_renderer_cached(gl_ctx, tmp_path, change):
    from umbra.engine.gl.renderer import standard_renderer
    from umbra.engine.gl.settings import RenderSettings
    from umbra.engine.frame import Camera
    from umbra.game.view.reload import reload_level

    (tmp_path / "statue.obj").write_bytes((ROOT / "levels" / "meshes" / "statue.obj").read_bytes())
    path = tmp_path / "reload.toml"
    path.write_text(RELOAD_LEVEL.format(**BEFORE))
    cam = Camera(eye=(6.0, 7.0, -2.0), target=(6.0, 0.5, 5.0), fov_y=55.0)
    settings = RenderSettings(width=96, height=72, shadow_size=512)
    kept = standard_renderer(gl_ctx, settings)
    fresh = standard_renderer(gl_ctx, settings)
    try:
        old = load_level(path)
        for _ in range(2):
            kept.render(build_frame(old, cam, 0.0))
        path.write_text(RELOAD_LEVEL.format(**{**BEFORE, **change}))
        arena, world, err = reload_level(path)
        assert err is None
        new_frame = build_frame(arena.level, cam, 0.0)
        assert new_frame.meshes[0].key != build_frame(old, cam, 0.0).meshes[0].key
        kept.render(new_frame)
        fresh.render(new_frame)
        for name in ("albedo", "depth", "shadow_map0", "direct", "final"):
            np.testing.assert_array_equal(kept.read(name), fresh.read(name), err_msg=name)
        # ... and the game logic uses the new mesh too (walk grid rebuilt).
        from umbra.game.world.player import colliders
        np.testing.assert_array_equal(arena.rect_min, colliders(load_level(path))[0])
    finally:
        kept.release()
        fresh.release()


def test_a_reload_error_wraps_inside_a_small_window(tmp_path, monkeypatch):
    """The F5 error (a long path, a field, a message) stays inside a 640x360 window."""
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")   # fonts only; never leaks into a later window
    import pygame

    pygame.font.init()
    from umbra.engine.frame import Camera
    from umbra.game.view.hud import draw_hud
    from umbra.game.view.levelmap import wrap_text

    size = (640, 360)
    lv = toml_level(tmp_path, guard_toml([(5.0, 5.0), (5.5, 5.0)], speed=0.001), start=(4.0, 3.0))
    w = new_world(lv)
    cam = Camera(eye=(4.0, 9.0, -3.0), target=(4.0, 0.9, 3.0), fov_y=60.0)
    small = pygame.font.Font(None, 24)
    error = ("reload failed (still playing the old level):\n" + str(tmp_path / ("x" * 60) / "level.toml")
             + ": guard[0].patrol[1]: point (12.0, 5.0) is inside box 'crate-3' and needs 0.30 m")
    lines = [p for line in error.splitlines() for p in wrap_text(small, line, size[0] - 32)]
    assert len(lines) > 2 and all(small.size(p)[0] <= size[0] - 32 for p in lines)
    assert "".join(lines).replace(" ", "") == error.replace("\n", "").replace(" ", "")   # nothing lost
    surf = pygame.Surface(size, pygame.SRCALPHA, 32)
    draw_hud(surf, (small, pygame.font.Font(None, 44)), w, cam, size, view="final", message=None,
             error=error, paused=False, fps=None)
    rgba = np.transpose(pygame.surfarray.pixels3d(surf), (1, 0, 2)).astype(int)
    red = (rgba[..., 0] > 200) & (rgba[..., 1] < 150) & (rgba[..., 2] < 130)
    red[size[1] - 80:] = False                # the light meter's red tick and "seen" label
    rows = np.nonzero(red.any(axis=1))[0]
    assert rows.min() >= 40 and rows.max() < 40 + 20 * len(lines) + 4   # one text row per line
    assert not red[:, -12:].any()                                       # nothing cut at the right edge

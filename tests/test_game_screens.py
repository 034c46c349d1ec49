"""The game's pure parts: step events and run statistics, noise rings at the rule's
radius, the menu's keys and locks, the results screen's keys, gamepad translation and
sound (synthesis, panning, silent without a device)."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from umbra.game.level import load_level
from umbra.game.level.campaign import load_campaign
from umbra.game.view.events import NOISE_EVERY, StepWatch
from umbra.game.view.gamepad import Gamepad
from umbra.game.view.menu import Menu
from umbra.game.view.noise_ring import SPREAD_SECONDS, NoiseRings
from umbra.game.view.progress import Progress
from umbra.game.view.results import Result, result_key
from umbra.game.view.sound import HEAR_DISTANCE, pan_gains, synthesise
from umbra.game.world import Arena, Inputs, new_world, step
from umbra.paths import campaign_path

ROOT = Path(__file__).resolve().parent.parent


def _run(level, inputs, steps):
    arena = Arena.from_level(load_level(ROOT / "levels" / f"{level}.toml"))
    w, watch, out = new_world(arena, seed=0), StepWatch(), []
    for _ in range(steps):
        prev, w = w, step(w, inputs)
        out += [(w.time, e) for e in watch.events(prev, w)]
    return w, out


def test_sprinting_makes_noise_events_at_the_rules_radius():
    w, events = _run("tutorial", Inputs(0.0, 1.0, sprint=True), 60)
    noise = [(t, e) for t, e in events if e.kind == "noise"]
    assert noise and all(e.radius == w.tuning.noise_radius == 6.0 for _, e in noise)
    gaps = np.diff([t for t, _ in noise])
    assert np.all(gaps >= NOISE_EVERY - 1e-9)
    steps = [e for _, e in events if e.kind == "footstep"]
    assert steps and all(e.stance == "sprint" for e in steps)


def test_sneaking_is_silent_and_steps_are_shorter():
    _, sneak = _run("tutorial", Inputs(0.0, 1.0, sneak=True), 120)
    _, walk = _run("tutorial", Inputs(0.0, 1.0), 120)
    assert not [e for _, e in sneak if e.kind == "noise"]
    n_sneak = sum(e.kind == "footstep" for _, e in sneak)
    n_walk = sum(e.kind == "footstep" for _, e in walk)
    # 1.2 m/s over 0.55 m strides against 2.5 m/s over 0.8 m: fewer steps sneaking.
    assert 0 < n_sneak < n_walk


def test_a_tuned_noise_radius_is_the_rings_radius(tmp_path):
    text = (ROOT / "levels" / "tutorial.toml").read_text().replace("fill_rate = 1.2", "fill_rate = 1.2\nnoise_radius = 3.5")
    (tmp_path / "t.toml").write_text(text)
    arena = Arena.from_level(load_level(tmp_path / "t.toml"))
    w, watch, rings = new_world(arena, seed=0), StepWatch(), NoiseRings()
    for _ in range(3):
        prev, w = w, step(w, Inputs(0.0, 1.0, sprint=True))
        for e in watch.events(prev, w):
            if e.kind == "noise":
                rings.add(e.pos, e.radius, w.time)
    (x, z, r, t0), = rings.rings
    assert r == 3.5
    assert rings.alive(t0 + SPREAD_SECONDS)[0][2] == pytest.approx(3.5)
    assert 0 < rings.alive(t0 + SPREAD_SECONDS / 2)[0][2] < 3.5
    assert rings.alive(t0 + 5.0) == []


def test_guard_turning_suspicious_and_alarm_are_events():
    # Walk into the tutorial's guard: it turns suspicious, then raises the alarm.
    from umbra.game.agents import plan_capture

    arena = Arena.from_level(load_level(ROOT / "levels" / "tutorial.toml"))
    plan = plan_capture(arena)
    w, watch, kinds = new_world(arena, seed=0), StepWatch(), []
    for row in plan.inputs:
        prev, w = w, step(w, row)
        kinds += [e.kind for e in watch.events(prev, w)]
    assert w.status == "caught"
    assert kinds.index("suspicious") < kinds.index("alert") < kinds.index("caught")
    assert kinds.count("caught") == 1 and "seen" in kinds


def test_a_lamp_switched_is_an_event_at_its_switch():
    from umbra.game.agents.switcher import Switcher

    arena = Arena.from_level(load_level(ROOT / "levels" / "gallery.toml"))
    w, watch, got = new_world(arena, seed=0), StepWatch(), []
    lamp = arena.level.lamps[0]
    policy = Switcher(arena)   # walks to the switch and presses use
    for _ in range(1800):
        prev, w = w, step(w, policy(w))
        got += [(e, bool(w.lamps_on[0])) for e in watch.events(prev, w) if e.kind == "switch"]
        if got:
            break
    (e, on), = got
    assert e.pos == (float(lamp.switch[0]), float(lamp.switch[1])) and on is False


@pytest.fixture
def fonts(monkeypatch):
    """The HUD's two fonts (small, big) on pygame's dummy video driver."""
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    pygame = pytest.importorskip("pygame")
    pygame.font.init()
    return pygame.font.Font(None, 24), pygame.font.Font(None, 44)


@pytest.fixture
def menu(tmp_path):
    return Menu(load_campaign(campaign_path()), Progress(), tmp_path / "levels")


def test_menu_continue_starts_the_first_unfinished_level(menu):
    assert menu.key("return") == ("play", "tutorial")
    menu.progress.record_run("tutorial", "escaped", 14.0)
    assert menu.key("return") == ("play", menu.campaign.keys()[1])


def test_menu_levels_are_locked_until_the_one_before_is_finished(menu, tmp_path):
    menu.key("down")
    assert menu.key("return") is None and menu.page == "levels"
    items = menu.items()
    assert [i.enabled for i in items[:3]] == [True, False, False]
    assert items[1].value == "locked" and items[0].value == "best --"
    # Down skips the locked lines (to Back).
    menu.key("down")
    assert items[menu.index].label == "Back"
    assert menu.choose(1) is None and "locked" in menu.message
    menu.progress.record_run("tutorial", "escaped", 14.25)
    (tmp_path / "levels").mkdir()
    (tmp_path / "levels" / "mine.toml").write_text("")
    items = menu.items()
    assert items[0].value == "done  best 14.25 s" and items[1].enabled
    assert items[-2].action == ("play_file", str(tmp_path / "levels" / "mine.toml"))
    assert menu.key("escape") is None and menu.page == "main"
    assert menu.key("escape") == ("quit",)


def test_menu_settings_cycle_and_mouse_picks(menu):
    menu.open("settings")
    menu.key("right")
    assert menu.progress.settings.quality == "high" and menu.changed
    menu.key("down")
    menu.key("left")
    assert menu.progress.settings.fps == 20.0
    menu.key("down")
    menu.key("left")
    assert menu.progress.settings.volume == pytest.approx(0.6)
    menu.rects = [(10, 10 + 30 * i, 200, 26) for i in range(len(menu.items()))]
    menu.hover((50, 105))
    assert menu.index == 3
    assert menu.click((50, 135)) is None and menu.page == "main"


def test_results_keys():
    won = Result("tutorial", "Tutorial", "escaped", 14.25, 0, 0.5, 0, None, True, has_next=True)
    lost = replace(won, status="caught", beaten=False, caught_by="watchman saw you from 5.0 m")
    last = replace(won, has_next=False)
    assert [result_key(won, k) for k in ("return", "r", "escape", "x")] == ["next", "retry", "menu", None]
    assert [result_key(lost, k) for k in ("return", "r", "escape")] == ["retry", "retry", "menu"]
    assert result_key(last, "return") == "menu"
    assert "new best time!" in won.lines() and "watchman saw you from 5.0 m" in lost.lines()
    assert "next level" not in lost.keys_line()


def test_the_caught_panel_moves_aside_from_the_sight_line(monkeypatch, fonts):
    """The results panel leaves the catching guard's sight line in view: drawn over a
    white frame, every pixel of a sight line through the middle stays lit (the panel
    is dark), and without a line the panel covers the middle."""
    import pygame

    from umbra.game.view.results import draw_results, panel_x

    size = (960, 540)
    r = Result("k", "Granary", "caught", 5.5, 1, 0.62, 0, None, False, caught_by="hall-keeper saw you from 0.6 m")
    line = np.array([[470.0, 250.0], [500.0, 300.0]])
    frames = {}
    for name, avoid in (("aside", line), ("middle", None)):
        white = pygame.Surface(size)
        white.fill((255, 255, 255))
        surf = pygame.Surface(size)
        draw_results(surf, fonts, r, size, white, avoid)
        frames[name] = pygame.surfarray.array3d(surf)          # (w, h, 3)
    on_line = np.linspace(line[0], line[1], 9).astype(int)
    lit = frames["aside"][on_line[:, 0], on_line[:, 1], 0]
    assert lit.min() > 100                                      # darkened white, no panel
    assert frames["middle"][485, 275, 0] < 40                   # the panel covers the middle
    assert panel_x(size, 300, 200, None) == 330
    assert panel_x(size, 300, 200, line) != 330
    # a line across the whole screen cannot be avoided: the panel stays in the middle
    assert panel_x(size, 300, 200, np.array([[0.0, 270.0], [960.0, 270.0]])) == 330


def test_the_caught_panel_leaves_the_sight_lines_label_in_view():
    """The label over the guard's eye counts as much as the line: a label reaching across
    the middle and the right places sends the panel left, where the line alone would
    have let it cover the label on the right."""
    from umbra.game.view.results import panel_x

    size = (960, 540)
    line = np.array([[470.0, 250.0], [500.0, 300.0]])
    gx, gy = np.meshgrid(np.linspace(480, 700, 5), np.linspace(200, 222, 3))
    points = np.vstack([np.linspace(line[0], line[1], 17), np.column_stack([gx.ravel(), gy.ravel()])])
    assert panel_x(size, 300, 200, line) == 960 - 300 - 24     # the line alone: right
    px = panel_x(size, 300, 200, points)
    assert px == 24
    assert not np.any((points[:, 0] > px - 12) & (points[:, 0] < px + 312))


def _caught_world(level_path):
    from umbra.game.world.guards import ALERT

    w = new_world(Arena.from_level(load_level(level_path)), seed=0)
    return replace(w, status="caught", guard_state=np.full_like(w.guard_state, ALERT))


def _above(w):
    """A camera high above and behind the player, looking down at it."""
    from umbra.engine.frame import Camera

    x, z = (float(v) for v in w.player_pos)
    return Camera(eye=(x, 14.0, z - 8.0), target=(x, 0.0, z), fov_y=70.0)


def test_keep_in_view_holds_the_sight_line_and_its_label(monkeypatch):
    """What the results panel must leave uncovered is the drawn sight line (its two ends
    first and last of the line's samples) and the label box the HUD draws over it."""
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    pygame = pytest.importorskip("pygame")
    pygame.font.init()
    from umbra.game.view.caught import caught_line, keep_in_view, label_box, sight_ends

    size = (960, 540)
    font = pygame.font.Font(None, 24)
    w = _caught_world(ROOT / "levels" / "tutorial.toml")
    cam = _above(w)
    ends = sight_ends(w, cam, size)
    assert ends is not None
    pts = keep_in_view(w, cam, size, font)
    np.testing.assert_allclose(pts[0], ends[0])
    np.testing.assert_allclose(pts[16], ends[1])
    bx, by, bw, bh = label_box(ends, font.size(caught_line(w, 0)), size)
    assert pts[17:, 0].min() == bx and pts[17:, 0].max() == bx + bw
    assert pts[17:, 1].min() == by and pts[17:, 1].max() == by + bh
    assert keep_in_view(replace(w, status="playing"), cam, size, font) is None


def test_the_results_background_has_no_end_banner(fonts):
    """The results panel says CAUGHT; the frame behind it is drawn without the HUD's own
    CAUGHT banner and its key line (``banner=False``), which the panel's keys contradicted."""
    import pygame

    from umbra.game.view.hud import draw_hud

    size = (960, 540)
    w = _caught_world(ROOT / "levels" / "tutorial.toml")
    cam = _above(w)
    red = {}
    for banner in (True, False):
        surf = pygame.Surface(size, pygame.SRCALPHA, 32)
        draw_hud(surf, fonts, w, cam, size, view="final", message=None, error=None, paused=False,
                 fps=None, banner=banner)
        rgba = np.transpose(pygame.surfarray.pixels3d(surf), (1, 0, 2)).astype(int)
        band = rgba[int(540 * 0.66):int(540 * 0.8), 380:580]      # where the banner sits
        red[banner] = int(((band[..., 0] > 200) & (band[..., 1] < 120)).sum())
    assert red[True] > 100 and red[False] == 0


def test_gamepad_stick_and_buttons_are_keys():
    pad = Gamepad()
    assert pad.axis(1, -0.9) == [("down", "up")]
    assert pad.axis(1, -0.95) == []
    assert pad.axis(1, 0.8) == [("up", "up"), ("down", "down")]
    assert pad.axis(1, 0.1) == [("up", "down")]
    assert pad.axis(0, 0.7) == [("down", "right")]
    assert pad.button(0, True) == [("down", "return")] and pad.button(3, False) == [("up", "left shift")]
    assert pad.button(2, True) == [("down", "c")] and pad.button(42, True) == []
    assert pad.hat_motion((0, 1)) == [("down", "up")]
    assert pad.hat_motion((1, 0)) == [("down", "right"), ("up", "up")]


def test_sound_pan_and_attenuation():
    left, right = pan_gains((0.0, 5.0), (0.0, 0.0), 0.0)    # facing +x: +z is to the right
    assert left == pytest.approx(0.0, abs=1e-12) and right > 0.5
    l2, r2 = pan_gains((0.0, -5.0), (0.0, 0.0), 0.0)
    assert r2 == pytest.approx(0.0, abs=1e-12) and l2 == pytest.approx(right)
    near = pan_gains((3.0, 0.0), (0.0, 0.0), 0.0)
    far = pan_gains((12.0, 0.0), (0.0, 0.0), 0.0)
    assert near[0] == pytest.approx(near[1]) and far[0] < near[0]
    assert pan_gains((HEAR_DISTANCE + 1, 0.0), (0.0, 0.0), 0.0) == (0.0, 0.0)


def test_synthesised_clips():
    c = synthesise()
    assert set(c) >= {"step_sneak", "step_walk", "step_sprint", "bark_suspicious", "bark_alert",
                      "alarm", "exit", "ambience", "switch"}
    assert all(v.dtype == np.float32 and np.abs(v).max() <= 1.0 and len(v) > 100 for v in c.values())
    peak = {k: float(np.abs(c[f"step_{k}"]).max()) for k in ("sneak", "walk", "sprint")}
    assert peak["sneak"] < peak["walk"] < peak["sprint"]
    assert np.abs(c["ambience"]).max() < 0.2      # quiet


@pytest.mark.parametrize("driver, enabled", [("dummy", True), ("no-such-audio-driver", False)])
def test_sound_without_a_device_is_silent_and_raises_nothing(driver, enabled):
    code = ("from umbra.game.view.sound import Sound; from umbra.game.view.events import Event\n"
            "s = Sound()\n"
            "played = s.play('alarm') and s.event(Event('suspicious', (3.0, 0.0), 0), (0.0, 0.0), 0.0)\n"
            "s.start_ambience(); s.set_volume(0.2); s.toggle_mute(); s.stop_ambience()\n"
            "print(s.enabled, bool(played))")
    env = dict(os.environ, SDL_AUDIODRIVER=driver, PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 0 and "Traceback" not in r.stderr
    assert r.stdout.split()[-2:] == [str(enabled), str(enabled)]


def _menu_pixels(menu, size=(960, 540)):
    pygame = pytest.importorskip("pygame")
    from umbra.game.view.menu import draw_menu

    pygame.font.init()
    surf = pygame.Surface(size, pygame.SRCALPHA)
    draw_menu(surf, (pygame.font.Font(None, 24), pygame.font.Font(None, 44)), menu, size)
    return np.transpose(pygame.surfarray.array3d(surf), (1, 0, 2)).astype(int)


def test_settings_key_table_fits_above_the_footer_with_every_row(menu):
    main = _menu_pixels(menu)
    menu.open("settings")
    settings = _menu_pixels(menu)
    h = settings.shape[0]
    # The footer's key hint is drawn alone: its band is the main page's, pixel for pixel.
    assert np.array_equal(settings[h - 30:], main[h - 30:])
    # Between the last setting (Back) and the footer: the table's header and a line per
    # key_list row, each a separate run of text rows.
    _, y, _, rh = menu.rects[-1]
    text = (settings[y + rh:h - 30].max(axis=2) > 120).any(axis=1)
    runs = int(text[0]) + int(np.count_nonzero(text[1:] & ~text[:-1]))
    from umbra.game.view.gamepad import key_list

    assert runs == len(key_list()) + 1


def test_a_long_briefing_is_wrapped_inside_the_window(fonts):
    import pygame

    from umbra.game.view.hud import draw_hud

    size = (960, 540)
    w = new_world(Arena.from_level(load_level(ROOT / "levels" / "tutorial.toml")), seed=0)
    briefing = load_campaign(campaign_path()).levels[0].briefing
    assert fonts[1].size(briefing)[0] > size[0]          # too wide for one line
    surf = pygame.Surface(size, pygame.SRCALPHA, 32)
    draw_hud(surf, fonts, w, _above(w), size, view="final", message=briefing, error=None,
             paused=False, fps=None)
    alpha = np.transpose(pygame.surfarray.pixels_alpha(surf)).astype(int)
    # The player is drawn at the centre: the message sits above it.
    assert alpha[size[1] // 2 - 20:size[1] // 2 + 20, size[0] // 2 - 20:size[0] // 2 + 20].max() == 0
    band = alpha[60:size[1] // 2 - 20]
    # The message's plates stop short of both edges ...
    assert band[:, :20].max() == 0 and band[:, -20:].max() == 0
    # ... and it takes two lines of the big font: two plates, each over 35 px tall.
    rows = band[:, size[0] // 2] > 0
    starts = np.flatnonzero(rows[1:] & ~rows[:-1])
    assert len(starts) == 2 and rows.sum() > 70


def test_escaping_the_campaigns_last_level_says_the_campaign_is_complete():
    from umbra.game.view.results import campaign_place

    campaign = load_campaign(campaign_path())
    keys = campaign.keys()
    assert campaign_place(campaign, keys[0]) == (True, False)
    assert campaign_place(campaign, keys[-1]) == (False, True)
    assert campaign_place(campaign, "/home/me/levels/mine.toml") == (False, False)
    won = Result(keys[-1], "Stress", "escaped", 86.2, 0, 0.5, 0, None, True, campaign_done=True)
    assert won.lines()[-1] == "campaign complete: every level escaped"
    assert won.keys_line() == "R: retry   Esc / B: menu"
    assert not any("campaign" in line for line in replace(won, campaign_done=False).lines())


def test_f12_and_m_in_the_pause_keep_the_game_paused():
    """A screenshot of the pause, or muting while paused, used to resume the game."""
    from umbra.game.view.session import Session

    class Hooks:
        keys = []

        def on_key(self, session, name):
            self.keys.append(name)

    s = Session.__new__(Session)          # the key handling alone: no window
    s.paused, s.pending_shot, s.hooks = True, False, Hooks()
    assert s.key_down("f12") and s.paused and s.pending_shot
    assert s.key_down("m") and s.paused and s.hooks.keys == ["m"]
    assert s.key_down("w") and not s.paused          # any other key resumes
    s.paused = True
    assert s.key_down("escape") is False             # Esc again leaves


def test_the_pause_says_esc_goes_back_to_the_menu_in_the_game(fonts):
    import pygame

    from umbra.game.view.hud import draw_hud

    size = (960, 540)
    w = new_world(Arena.from_level(load_level(ROOT / "levels" / "tutorial.toml")), seed=0)
    widths = {}
    for leave in ("quit", "go back to the menu"):
        surf = pygame.Surface(size, pygame.SRCALPHA, 32)
        draw_hud(surf, fonts, w, _above(w), size, view="final", message=None, error=None,
                 paused=True, fps=None, leave=leave)
        alpha = np.transpose(pygame.surfarray.pixels_alpha(surf)).astype(int)
        # Above the player at the centre, which stays in view ...
        assert alpha[size[1] // 2 - 20:size[1] // 2 + 20, size[0] // 2 - 20:size[0] // 2 + 20].max() == 0
        # ... the line under PAUSED: the widest plate there.
        widths[leave] = int(np.count_nonzero(alpha[80:size[1] // 2 - 20], axis=1).max())
    line = "Esc to {}, any other key to resume"
    grow = fonts[0].size(line.format("go back to the menu"))[0] - fonts[0].size(line.format("quit"))[0]
    assert widths["go back to the menu"] - widths["quit"] == pytest.approx(grow, abs=4)


def test_a_message_said_in_the_pause_shows_under_it(fonts):
    """M in the pause mutes; its "sound off" was hidden behind PAUSED until the resume."""
    import pygame

    from umbra.game.view.hud import draw_hud

    size = (960, 540)
    w = new_world(Arena.from_level(load_level(ROOT / "levels" / "tutorial.toml")), seed=0)
    rows = {}
    for message in (None, "sound off"):
        surf = pygame.Surface(size, pygame.SRCALPHA, 32)
        draw_hud(surf, fonts, w, _above(w), size, view="final", message=message, error=None,
                 paused=True, fps=None)
        alpha = np.transpose(pygame.surfarray.pixels_alpha(surf)).astype(int)
        band = alpha[60:size[1] // 2 - 20, 300:660] > 0
        rows[message] = band.any(axis=1)
    plates = {m: int(r[0]) + int(np.count_nonzero(r[1:] & ~r[:-1])) for m, r in rows.items()}
    assert plates[None] == 2 and plates["sound off"] == 3     # PAUSED, its keys, the message
    assert (rows[None] & ~rows["sound off"]).sum() == 0       # the pause's lines unmoved


def test_the_sound_counts_what_it_plays_and_nothing_muted():
    code = ("from umbra.game.view.sound import Sound\n"
            "s = Sound()\n"
            "s.play('alarm'); s.play('step_walk'); s.play('step_walk')\n"
            "s.toggle_mute(); s.play('alarm')\n"
            "print(sorted(s.played.items()))")
    env = dict(os.environ, SDL_AUDIODRIVER="dummy", PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 0, r.stderr[-500:]
    assert r.stdout.strip().splitlines()[-1] == "[('alarm', 1), ('step_walk', 2)]"


def test_a_long_levels_list_scrolls_to_keep_the_selected_line_on_screen(menu, tmp_path):
    (tmp_path / "levels").mkdir()
    for i in range(14):                                 # a folder of the player's own levels
        (tmp_path / "levels" / f"mine-{i:02d}.toml").write_text("")
    menu.progress.record_run("tutorial", "escaped", 14.0)
    menu.open("levels")
    footer_top = 540 - 26
    for moves in (0, 3, 12, 20):
        menu.open("levels")
        for _ in range(moves):
            menu.key("down")
        _menu_pixels(menu)
        drawn = [r for r in menu.rects if r[2] > 0]
        assert len(drawn) < len(menu.items())          # it does not all fit: a window of it
        assert all(y + rh <= footer_top for _, y, _, rh in drawn)
        x, y, rw, rh = menu.rects[menu.index]
        assert rw > 0 and menu.hit((x + 5, y + 5)) == menu.index


def test_a_wrapped_hints_lines_share_one_centre_clear_of_the_light_meter(monkeypatch):
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    pygame = pytest.importorskip("pygame")
    pygame.font.init()
    from umbra.game.view.level_hooks import draw_hint

    size = (960, 540)
    hint = load_campaign(campaign_path()).levels[0].hints[0].text
    surf = pygame.Surface(size, pygame.SRCALPHA, 32)
    draw_hint(surf, pygame.font.Font(None, 24), hint, size)
    alpha = np.transpose(pygame.surfarray.pixels_alpha(surf)).astype(int)
    rows = np.flatnonzero(alpha.any(axis=1))
    assert len(rows) == 48                               # two plates of 24 rows, touching
    plates = [rows[:24], rows[24:]]
    centres = []
    for band in plates:
        cols = np.flatnonzero(alpha[band].any(axis=0))
        assert cols[0] >= 280                            # clear of the light meter
        centres.append((cols[0] + cols[-1]) / 2)
    assert abs(centres[0] - centres[1]) <= 1

"""The fixed-timestep game logic: movement, collision, patrols, alert states, meters."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_game_support import box_toml, guard_toml, toml_level, walk_path_inputs

from umbra.game.world import DT, FixedClock, Inputs, new_world, step
from umbra.game.world.guards import (
    ALERT,
    PATROL,
    RETURNING,
    SUSPICIOUS,
    RouteTable,
    wrap_angle,
)
from umbra.game.world.pathing import PathFinder
from umbra.game.world.player import move, push_out

# A guard far away in a corner facing the wall, so it never interferes.
FAR_GUARD = guard_toml([(19.0, 0.6), (19.2, 0.6)], speed=0.01)


@pytest.fixture
def open_level(tmp_path):
    return toml_level(tmp_path, FAR_GUARD)


def run(world, inputs, n):
    for _ in range(n):
        world = step(world, inputs)
    return world


# -- movement ---------------------------------------------------------------------------
@pytest.mark.parametrize("stance,speed", [("walk", 2.5), ("sneak", 1.2), ("sprint", 4.5)])
def test_stance_speeds(open_level, stance, speed):
    w = replace(new_world(open_level), player_pos=np.array([3.0, 5.0]))
    inp = Inputs(1.0, 0.0, sprint=stance == "sprint", sneak=stance == "sneak")
    w2 = run(w, inp, 60)
    assert w2.player_pos[0] - 3.0 == pytest.approx(speed, rel=1e-9)
    assert w2.player_pos[1] == 5.0
    assert w2.stance_name == stance


def test_diagonal_is_not_faster(open_level):
    w = replace(new_world(open_level), player_pos=np.array([3.0, 3.0]))
    w2 = run(w, Inputs(1.0, 1.0), 60)
    assert np.linalg.norm(w2.player_pos - (3.0, 3.0)) == pytest.approx(2.5)


def test_sneak_has_fewer_lower_points(open_level):
    w = new_world(open_level)
    walk = step(w, Inputs()).sample_points()
    sneak = step(w, Inputs(sneak=True)).sample_points()
    assert len(sneak) < len(walk)
    assert sneak[:, 1].max() < walk[:, 1].max()


def test_world_bounds(open_level):
    w = replace(new_world(open_level), player_pos=np.array([1.0, 5.0]))
    w2 = run(w, Inputs(-1.0, 0.0, sprint=True), 120)
    assert w2.player_pos[0] == pytest.approx(0.3)   # radius from the edge x = 0


def test_wall_stops_and_slides(tmp_path):
    lv = toml_level(tmp_path, box_toml("wall", (8, 0, 0), (9, 2, 7)) + FAR_GUARD)
    w = replace(new_world(lv), player_pos=np.array([6.0, 2.0]))
    # Straight into the wall: stops one radius before its face.
    w2 = run(w, Inputs(1.0, 0.0), 120)
    assert w2.player_pos[0] == pytest.approx(8.0 - 0.3, abs=1e-9)
    assert w2.player_pos[1] == pytest.approx(2.0)
    assert abs(w2.player_vel[0]) < 1e-9
    # Diagonally into it: the tangential part survives (sliding along +z).
    w3 = run(w2, Inputs(1.0, 1.0), 60)
    assert w3.player_pos[0] == pytest.approx(8.0 - 0.3, abs=1e-9)
    assert w3.player_pos[1] == pytest.approx(2.0 + 2.5 / np.sqrt(2), rel=1e-6)
    # And round the end of the wall.
    w4 = run(w3, Inputs(1.0, 1.0), 240)
    assert w4.player_pos[0] > 9.3


@pytest.mark.parametrize("speed", [20.0, 50.0, 500.0, 5000.0, 1e9])
def test_no_tunnelling_at_any_speed(tmp_path, speed):
    # A wall 2 cm thin and a player fast enough to cross it hundreds of times per step.
    # Level files cap speeds at 20 m/s, so the faster ones are set on the loaded level.
    lv = toml_level(tmp_path, box_toml("thin", (10, 0, 0), (10.02, 2, 8)) + FAR_GUARD)
    lv = replace(lv, tuning=replace(lv.tuning, sprint_speed=speed))
    w = replace(new_world(lv), player_pos=np.array([5.0, 5.0]))
    for _ in range(10):
        w = step(w, Inputs(1.0, 0.0, sprint=True))
        assert w.player_pos[0] <= 10.0 - 0.3 + 1e-9


@pytest.mark.parametrize("radius, speed", [(1e-4, 1e4), (0.3, 1e12), (0.05, 5000.0)])
def test_substeps_are_capped_and_still_never_tunnel(monkeypatch, radius, speed):
    """A tiny radius or an absurd speed used to take dist / (radius / 2) substeps (a hang
    for player_radius = 0.0001); now at most MAX_SUBSTEPS, each still <= radius / 2."""
    import umbra.game.world.player as player

    calls = []
    real = player.push_out

    def counting(p, *a, **k):
        calls.append(np.array(p))
        if len(calls) > 10 * player.MAX_SUBSTEPS:
            raise AssertionError("too many collision substeps")
        return real(p, *a, **k)

    monkeypatch.setattr(player, "push_out", counting)
    rmin, rmax = np.array([[10.0, 0.0]]), np.array([[10.02, 8.0]])   # 2 cm wall
    start = np.array([10.0 - radius - 1.0, 5.0])
    p, v = move(start, (speed, 0.0), DT, radius, rmin, rmax, (0, 0), (1e6, 10))
    assert 1 <= len(calls) <= player.MAX_SUBSTEPS
    assert p[0] <= 10.0 - radius + 1e-9 and np.isfinite(v).all()
    # No substep moved further than half the radius.
    pts = np.vstack([start] + calls)
    assert (np.hypot(*np.diff(pts, axis=0).T) <= 0.5 * radius + 1e-9).all()


def test_substep_cap_is_not_reached_by_loadable_levels():
    from umbra.game.level.limits import TUNING_BOUNDS
    from umbra.game.world.player import MAX_SUBSTEPS

    fastest = max(TUNING_BOUNDS[k][1] for k in ("walk_speed", "sneak_speed", "sprint_speed"))
    smallest = TUNING_BOUNDS["player_radius"][0]
    assert np.ceil(fastest * DT / (0.5 * smallest)) <= MAX_SUBSTEPS


@pytest.mark.parametrize("radius, v", [(0.0, (1.0, 0.0)), (0.3, (np.inf, 0.0)), (0.3, (np.nan, 0.0))])
def test_move_rejects_zero_radius_and_non_finite_velocity(radius, v):
    with pytest.raises(ValueError):
        move((1.0, 1.0), v, DT, radius, np.zeros((0, 2)), np.zeros((0, 2)), (0, 0), (5, 5))


@settings(max_examples=200, deadline=None)
@given(st.floats(-3, 3), st.floats(-3, 3), st.floats(-1, 1), st.floats(-1, 1),
       st.floats(0.0, 200.0))
def test_push_out_never_leaves_disc_inside_rect(x, z, vx, vz, speed):
    rmin = np.array([[0.0, 0.0], [1.0, -0.5]])
    rmax = np.array([[1.0, 0.2], [1.2, 2.0]])
    start = np.array([x, z])
    # Start from a legal spot.
    start = push_out(start, 0.3, rmin, rmax, iterations=16)
    closest = np.clip(start, rmin, rmax)
    if (np.linalg.norm(start - closest, axis=1) < 0.3 - 1e-9).any():
        return  # wedged start (inside the crease of two rects): not a legal spot
    v = np.array([vx, vz]) * speed
    p, _ = move(start, v, DT, 0.3, rmin, rmax, (-50, -50), (50, 50))
    closest = np.clip(p, rmin, rmax)
    assert (np.linalg.norm(p - closest, axis=1) >= 0.3 - 1e-6).all()


def test_escape(open_level):
    w = replace(new_world(open_level), player_pos=np.array([17.0, 7.0]))
    ws = walk_path_inputs(w, [(19.0, 9.0)])
    assert ws[-1].status == "escaped"
    # A finished episode does not move on.
    assert step(ws[-1], Inputs(1, 0)) is ws[-1]


# -- patrols --------------------------------------------------------------------------
def test_patrol_follows_route_with_bounded_turns(tmp_path):
    route = [(4.0, 2.0), (12.0, 2.0), (12.0, 8.0), (4.0, 8.0)]
    # Nobody to see: this is about walking only.
    lv = toml_level(tmp_path, guard_toml(route, mode="loop", speed=1.5), start=(1.0, 9.0),
                    tuning="see_threshold = 100.0\nclose_radius = 0.0\n")
    table = RouteTable.from_guards(lv.guards)
    w = new_world(lv)
    max_turn = np.radians(lv.tuning.guard_turn_rate) * DT
    prev_heading = w.guard_heading.copy()
    for _ in range(60 * 25):
        w = step(w, Inputs())
        # On the polyline at all times.
        s = table.nearest_progress(w.guard_pos)
        p, _ = table.pose(s)
        assert np.linalg.norm(p - w.guard_pos) < 1e-9
        assert abs(wrap_angle(w.guard_heading - prev_heading)[0]) <= max_turn + 1e-12
        prev_heading = w.guard_heading.copy()
    assert w.guard_state[0] == PATROL
    # 25 s at 1.5 m/s is more than one 28 m lap, less the time spent turning at corners.
    assert 28.0 < w.guard_progress[0] < 1.5 * 25
    corner_time = 4 * (np.pi / 2 - np.radians(lv.tuning.guard_turn_stop)) / np.radians(lv.tuning.guard_turn_rate)
    assert w.guard_progress[0] == pytest.approx(1.5 * (25 - corner_time), abs=0.1)


def test_pingpong_turns_round(tmp_path):
    lv = toml_level(tmp_path, guard_toml([(4.0, 2.0), (8.0, 2.0)], speed=2.0), start=(1.0, 9.0))
    w = run(new_world(lv), Inputs(), int(60 * 3.2))
    # 4 m out (2 s), a 180 degree turn (0.75 s on the spot at 180 deg/s until within the
    # 45 degree stop angle, the rest while walking), then back towards the start.
    assert w.guard_pos[0, 0] == pytest.approx(8.0 - 2.0 * (3.2 - 2.75), abs=0.05)
    assert abs(wrap_angle(w.guard_heading[0] - np.pi)) < 1e-6


# -- detection meters and alert states ---------------------------------------------------
def beam_level(tmp_path, body="", tuning=""):
    # A guard standing at (5, 5) facing +x with its beam hitting the floor ~3 m ahead.
    return toml_level(tmp_path, guard_toml([(5.0, 5.0), (5.001, 5.0)], speed=0.0001) + body,
                      start=(1.0, 9.0), tuning=tuning)


def test_meter_fills_in_beam_and_decays_in_dark(tmp_path):
    lv = beam_level(tmp_path, tuning="search_time = 100.0\n")
    w = replace(new_world(lv), player_pos=np.array([8.0, 5.0]))
    w1 = step(w, Inputs())
    assert w1.guard_sees[0]
    assert w1.exposure > lv.tuning.see_threshold
    assert w1.guard_meter[0] > 0
    w2 = run(w1, Inputs(), 10)
    assert w2.guard_meter[0] > w1.guard_meter[0]
    # Into the dark, behind the guard: the meter drains at decay_rate.
    w3 = replace(w2, player_pos=np.array([1.0, 9.0]))
    w4 = run(w3, Inputs(), 30)
    assert not w4.guard_sees[0]
    assert w4.guard_meter[0] == pytest.approx(max(0.0, w2.guard_meter[0] - 30 * DT * lv.tuning.decay_rate))


def test_fill_rate_grows_with_light_and_falls_with_distance(tmp_path):
    from umbra.game.world import detection

    lv = beam_level(tmp_path)
    w = new_world(lv)
    lights = w.lights()
    T = lv.tuning
    eye = np.array([[5.0, T.guard_eye_height, 5.0]])
    rates = []
    for x in (7.0, 8.5, 10.0):
        pts = np.array([[x, 0.1, 5.0], [x, 0.85, 5.0], [x, 1.6, 5.0]])
        e = detection.point_exposure(w.arena.occluders, lights, pts, lv.ambient)
        seen, perceived, rate = detection.perceive(w.arena.occluders, lights[len(lv.lamps):], eye,
                                                   np.array([[5.0, 5.0]]), np.array([x, 5.0]), pts, e, T)
        rates.append(rate[0])
        # The documented value (docs/gameplay.md, Detection), not only its ordering:
        # fill_rate * stance (1 here) * min(E_seen - see_threshold, 1) / (1 + (d / falloff)^2),
        # E_seen the brightest seen point, d eye to body centre.
        assert perceived[0] and seen[0].any()
        e_seen = e[seen[0]].max()
        d = np.linalg.norm(eye[0] - pts[1])
        want = T.fill_rate * min(e_seen - T.see_threshold, 1.0) / (1 + (d / T.falloff_distance) ** 2)
        assert rate[0] == pytest.approx(want, rel=1e-12)
    assert rates[0] > rates[1] > rates[2] > 0


def test_patrol_to_suspicious_to_alert(tmp_path):
    lv = beam_level(tmp_path)
    w = replace(new_world(lv), player_pos=np.array([8.0, 5.0]))
    states = []
    for _ in range(600):
        w = step(w, Inputs())
        states.append(int(w.guard_state[0]))
        if w.status != "playing":
            break
    assert w.status == "caught"
    assert states[0] == PATROL and SUSPICIOUS in states and states[-1] == ALERT
    assert states.index(SUSPICIOUS) < states.index(ALERT)  # suspicious comes first
    assert w.guard_meter[0] == lv.tuning.alert_at


def test_close_radius_in_darkness(tmp_path):
    lv = beam_level(tmp_path)
    # Behind the guard, in the dark, but brushing past it.
    w = replace(new_world(lv), player_pos=np.array([4.4, 5.0]))
    w1 = step(w, Inputs())
    assert w1.exposure < lv.tuning.see_threshold
    assert w1.guard_sees[0]
    w2 = replace(new_world(lv), player_pos=np.array([3.0, 5.0]))
    assert not step(w2, Inputs()).guard_sees[0]


def test_wall_blocks_sight(tmp_path):
    # Same spot as the beam test but a low wall between guard and player: the beam
    # still lights the floor behind it? No: the wall also blocks the light and the eye.
    lv = beam_level(tmp_path, body=box_toml("wall", (6.5, 0, 3), (6.7, 2.5, 7)))
    w = replace(new_world(lv), player_pos=np.array([8.0, 5.0]))
    w1 = step(w, Inputs())
    assert not w1.guard_sees[0]


def test_noise_makes_suspicious_then_search_times_out_and_returns(tmp_path):
    # Guard patrols the west side; a wall hides the player; the player sprints nearby.
    lv = toml_level(tmp_path, guard_toml([(3.0, 2.0), (3.0, 8.0)], speed=1.0)
                    + box_toml("wall", (5.0, 0, 0), (5.4, 2.5, 7.0)),
                    start=(7.0, 3.0), tuning="search_time = 3.0\nnoise_radius = 6.0\n")
    w = new_world(lv)
    w = run(w, Inputs(0.0, 1.0, sprint=True), 5)
    assert w.guard_heard[0] and w.guard_state[0] == SUSPICIOUS
    assert w.guard_meter[0] >= lv.tuning.suspicious_at
    heard_at = w.player_pos.copy()
    np.testing.assert_allclose(w.guard_target[0], heard_at)
    # Sneak away east (silent): the guard walks over, searches, gives up, returns, patrols.
    seen_states = set()
    min_dist_to_target = np.inf
    for i in range(60 * 40):
        w = step(w, Inputs(1.0 if i < 300 else 0.0, 0.0, sneak=True))
        seen_states.add(int(w.guard_state[0]))
        if w.guard_state[0] == SUSPICIOUS:
            min_dist_to_target = min(min_dist_to_target, np.linalg.norm(w.guard_pos[0] - heard_at))
        if w.guard_state[0] == PATROL and RETURNING in seen_states:
            break
    assert RETURNING in seen_states
    assert w.guard_state[0] == PATROL
    assert w.status == "playing"
    # It went to look around the wall (the straight line goes through the wall).
    assert min_dist_to_target < 1.0


def test_guard_investigation_path_goes_round_boxes(tmp_path):
    lv = toml_level(tmp_path, box_toml("block", (6, 0, 2), (8, 2, 8)) + FAR_GUARD)
    pf = PathFinder.from_level(lv)
    path = pf.path((4.0, 5.0), (10.0, 5.0))
    assert path is not None and len(path) <= 4
    np.testing.assert_allclose(path[-1], (10.0, 5.0))
    pts = np.vstack([(4.0, 5.0), path])
    # Densely sample the smoothed path: never closer than the radius (less a grid
    # quarter cell) to the box.
    t = np.linspace(0, 1, 200)[:, None]
    samples = np.vstack([a + t * (b - a) for a, b in zip(pts[:-1], pts[1:])])
    closest = np.clip(samples, (6, 2), (8, 8))
    assert np.linalg.norm(samples - closest, axis=1).min() > 0.3 - 0.25 / 4 - 1e-9


def test_unreachable_target_gives_none(tmp_path):
    lv = toml_level(tmp_path, FAR_GUARD)
    pf = PathFinder.from_level(lv)
    assert pf.path((4.0, 5.0), (40.0, 5.0)) is None


# -- clock and layering -----------------------------------------------------------------
def test_fixed_clock_accumulates_and_caps():
    c = FixedClock(dt=0.01, max_steps=5)
    assert c.advance(0.025) == 2
    assert c.alpha == pytest.approx(0.5)
    assert c.advance(0.006) == 1
    assert c.advance(1.0) == 5 and c.accumulator == 0.0
    assert c.steps == 8 and c.time == pytest.approx(0.08)


def test_game_world_imports_no_gl():
    code = ("import sys, umbra.game.level, umbra.game.world, umbra.game.agents, umbra.game.sim, umbra.game.view.session; "
            "bad = [m for m in ('moderngl', 'pygame', 'umbra.engine.gl', 'glcontext') if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr

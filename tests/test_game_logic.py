"""The fixed-timestep game logic: movement, collision, patrols, alert states, meters."""

from __future__ import annotations

import math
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
    turn_towards,
    wrap_angle,
)
from umbra.game.world.arena import Arena
from umbra.game.world.pathing import PathFinder
from umbra.game.world.player import move, push_out
from umbra.game.world.update import new_batch, step_batch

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


def _arena(tmp_path, body, **kw):
    return Arena.from_level(toml_level(tmp_path, body, **kw))


def _suspicious(b, **extra):
    """Guard 0 suspicious, standing (pause > 0), not searching: it turns, never walks."""
    G = b.guard_pos.shape[1]
    out = {"guard_state": np.full(G, SUSPICIOUS, np.int8), "guard_pause": np.full(G, 5.0),
           "guard_timer": np.zeros(G), "guard_searching": np.zeros(G, bool)}
    out.update(extra)
    return replace(b, **{k: np.asarray(v)[None] for k, v in out.items()})

# -- Found by mutation runs of the removed numpy batched step (batch.py): guards --
def test_patrol_walks_when_heading_error_equals_turn_stop(tmp_path):
    """Found by a mutation run: A patrolling guard walks once its remaining heading error is at
    most guard_turn_stop (batch.py:119 `err <= turn_stop`): start it turned away so that
    after this step's turn the error is exactly turn_stop. (40 degrees: a stop angle that
    the float error after a turn can hit exactly, found below with the step's own
    turn_towards.)"""
    A = _arena(tmp_path, guard_toml([(4.0, 2.0), (12.0, 2.0)], speed=1.5), start=(1.0, 9.0),
               tuning="see_threshold = 100.0\nclose_radius = 0.0\nguard_turn_stop = 40.0\n")
    T, dt = A.tuning, 1.0 / 60
    b = new_batch(A, [0])
    assert b.guard_heading[0, 0] == 0.0 and b.guard_progress[0, 0] == 0.0
    stop, max_step = np.radians(T.guard_turn_stop), np.radians(T.guard_turn_rate) * dt
    heads = -(stop + max_step) + np.arange(-400, 400) * 2.0 ** -53
    errs = turn_towards(heads, np.zeros(len(heads)), max_step)[1]
    assert (errs == stop).any()
    h0 = heads[np.nonzero(errs == stop)[0][0]]
    for h, walks in ((h0, True), (h0 - 1e-9, False)):
        b1 = step_batch(replace(b, guard_heading=np.array([[h]])), dt=dt)
        assert b1.guard_state[0, 0] == PATROL
        assert b1.guard_progress[0, 0] == (1.5 * dt if walks else 0.0), h


def test_standing_suspicious_guard_turns_to_its_target(tmp_path):
    """Found by a mutation run: A suspicious guard standing still turns towards its target
    (batch.py:129: atan2(dz, dx)). Target due +z, then due -x."""
    A = _arena(tmp_path, FAR_GUARD, start=(1.0, 9.0))
    for target, want in (((19.0, 4.0), math.pi / 2), ((15.0, 0.6), -math.pi)):
        b = _suspicious(new_batch(A, [0]), guard_target=[target], guard_heading=[0.0])
        p0 = b.guard_pos.copy()
        for _ in range(90):          # 1.5 s: any turn of at most 180 deg is complete
            b = step_batch(b)
        assert b.guard_state[0, 0] == SUSPICIOUS
        np.testing.assert_array_equal(b.guard_pos, p0)
        assert abs(math.remainder(b.guard_heading[0, 0] - want, 2 * math.pi)) < 1e-9


def test_suspicious_guard_sweeps_at_half_amplitude(tmp_path):
    """Found by a mutation run: Sweep amplitude targets: patrol 1, suspicious 0.5, alert 0
    (batch.py:171), ramped."""
    A = _arena(tmp_path, FAR_GUARD, start=(1.0, 9.0))
    b = _suspicious(new_batch(A, [0]), guard_sweep=[0.0], guard_target=[(19.0, 4.0)])
    b1 = step_batch(b)
    assert b1.guard_sweep[0, 0] == pytest.approx(2.0 / 60, rel=1e-12)
    for _ in range(30):
        b1 = step_batch(b1)
    assert b1.guard_state[0, 0] == SUSPICIOUS and b1.guard_sweep[0, 0] == 0.5


def test_search_leg_starts_at_the_first_waypoint(tmp_path):
    """Found by a mutation run: A suspicious guard whose path is done gets a new path to its
    target and starts it at waypoint 0 (batch.py:151), so it walks there."""
    A = _arena(tmp_path, FAR_GUARD, start=(1.0, 9.0))
    b = new_batch(A, [0])
    start = b.guard_pos[0, 0].copy()
    target = start + [-4.0, 3.0]
    b = replace(b, guard_state=np.array([[SUSPICIOUS]], np.int8), guard_pause=np.zeros((1, 1)),
                guard_timer=np.zeros((1, 1)), guard_target=target[None, None],
                guard_wp=np.zeros((1, 1), np.int64), path_len=np.zeros((1, 1), np.int64))
    b1 = step_batch(b)
    assert b1.path_len[0, 0] >= 1 and b1.guard_wp[0, 0] == 0
    for _ in range(120):
        b1 = step_batch(b1)
    # In 2 s it has walked over 1 m towards the target (investigate speed 1 m/s, less
    # the time spent turning round).
    assert A.tuning.investigate_speed == 1.0
    moved = np.linalg.norm(start - target) - np.linalg.norm(b1.guard_pos[0, 0] - target)
    assert moved > 1.0


def _sprint_probe(A, start):
    """Where a sprinting player (+x) is after one step, and the inputs."""
    inp = np.array([[1.0, 0.0, 1.0, 0.0]])
    b = replace(new_batch(A, [0]), player_pos=np.array([start], float))
    return step_batch(b, inp).player_pos[0], inp


def test_noise_radius_boundary_is_inclusive(tmp_path):
    """Found by a mutation run: A guard exactly noise_radius (6 m) from the sprinting player
    hears it; a hair farther does not (batch.py:186 `<=`)."""
    A = _arena(tmp_path, FAR_GUARD, start=(1.0, 9.0))
    p1, inp = _sprint_probe(A, (10.0, 2.0))
    assert p1[1] == 2.0
    for gz, want in ((8.0, True), (np.nextafter(8.0, 9.0), False)):
        b = replace(new_batch(A, [0]), player_pos=np.array([[10.0, 2.0]]))
        b = _suspicious(b, guard_pos=[(p1[0], gz)], guard_target=[(p1[0], gz + 0.5)])
        b1 = step_batch(b, inp)
        np.testing.assert_array_equal(b1.player_pos[0], p1)
        assert b1.player_noise[0]
        assert np.hypot(*(b1.guard_pos[0, 0] - p1)) == (6.0 if want else np.hypot(0, gz - 2.0))
        assert bool(b1.guard_heard[0, 0]) is want, gz


def test_repath_compares_the_path_end_with_the_new_target(tmp_path):
    """Found by a mutation run: A suspicious guard walking a path whose END is within 1 m of
    the new target keeps its path (batch.py:209: the end is path_pts[n - 1]); the second-to-
    last point is farther than 1 m, so it must not be the one compared."""
    A = _arena(tmp_path, FAR_GUARD, start=(1.0, 9.0))
    p1, inp = _sprint_probe(A, (10.0, 5.0))
    g = np.array([10.0, 8.5])
    path = np.array([[10.0, 8.0], [10.0, 7.0], [10.0, 5.3]])
    assert np.linalg.norm(path[-1] - p1) < 1.0 < np.linalg.norm(path[-2] - p1)
    b = replace(new_batch(A, [0]), player_pos=np.array([[10.0, 5.0]]))
    b = replace(b, guard_state=np.array([[SUSPICIOUS]], np.int8), guard_pause=np.zeros((1, 1)),
                guard_timer=np.zeros((1, 1)), guard_pos=g[None, None],
                guard_heading=np.array([[-math.pi / 2]]), guard_target=path[-1][None, None],
                guard_wp=np.zeros((1, 1), np.int64), path_pts=path[None, None],
                path_len=np.array([[3]], np.int64))
    b1 = step_batch(b, inp)
    assert b1.guard_heard[0, 0] and b1.guard_state[0, 0] == SUSPICIOUS
    np.testing.assert_array_equal(b1.guard_target[0, 0], p1)
    assert b1.path_len[0, 0] == 3
    np.testing.assert_array_equal(b1.path_pts[0, 0, :3], path)
    # The same guard with its path ending 2 m from the player does get a new one.
    far = path.copy()
    far[-1] = [10.0, 7.5]
    b2 = step_batch(replace(b, path_pts=far[None, None]), inp)
    assert not (b2.path_len[0, 0] == 3 and np.array_equal(b2.path_pts[0, 0, :3], far))


def test_give_up_on_the_route_walks_back_to_the_route_point(tmp_path):
    """Found by a mutation run: A guard giving up its search while already standing on the
    nearest route point (an empty path) still gets the one-point path back to it
    (batch.py:222)."""
    A = _arena(tmp_path, guard_toml([(4.0, 2.0), (12.0, 2.0)], speed=1.0), start=(1.0, 9.0),
               tuning="see_threshold = 100.0\nclose_radius = 0.0\n")
    b = new_batch(A, [0])
    b = _suspicious(b, guard_pos=[(8.0, 2.0)], guard_timer=[A.tuning.search_time + 1.0],
                    guard_target=[(8.0, 5.0)])
    b1 = step_batch(b)
    assert b1.guard_state[0, 0] == RETURNING
    assert b1.path_len[0, 0] == 1
    np.testing.assert_array_equal(b1.path_pts[0, 0, 0], [8.0, 2.0])
    assert b1.guard_progress[0, 0] == 4.0


def test_update_meters_by_value_for_each_kind_of_guard():
    """Found by a mutation run: The documented update: perceiving guards gain rate * gain * dt (gain =
    suspicious_gain for suspicious ones), unperceiving calm ones drain decay_rate * dt,
    unperceiving suspicious ones hold; clipped to [0, alert_at]."""
    from umbra.game.level import Tuning
    from umbra.game.world.detection import update_meters

    T = Tuning(suspicious_gain=3.0, decay_rate=0.5, alert_at=1.0)
    meter = np.array([0.2, 0.2, 0.6, 0.6, 0.95, 0.01])
    perceived = np.array([True, True, False, False, True, False])
    suspicious = np.array([False, True, False, True, True, False])
    rate = np.array([0.4, 0.4, 0.4, 0.4, 0.4, 0.4])
    out = update_meters(meter, perceived, rate, 0.1, T, suspicious)
    expected = [0.2 + 0.04, 0.2 + 0.04 * 3.0, 0.6 - 0.05, 0.6, 1.0, 0.0]
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(update_meters(meter, perceived, rate, 0.1, T),   # none suspicious
                               [0.24, 0.24, 0.55, 0.55, 0.99, 0.0], rtol=0, atol=1e-12)


# -- Found by mutation runs of the removed numpy batched step (batch.py), more --
def test_sprinting_is_noisy_above_half_the_walking_speed(tmp_path):
    """Found by a mutation run: Noise: sprint stance and a speed over 0.5 * walk_speed
    (batch.py:104). Half stick deflections give 0.4 * 4.5 = 1.8 m/s (noisy) and 0.25 * 4.5 =
    1.125 m/s (quiet)."""
    A = _arena(tmp_path, FAR_GUARD, start=(10.0, 5.0))
    T = A.tuning
    assert (T.walk_speed, T.sprint_speed) == (2.5, 4.5)
    for stick, noisy in ((0.4, True), (0.25, False), (1.0, True)):
        b1 = step_batch(new_batch(A, [0]), np.array([[stick, 0.0, 1.0, 0.0]]))
        assert b1.player_vel[0, 0] == pytest.approx(stick * T.sprint_speed, rel=1e-12)
        assert bool(b1.player_noise[0]) is noisy, stick
    # Walking at full speed (2.5 m/s) is quiet.
    assert not step_batch(new_batch(A, [0]), np.array([[1.0, 0.0, 0.0, 0.0]])).player_noise[0]


def test_standing_guard_turns_only_to_a_target_over_a_micrometre_away(tmp_path):
    """Found by a mutation run: A standing suspicious guard turns to its target only when it is
    more than 1e-6 m away on the floor (batch.py:128 `> 1e-6`): at exactly 1e-6 m it keeps
    its heading."""
    A = _arena(tmp_path, FAR_GUARD, start=(1.0, 9.0))
    # 1.5e-6 m turns: the threshold is 1e-6, not some other micrometre-sized number.
    for tx, turns in ((2e-6, False), (2.5e-6, True)):
        b = _suspicious(new_batch(A, [0]), guard_pos=[(1e-6, 5.0)], guard_target=[(tx, 5.0)],
                        guard_heading=[-math.pi / 2])
        gap = b.guard_target[0, 0, 0] - b.guard_pos[0, 0, 0]
        assert gap == 1e-6 if not turns else gap > 1e-6
        b1 = step_batch(b)
        assert b1.guard_state[0, 0] == SUSPICIOUS
        step = math.radians(A.tuning.guard_turn_rate) / 60
        want = -math.pi / 2 + (step if turns else 0.0)
        assert b1.guard_heading[0, 0] == pytest.approx(want, rel=0, abs=1e-12), tx


def test_pause_at_the_search_spot_is_drawn_from_half_to_one_and_a_half_seconds(tmp_path):
    """Found by a mutation run: A suspicious guard reaching the end of its path stands for
    uniform(0.5, 1.5) s drawn from its world's generator (batch.py:155); the path is
    cleared."""
    A = _arena(tmp_path, FAR_GUARD, start=(1.0, 9.0))
    pauses = []
    for seed in range(8):
        b = new_batch(A, [seed])
        here = b.guard_pos[0, 0].copy()
        b = replace(b, guard_state=np.array([[SUSPICIOUS]], np.int8), guard_pause=np.zeros((1, 1)),
                    guard_timer=np.zeros((1, 1)), guard_target=here[None, None],
                    guard_wp=np.ones((1, 1), np.int64), path_pts=np.tile(here, (1, 1, 2, 1)),
                    path_len=np.ones((1, 1), np.int64))
        g = np.random.Generator(np.random.PCG64())
        g.bit_generator.state = b.rng_state[0]
        want = g.uniform(0.5, 1.5)
        b1 = step_batch(b)
        assert b1.guard_state[0, 0] == SUSPICIOUS and b1.path_len[0, 0] == 0
        assert b1.guard_pause[0, 0] == want, seed
        pauses.append(want)
    assert min(pauses) < 1.0 < max(pauses)


def test_hearing_the_player_restarts_a_suspicious_guards_search_timer(tmp_path):
    """Found by a mutation run: A refreshed stimulus resets the search timer to 0
    (batch.py:196)."""
    A = _arena(tmp_path, FAR_GUARD, start=(1.0, 9.0))
    p1, inp = _sprint_probe(A, (10.0, 2.0))
    b = replace(new_batch(A, [0]), player_pos=np.array([[10.0, 2.0]]))
    b = _suspicious(b, guard_pos=[(p1[0], 5.0)], guard_target=[(p1[0], 5.5)],
                    guard_timer=[3.0], guard_searching=[True])
    b1 = step_batch(b, inp)
    assert b1.guard_heard[0, 0] and b1.guard_state[0, 0] == SUSPICIOUS
    assert b1.guard_timer[0, 0] == 0.0
    np.testing.assert_array_equal(b1.guard_target[0, 0], p1)
    # Unheard (walking, quiet), the searching guard's timer runs on by dt.
    b2 = step_batch(b, np.array([[1.0, 0.0, 0.0, 0.0]]))
    assert not b2.guard_heard[0, 0]
    assert b2.guard_timer[0, 0] == pytest.approx(3.0 + 1.0 / 60, rel=1e-12)


def test_standing_on_the_exit_zones_edge_escapes(tmp_path):
    """Found by a mutation run: The exit zone is closed on both sides (batch.py:228 `ppos <=
    ex_hi`): a player standing exactly on its max corner or its min corner escapes; a hair
    outside does not."""
    from umbra.game.world.batch import ESCAPED, PLAYING

    A = _arena(tmp_path, FAR_GUARD, start=(1.0, 9.0), exit_=((15.0, 5.0), (17.0, 7.0)))
    for xz, want in (((17.0, 7.0), ESCAPED), ((15.0, 5.0), ESCAPED), ((17.0, 6.0), ESCAPED),
                     ((np.nextafter(17.0, 18.0), 6.0), PLAYING), ((16.0, np.nextafter(7.0, 8.0)), PLAYING)):
        b = replace(new_batch(A, [0]), player_pos=np.array([xz], float))
        b1 = step_batch(b)
        np.testing.assert_array_equal(b1.player_pos[0], xz)
        assert b1.status[0] == want, xz

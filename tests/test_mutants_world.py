"""Behaviour that surviving mutants of tools/mutation.py showed to be untested (world side).

Each test pins one rule of docs/gameplay.md (or of the step's own docstrings) by value:
the close-range rule's floor distance and its line of sight to the body centre, the
meter's distance falloff in the batched perception, single-body shadows, the noise and
close-radius boundaries, the patrol's turn-stop boundary, a suspicious guard's turn,
sweep and paths, and the give-up path. Small levels, a few steps each.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from test_game_support import guard_toml, toml_level

from umbra.engine.cone import Spotlight, exposure
from umbra.engine.occlusion import Occluders
from umbra.game.level.tuning import Tuning
from umbra.game.world import detection
from umbra.game.world.arena import Arena
from umbra.game.world.bodies import guard_bodies
from umbra.game.world.guards import PATROL, RETURNING, SUSPICIOUS, turn_towards
from umbra.game.world.lights import level_lights, sweep_yaws
from umbra.game.world.update import new_batch, step_batch

class _Sight:
    """The batched lights and perception these tests were written against (the numpy
    batched step, since removed), through the reference's per-world functions."""

    def __init__(self, A):
        self.A, self.G, self.n_lamps = A, A.n_guards, len(A.level.lamps)

    def sweep_yaws(self, time, amp):
        return np.array([sweep_yaws(self.A.level, t, a) for t, a in zip(time, amp)])

    def guard_lights(self, pos, heading, yaw):
        spots = [level_lights(self.A.level, p, h, 0.0, y)[self.n_lamps:]
                 for p, h, y in zip(pos, heading, yaw)]
        return (np.array([[s.position for s in w] for w in spots]),
                np.array([[s.direction for s in w] for w in spots]),
                np.array([[s.basis() for s in w] for w in spots]))

    def _spots(self, apex, axis):
        return [Spotlight(position=p, direction=d, outer_angle=g.light.outer_angle,
                          inner_angle=g.light.inner_angle, range=g.light.range,
                          intensity=g.light.intensity)
                for p, d, g in zip(apex, axis, self.A.level.guards)]

    def exposure(self, points, apex, basis, guard_pos):
        lamps = [lamp.light for lamp in self.A.level.lamps]
        return np.array([detection.point_exposure(
            self.A.occluders, lamps + self._spots(a, r[:, 2]), p, self.A.level.ambient,
            guard_bodies(gp)) for p, a, r, gp in zip(points, apex, basis, guard_pos)])

    def perceive(self, apex, axis, guard_pos, player_xz, points, e, visibility):
        T = self.A.tuning
        out = [detection.perceive(
            self.A.occluders, self._spots(a, x), np.column_stack(
                [gp[:, 0], np.full(len(gp), T.guard_eye_height), gp[:, 1]]), gp, pxz, p, ee, T,
            stance_visibility=v, bodies=guard_bodies(gp))[1:]
            for a, x, gp, pxz, p, ee, v in zip(apex, axis, guard_pos, player_xz, points, e,
                                               visibility)]
        return np.array([o[0] for o in out]), np.array([o[1] for o in out])


sight_of = _Sight


# A guard far away in a corner facing the wall (its light cannot reach the middle).
FAR_GUARD = guard_toml([(19.0, 0.6), (19.2, 0.6)], speed=0.01)
NO_OCC = Occluders(np.zeros((0, 3)), np.zeros((0, 3)))


def _arena(tmp_path, body, **kw):
    return Arena.from_level(toml_level(tmp_path, body, **kw))


def _suspicious(b, **extra):
    """Guard 0 suspicious, standing (pause > 0), not searching: it turns, never walks."""
    G = b.guard_pos.shape[1]
    out = {"guard_state": np.full(G, SUSPICIOUS, np.int8), "guard_pause": np.full(G, 5.0),
           "guard_timer": np.zeros(G), "guard_searching": np.zeros(G, bool)}
    out.update(extra)
    return replace(b, **{k: np.asarray(v)[None] for k, v in out.items()})


def _dark_points(x, z):
    return np.array([[x, 0.0, z], [x, 0.85, z], [x, 1.6, z]])


def _guard_light_facing(eye, direction):
    return Spotlight(position=eye, direction=direction, outer_angle=math.radians(25),
                     inner_angle=math.radians(15), range=20.0, intensity=10.0)


def _perceive_dark(guard_xz, player_xz, pts, occ=NO_OCC, tuning=None):
    """detection.perceive for one guard facing -x, the player (at +x) in the dark."""
    T = tuning or Tuning()
    eye = np.array([guard_xz[0], T.guard_eye_height, guard_xz[1]])
    light = _guard_light_facing(eye, [-1.0, 0.0, 0.0])
    return detection.perceive(occ, [light], eye[None], np.asarray(guard_xz, float)[None],
                              np.asarray(player_xz, float), pts, np.zeros(len(pts)), T)


# -- detection.py -------------------------------------------------------------------------
def test_one_guard_body_shadows_a_lamp():
    # A lamp straight above the point, one guard body in between: only ambient remains.
    # (detection.py:81, `len(bodies[0]) == 0` -> `== 1` would drop a lone body.)
    lamp = Spotlight(position=[0.0, 4.0, 0.0], direction=[0.0, -1.0, 0.0],
                     outer_angle=math.radians(40), inner_angle=math.radians(30), range=8.0,
                     intensity=10.0)
    guard_lamp = Spotlight(position=[30.0, 1.0, 0.0], direction=[1.0, 0.0, 0.0],
                           outer_angle=math.radians(20), inner_angle=math.radians(10), range=5.0,
                           intensity=10.0)
    pts = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    body = (np.array([[-0.3, 1.0, -0.3]]), np.array([[0.3, 2.0, 0.3]]))
    e = detection.point_exposure(NO_OCC, [lamp, guard_lamp], pts, 0.05, bodies=body)
    assert e[0] == 0.05                                    # under the body: shadowed
    assert e[1] == pytest.approx(0.05 + exposure(lamp, pts[1:])[0], rel=1e-12)
    assert e[1] > 0.06
    # With no bodies the same point is lit.
    assert detection.point_exposure(NO_OCC, [lamp, guard_lamp], pts[:1], 0.05)[0] > 0.5


def test_mismatched_body_arrays_are_rejected():
    # bodies = (box_min, box_max) must have matching shapes (detection.py:81 `bodies[0]`).
    lamp = Spotlight(position=[0.0, 4.0, 0.0], direction=[0.0, -1.0, 0.0],
                     outer_angle=math.radians(40), inner_angle=math.radians(30), range=8.0,
                     intensity=10.0)
    with pytest.raises(ValueError, match="differ"):
        detection.point_exposure(NO_OCC, [lamp, lamp], np.zeros((1, 3)), 0.05,
                                 bodies=(np.zeros((1, 3)), np.zeros((0, 3))))


def test_no_guards_give_empty_results_of_the_right_shapes():
    # detection.py:197: (0, P), (0,), (0,).
    seen, perceived, rate = detection.perceive(NO_OCC, [], np.zeros((0, 3)), np.zeros((0, 2)),
                                               np.zeros(2), _dark_points(1.0, 1.0), np.zeros(3),
                                               Tuning())
    assert seen.shape == (0, 3) and perceived.shape == (0,) and rate.shape == (0,)


def test_close_rule_with_a_single_sample_point():
    # One sample point is the centre (detection.py:203 index min(1, P - 1) = 0).
    seen, perceived, rate = _perceive_dark((10.0, 10.0), (10.5, 10.0), [[10.5, 0.85, 10.0]])
    assert perceived[0] and not seen.any() and rate[0] > 0


def test_close_rule_uses_floor_distance_away_from_the_origin():
    # Guard at (10, 10), player 0.6 m away in the dark: within close_radius (1 m).
    # (detection.py:204: guard_xz - player_xz, not +.)
    seen, perceived, rate = _perceive_dark((10.0, 10.0), (10.6, 10.0), _dark_points(10.6, 10.0))
    assert not seen.any() and perceived[0]
    seen, perceived, rate = _perceive_dark((10.0, 10.0), (11.2, 10.0), _dark_points(11.2, 10.0))
    assert not perceived[0] and rate[0] == 0.0


# Thin boxes between the eye (10, 1.7, 10) and the player at x = 10.6: one crosses only the
# eye-to-centre segment, one only the eye-to-head segment.
_CENTRE_WALL = Occluders([[10.3, 1.0, 9.5]], [[10.4, 1.4, 10.5]])
_HEAD_WALL = Occluders([[10.3, 1.5, 9.5]], [[10.4, 1.9, 10.5]])


@pytest.mark.parametrize("n_points", [2, 3])
def test_close_rule_needs_sight_of_the_centre(n_points):
    # "the player's centre is within close_radius ... and in line of sight" (detection.py:205:
    # the centre is points[1]; not points[2], not points[0]).
    pts = _dark_points(10.6, 10.0)[:n_points]
    _, perceived, _ = _perceive_dark((10.0, 10.0), (10.6, 10.0), pts, occ=_CENTRE_WALL)
    assert not perceived[0]
    los = detection.line_of_sight(_CENTRE_WALL, [[10.0, 1.7, 10.0]], pts)[0]
    assert not los[1] and los[0] and los[-1 if n_points == 3 else 0]
    # Centre visible, head (or nothing else) hidden: the rule fires.
    _, perceived, rate = _perceive_dark((10.0, 10.0), (10.6, 10.0), pts, occ=_HEAD_WALL)
    assert perceived[0] and rate[0] > 0


# -- batch_sight.py -----------------------------------------------------------------------
def _sight_setup(tmp_path, guard_xz=(5.0, 5.0), heading=0.0, pitch=0.0):
    A = _arena(tmp_path, guard_toml([guard_xz, (guard_xz[0] + 0.001, guard_xz[1])], speed=0.0001,
                                    pitch=pitch, rng=30.0),
               world=(40.0, 10.0), exit_=((38.5, 8.5), (39.8, 9.8)))
    S = sight_of(A)
    pos = np.array([[guard_xz]], float)
    apex, axis, _ = S.guard_lights(pos, np.array([[heading]]), np.zeros((1, 1)))
    return A, S, pos, apex, axis


def _body_points(x, z):
    return _dark_points(x, z)[None]       # (1, 3, 3)


def test_batched_rate_falls_off_as_documented(tmp_path):
    # d meter/dt = fill_rate * stance * L / (1 + (d / falloff_distance)^2) (docs/gameplay.md),
    # here in the batched perception (batch_sight.py:262, 265), at several distances.
    from test_gaps_detection import documented_rate

    f = documented_rate()
    A, S, pos, apex, axis = _sight_setup(tmp_path)
    T = A.tuning
    checked = 0
    for dist in (2.0, 5.0, T.falloff_distance, 11.0):
        for above in (0.25, 0.5, 2.0):
            x = 5.0 + dist
            pts = _body_points(x, 5.0)
            e = np.full((1, 3), T.see_threshold + above)
            perceived, rate = S.perceive(apex, axis, pos, np.array([[x, 5.0]]), pts, e,
                                         np.array([T.walk_visibility]))
            assert perceived[0, 0]
            d = float(np.linalg.norm(np.array([5.0, T.guard_eye_height, 5.0]) - pts[0, 1]))
            want = f(T, T.see_threshold + above, d, T.walk_visibility)
            assert rate[0, 0] == pytest.approx(want, rel=1e-12), (dist, above)
            checked += 1
    assert checked == 12
    # At the falloff distance the rate is half the near rate (the page: "halves at").
    assert f(T, T.see_threshold + 2.0, T.falloff_distance, 1.0) == pytest.approx(T.fill_rate / 2)


def test_batched_close_radius_boundary_is_inclusive(tmp_path):
    # Exactly close_radius on the floor counts (batch_sight.py:249 `<=`); just beyond does not.
    A, S, pos, apex, axis = _sight_setup(tmp_path, heading=math.pi)  # facing away (-x)
    T = A.tuning
    assert T.close_radius == 1.0
    for x, want in ((6.0, True), (np.nextafter(6.0, 7.0), False)):
        perceived, rate = S.perceive(apex, axis, pos, np.array([[x, 5.0]]), _body_points(x, 5.0),
                                     np.zeros((1, 3)), np.array([1.0]))
        assert bool(perceived[0, 0]) is want, x
        assert bool(rate[0, 0] > 0) is want
    # And the reference perception agrees at the boundary.
    _, per, _ = _perceive_dark((5.0, 5.0), (6.0, 5.0), _dark_points(6.0, 5.0), tuning=T)
    assert per[0]


def test_lamp_reaching_only_the_head_lights_it(tmp_path):
    # A short lamp (range 2.1 m) 1.5 m from the player's column, 3 m up, aimed at the head:
    # the head is within range (2.05 m), the feet and centre are not. The batched exposure
    # must give the head the lamp's exposure (batch_sight.py:180: the range prefilter uses
    # the floor distance x^2 + z^2 of the column).
    lamp = """
[[lamp]]
name = "short"
position = [6.5, 3.0, 5.0]
direction = [-1.5, -1.4, 0.0]
outer_angle = 30.0
inner_angle = 20.0
range = 2.1
intensity = 20.0
"""
    lv = toml_level(tmp_path, FAR_GUARD + lamp, start=(5.0, 5.0))
    A = Arena.from_level(lv)
    b = step_batch(new_batch(A, [0]))
    assert b.player_pos[0].tolist() == [5.0, 5.0]
    w = b.world(0)
    pts = w.sample_points()
    want = lv.ambient + exposure(lv.lamps[0].light, pts)
    assert want[2] > lv.ambient + 0.01 and want[0] == want[1] == lv.ambient
    np.testing.assert_allclose(b.point_exposure[0], want, rtol=1e-12, atol=0)


# -- batch.py -----------------------------------------------------------------------------
def test_patrol_walks_when_heading_error_equals_turn_stop(tmp_path):
    # A patrolling guard walks once its remaining heading error is at most guard_turn_stop
    # (batch.py:119 `err <= turn_stop`): start it turned away so that after this step's
    # turn the error is exactly turn_stop. (40 degrees: a stop angle that the float error
    # after a turn can hit exactly, found below with the step's own turn_towards.)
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
    # A suspicious guard standing still turns towards its target (batch.py:129:
    # atan2(dz, dx)). Target due +z, then due -x.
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
    # Sweep amplitude targets: patrol 1, suspicious 0.5, alert 0 (batch.py:171), ramped.
    A = _arena(tmp_path, FAR_GUARD, start=(1.0, 9.0))
    b = _suspicious(new_batch(A, [0]), guard_sweep=[0.0], guard_target=[(19.0, 4.0)])
    b1 = step_batch(b)
    assert b1.guard_sweep[0, 0] == pytest.approx(2.0 / 60, rel=1e-12)
    for _ in range(30):
        b1 = step_batch(b1)
    assert b1.guard_state[0, 0] == SUSPICIOUS and b1.guard_sweep[0, 0] == 0.5


def test_search_leg_starts_at_the_first_waypoint(tmp_path):
    # A suspicious guard whose path is done gets a new path to its target and starts it
    # at waypoint 0 (batch.py:151), so it walks there.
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
    # A guard exactly noise_radius (6 m) from the sprinting player hears it; a hair farther
    # does not (batch.py:186 `<=`).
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
    # A suspicious guard walking a path whose END is within 1 m of the new target keeps
    # its path (batch.py:209: the end is path_pts[n - 1]); the second-to-last point is
    # farther than 1 m, so it must not be the one compared.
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
    # A guard giving up its search while already standing on the nearest route point
    # (an empty path) still gets the one-point path back to it (batch.py:222).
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
    """The documented update: perceiving guards gain rate * gain * dt (gain =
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


# -- batch_sight.py, more ------------------------------------------------------------------
def test_batched_sweep_of_a_guard_with_a_short_period(tmp_path):
    # A sweep period under 1 s still sweeps (batch_sight.py:55 `sweep_period > 0`): the
    # batched offsets equal lights.sweep_offset's sine (phase 0.37 per guard index).
    from umbra.game.world.lights import sweep_offset

    g = guard_toml([(19.0, 0.6), (19.2, 0.6)], speed=0.01, sweep=30.0).replace(
        "sweep_period = 4.0", "sweep_period = 0.5")
    A = _arena(tmp_path, g, start=(1.0, 9.0))
    S = sight_of(A)
    light = A.level.guards[0].light
    assert light.sweep_period == 0.5 and light.sweep_angle == pytest.approx(math.radians(30.0))
    times = np.array([0.0, 0.1, 0.2, 0.3])
    got = S.sweep_yaws(times, np.full((4, 1), 0.5))
    want = [0.5 * sweep_offset(light, t, 0.0) for t in times]
    np.testing.assert_allclose(got[:, 0], want, rtol=1e-12, atol=1e-15)
    assert abs(got[1, 0]) > 0.2          # 0.1 s in: 0.5 * 30 deg * sin(0.4 pi)


def test_batched_sweep_of_exactly_one_radian(tmp_path):
    # Any non-zero amplitude sweeps, 1 rad included (batch_sight.py:55 `sweep_angle != 0`).
    g = guard_toml([(19.0, 0.6), (19.2, 0.6)], speed=0.01, sweep=math.degrees(1.0))
    A = _arena(tmp_path, g, start=(1.0, 9.0))
    assert A.level.guards[0].light.sweep_angle == 1.0
    got = sight_of(A).sweep_yaws(np.array([1.0]), np.ones((1, 1)))
    assert got[0, 0] == pytest.approx(math.sin(2 * math.pi * 0.25), rel=1e-12)   # 1 s of 4 s


def _horizontal_lamp_level(tmp_path):
    lamp = """
[[lamp]]
name = "level"
position = [5.0, 3.0, 5.0]
direction = [1.0, 0.0, 0.0]
outer_angle = 30.0
inner_angle = 20.0
range = 4.0
intensity = 20.0
"""
    return toml_level(tmp_path, FAR_GUARD + lamp, start=(1.0, 9.0), ambient=0.0)


def test_batched_exposure_keeps_a_lamp_reaching_just_inside_its_range(tmp_path):
    # A point on the lamp's axis 2e-9 m inside its 4 m range still gets its (tiny but
    # positive) exposure: the range prefilter's margin widens the range, never narrows it
    # (batch_sight.py:74 `range * (1 + 1e-9) + 1e-9`).
    lv = _horizontal_lamp_level(tmp_path)
    A = Arena.from_level(lv)
    S = sight_of(A)
    pos = np.array([[[19.0, 0.6]]])
    apex, axis, basis = S.guard_lights(pos, np.array([[math.pi]]), np.zeros((1, 1)))
    for x in (9.0 - 2e-9, 8.0, 7.0):
        pts = np.array([[[x, 3.0, 5.0]]])
        want = exposure(lv.lamps[0].light, pts[0])[0]
        assert want > 0, x
        got = S.exposure(pts, apex, basis, pos)[0, 0]
        assert got == pytest.approx(want, rel=1e-9, abs=0.0), x
    # Beyond the range nothing.
    assert S.exposure(np.array([[[9.0 + 2e-9, 3.0, 5.0]]]), apex, basis, pos)[0, 0] == 0.0


def test_batched_lamp_is_shadowed_by_the_second_guards_body(tmp_path):
    # A level lamp lights the floor point past guard 1's body only when the body is out of
    # the way: lamps ignore no body (batch_sight.py:187 skip -1 for lamps, not guard 1's).
    lamp = """
[[lamp]]
name = "level"
position = [4.0, 3.0, 5.0]
direction = [1.0, -1.5, 0.0]
outer_angle = 40.0
inner_angle = 30.0
range = 8.0
intensity = 20.0
"""
    guards = FAR_GUARD + guard_toml([(19.0, 9.4), (19.2, 9.4)], speed=0.01, name="g1")
    lv = toml_level(tmp_path, guards + lamp, start=(1.0, 9.0), ambient=0.05)
    A = Arena.from_level(lv)
    S = sight_of(A)
    assert S.G == 2 and S.n_lamps == 1
    pts = np.array([[[6.0, 0.0, 5.0]]])
    lit = lv.ambient + exposure(lv.lamps[0].light, pts[0])[0]
    assert lit > lv.ambient + 0.1
    heading = np.array([[math.pi, math.pi]])        # both face -x, away from the point
    for body_xz, want in (((5.0, 5.0), lv.ambient), ((5.0, 8.0), lit)):
        pos = np.array([[[19.0, 0.6], body_xz]])
        apex, axis, basis = S.guard_lights(pos, heading, np.zeros((1, 2)))
        got = S.exposure(pts, apex, basis, pos)[0, 0]
        assert got == pytest.approx(want, rel=1e-12), body_xz


def test_batched_rate_is_zero_for_a_guard_in_range_that_does_not_perceive(tmp_path):
    # Two worlds, one guard each, the player lit 4 m away: in front of the guard in world
    # 0 (perceived, rate > 0), behind it in world 1 (within sight distance, so looked at,
    # but not perceived: rate exactly 0, batch_sight.py:269).
    A, S, _, _, _ = _sight_setup(tmp_path)
    T = A.tuning
    pos = np.array([[[5.0, 5.0]], [[5.0, 5.0]]])
    apex, axis, _ = S.guard_lights(pos, np.zeros((2, 1)), np.zeros((2, 1)))
    player = np.array([[9.0, 5.0], [1.0, 5.0]])
    pts = np.concatenate([_body_points(9.0, 5.0), _body_points(1.0, 5.0)])
    e = np.full((2, 3), T.see_threshold + 1.0)
    perceived, rate = S.perceive(apex, axis, pos, player, pts, e, np.ones(2))
    assert perceived.tolist() == [[True], [False]]
    assert rate[0, 0] > 0 and rate[1, 0] == 0.0


# -- batch.py, more ------------------------------------------------------------------------
def test_sprinting_is_noisy_above_half_the_walking_speed(tmp_path):
    # Noise: sprint stance and a speed over 0.5 * walk_speed (batch.py:104). Half stick
    # deflections give 0.4 * 4.5 = 1.8 m/s (noisy) and 0.25 * 4.5 = 1.125 m/s (quiet).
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
    # A standing suspicious guard turns to its target only when it is more than 1e-6 m
    # away on the floor (batch.py:128 `> 1e-6`): at exactly 1e-6 m it keeps its heading.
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
    # A suspicious guard reaching the end of its path stands for uniform(0.5, 1.5) s drawn
    # from its world's generator (batch.py:155); the path is cleared.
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
    # A refreshed stimulus resets the search timer to 0 (batch.py:196).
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
    # The exit zone is closed on both sides (batch.py:228 `ppos <= ex_hi`): a player
    # standing exactly on its max corner or its min corner escapes; a hair outside does not.
    from umbra.game.world.batch import ESCAPED, PLAYING

    A = _arena(tmp_path, FAR_GUARD, start=(1.0, 9.0), exit_=((15.0, 5.0), (17.0, 7.0)))
    for xz, want in (((17.0, 7.0), ESCAPED), ((15.0, 5.0), ESCAPED), ((17.0, 6.0), ESCAPED),
                     ((np.nextafter(17.0, 18.0), 6.0), PLAYING), ((16.0, np.nextafter(7.0, 8.0)), PLAYING)):
        b = replace(new_batch(A, [0]), player_pos=np.array([xz], float))
        b1 = step_batch(b)
        np.testing.assert_array_equal(b1.player_pos[0], xz)
        assert b1.status[0] == want, xz


def test_line_of_sight_rejects_body_arrays_of_different_lengths():
    # bodies = (box_min, box_max): one body's min without its max is an error, not "no
    # bodies" (detection.py:155 tests len(bodies[0]), the mins).
    with pytest.raises(ValueError, match="differ"):
        detection.line_of_sight(NO_OCC, [[0.0, 1.7, 0.0]], [[3.0, 1.0, 0.0]],
                                bodies=(np.zeros((1, 3)), np.zeros((0, 3))))

"""Detection agrees with a direct computation from umbra.engine.cone and umbra.engine.occlusion."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from test_game_support import box_toml, guard_toml, toml_level

from umbra.engine.cone import exposure
from umbra.engine.occlusion import Occluders, visibility
from umbra.game.level import load_level
from umbra.game.world import Inputs, new_world, step
from umbra.game.world.bodies import guard_bodies
from umbra.game.world.lights import guard_spotlight, level_solids
from umbra.paths import resolve_level
import dataclasses
import math
import re
from pathlib import Path
from umbra.engine.cone import Spotlight
from umbra.game.world import detection
from umbra.game.level.tuning import Tuning
from umbra.game.world.arena import Arena
from umbra.game.world.lights import level_lights, sweep_yaws
from umbra.game.world.update import new_batch, step_batch


def occluders_without(level, guard_pos, own):
    """Static boxes plus every guard's body but guard ``own``'s (-1: all bodies)."""
    bmin, bmax = guard_bodies(guard_pos)
    keep = np.arange(len(bmin)) != own
    return Occluders(np.vstack([level.box_min, bmin[keep]]), np.vstack([level.box_max, bmax[keep]]))


def direct_exposure(level, lights, points, guard_pos):
    """The formula of docs/gameplay.md written out longhand, one light at a time: the
    guards' bodies block every light but their own lamp."""
    total = np.full(len(points), level.ambient)
    n_lamps = len(lights) - len(guard_pos)
    for k, light in enumerate(lights):
        occ = occluders_without(level, guard_pos, k - n_lamps)
        total += exposure(light, points) * visibility(occ, light, points)
    return total


def carried(level, w, i):
    g = level.guards[i]
    return guard_spotlight(g.light, w.guard_pos[i], w.guard_heading[i], w.guard_yaw[i],
                           solids=level_solids(level), eye_height=level.tuning.guard_eye_height)


@pytest.fixture(scope="module")
def warehouse():
    return load_level(resolve_level("warehouse"))


def test_light_meter_is_the_direct_exposure(warehouse):
    w = new_world(warehouse, seed=3)
    rng = np.random.default_rng(0)
    checked_lit = 0
    for _ in range(40):
        # Teleport the player to random spots (walls ignored: exposure is pointwise).
        p = rng.uniform(warehouse.world_min + 0.5, warehouse.world_max - 0.5)
        w = step(replace(w, player_pos=p), Inputs(sneak=bool(rng.integers(2))))
        if w.status != "playing":
            w = new_world(warehouse, seed=3)
            continue
        pts = w.sample_points()
        # Lights rebuilt here from the state, through the one guard-pose -> light function.
        lights = [l.light for l in warehouse.lamps] + [
            carried(warehouse, w, i) for i in range(len(warehouse.guards))]
        ref = direct_exposure(warehouse, lights, pts, w.guard_pos)
        np.testing.assert_allclose(w.point_exposure, ref, rtol=1e-12, atol=1e-12)
        assert w.exposure == pytest.approx(ref.max(), rel=1e-12)
        checked_lit += ref.max() > warehouse.ambient
    assert checked_lit >= 3  # some spots were actually in a beam


def perception_reference(level, w):
    """Guard-by-guard, point-by-point sight from the documented rules."""
    T = level.tuning
    pts = w.sample_points()
    e = w.point_exposure
    out = []
    for g, guard in enumerate(level.guards):
        occ = occluders_without(level, w.guard_pos, g)   # a guard sees past its own body
        light = carried(level, w, g)
        eye = np.array([w.guard_pos[g, 0], T.guard_eye_height, w.guard_pos[g, 1]])
        seen = False
        for k, x in enumerate(pts):
            v = x - light.position
            ang = np.arccos(np.clip(v @ light.direction / np.linalg.norm(v), -1, 1))
            in_cone = ang <= light.outer_angle + np.radians(T.peripheral_margin)
            near = np.linalg.norm(x - eye) <= T.view_distance
            los = occ.segment_visible(eye[None], x[None])[0] > 0
            seen |= bool(in_cone and near and los and e[k] > T.see_threshold)
        close = (np.linalg.norm(w.guard_pos[g] - w.player_pos) <= T.close_radius
                 and occ.segment_visible(eye[None], pts[1][None])[0] > 0)
        out.append(seen or close)
    return np.array(out)


def test_perception_matches_rules(tmp_path):
    # One guard with a wall in the middle of its field, a lamp elsewhere.
    body = (guard_toml([(5.0, 5.0), (5.001, 5.0)], speed=0.0001, sweep=10.0)
            + box_toml("wall", (8.0, 0, 5.5), (8.3, 2.5, 8.0))
            + """
[[lamp]]
name = "lamp"
position = [14.0, 3.0, 5.0]
direction = [0.0, -1.0, 0.0]
outer_angle = 40.0
inner_angle = 30.0
range = 6.0
intensity = 10.0
""")
    lv = toml_level(tmp_path, body, start=(1.0, 9.0), tuning="alert_at = 1000.0\nsuspicious_at = 999.0\n")
    w0 = new_world(lv)
    rng = np.random.default_rng(1)
    seen_count = 0
    for i in range(120):
        p = rng.uniform((5.2, 1.0), (16.0, 9.5))
        w = step(replace(w0, player_pos=p, time=i * 0.1), Inputs(sneak=bool(i % 3 == 0)))
        ref = perception_reference(lv, w)
        assert (w.guard_sees == ref).all(), (p, w.guard_sees, ref)
        seen_count += int(ref[0])
    assert 10 < seen_count < 110  # both outcomes exercised


# --------------------------------------------------------------------------------------
# Moved from test_gaps_detection.py, whose docstring said: The detection meter's fill
# rate is the formula docs/gameplay.md publishes, by value. The formula is read from the
# document itself (the ``d meter / dt = ...`` and ``L = ...`` lines of its Detection
# section) and evaluated with the constants of the Tuning the level uses, so the test
# follows a retune and a change of the written formula alike, and fails when the code
# and the page disagree (e.g. the light term taken as ``E`` instead of ``E -
# see_threshold``, or the saturation, falloff or stance factor dropped).
# --------------------------------------------------------------------------------------

ROOT = Path(__file__).parent.parent
GAMEPLAY = ROOT / "docs" / "gameplay.md"


def documented_rate():
    """The published fill-rate formula as a Python function of (tuning, E_seen, d, stance)."""
    text = GAMEPLAY.read_text()
    rate = re.search(r"d meter / dt = (fill_rate[^\n]*)", text)
    light = re.search(r"^\s*L = (min\([^\n]*?\))", text, re.MULTILINE)
    assert rate and light, "docs/gameplay.md lost its fill-rate formula lines"
    rate_src = rate.group(1).strip().replace("^", "**")
    light_src = light.group(1).strip()

    def f(tuning, e_seen, d, stance_visibility):
        ns = dataclasses.asdict(tuning)          # every constant the page may name
        ns.update(E_seen=e_seen, d=d, stance_visibility=stance_visibility, min=min)
        ns["L"] = eval(light_src, {"__builtins__": {}}, ns)  # our own page's formula
        return eval(rate_src, {"__builtins__": {}}, ns)

    return f


def guard_looking_along_x(eye):
    # The guard's lamp at its eye, looking along +x: points on that line are in its cone.
    return Spotlight(position=eye, direction=[1.0, 0.0, 0.0], outer_angle=math.radians(25),
                     inner_angle=math.radians(15), range=20.0, intensity=10.0)


def rate_of(tuning, e_points, dist, stance=1.0):
    """perceive()'s rate for three player points at ``dist`` m along the guard's view."""
    eye = np.array([0.0, 1.0, 0.0])
    pts = np.array([[dist, 0.9, 0.0], [dist, 1.0, 0.0], [dist, 1.1, 0.0]])
    seen, perceived, rate = detection.perceive(
        Occluders(np.zeros((0, 3)), np.zeros((0, 3))), [guard_looking_along_x(eye)],
        eye[None], np.array([[0.0, 0.0]]), np.array([dist, 0.0]), pts,
        np.asarray(e_points, float), tuning, stance_visibility=stance)
    return seen, perceived[0], rate[0]


def tunings():
    level = load_level(ROOT / "levels" / "warehouse.toml")
    t = level.tuning
    # And one far from every default, so each constant visibly enters the rate.
    return [t, replace(t, see_threshold=0.4, fill_rate=2.3, falloff_distance=5.0)]


@pytest.mark.parametrize("k", [0, 1])
def test_fill_rate_is_the_documented_formula(k):
    tuning = tunings()[k]
    f = documented_rate()
    thr = tuning.see_threshold
    checked = 0
    for dist in (2.0, 5.0, tuning.falloff_distance, 11.0):
        for above in (0.01, 0.3, 0.9, 1.0, 2.5):        # E_seen - see_threshold
            for stance in (tuning.sneak_visibility, tuning.walk_visibility, tuning.sprint_visibility):
                # The brightest perceived point decides; the others are dimmer or unlit.
                e = [thr + above, thr + above / 2, thr * 0.5]
                seen, perceived, rate = rate_of(tuning, e, dist, stance)
                assert perceived and seen[0, 0] and not seen[0, 2]
                d = math.hypot(dist, 0.0)           # eye to the centre point (same height)
                want = f(tuning, thr + above, d, stance)
                assert rate == pytest.approx(want, rel=1e-12), (dist, above, stance)
                checked += 1
    assert checked == 60


def test_fill_rate_values_spelled_out():
    """The same formula written out here, at three points the page describes."""
    t = tunings()[1]  # threshold 0.4, fill 2.3, falloff 5 m
    # Light 0.3 above the threshold, walking, at the falloff distance: half of 2.3 * 0.3.
    assert rate_of(t, [0.7, 0.0, 0.0], 5.0)[2] == pytest.approx(2.3 * 0.3 / 2, rel=1e-12)
    # Saturated light (3.0, 2.6 above the threshold) counts as 1.
    assert rate_of(t, [3.0, 0.0, 0.0], 5.0)[2] == pytest.approx(2.3 / 2, rel=1e-12)
    # Sneaking at 2.5 m: factor 1 / (1 + 0.25).
    assert rate_of(t, [0.9, 0.0, 0.0], 2.5, t.sneak_visibility)[2] == pytest.approx(
        2.3 * t.sneak_visibility * 0.5 / 1.25, rel=1e-12)


def test_at_or_below_the_threshold_nothing_fills():
    t = tunings()[1]
    for e in (t.see_threshold, t.see_threshold - 1e-9, 0.0):
        _, perceived, rate = rate_of(t, [e, e, e], 5.0)
        assert not perceived and rate == 0.0


def test_close_range_rule_uses_light_term_one():
    """Within close_radius in the dark the light factor is 1 (the page's close-range rule)."""
    t = tunings()[1]
    dist = 0.5 * t.close_radius
    _, perceived, rate = rate_of(t, [0.0, 0.0, 0.0], dist)
    d = math.hypot(dist, 0.0)
    assert perceived and rate == pytest.approx(t.fill_rate / (1 + (d / t.falloff_distance) ** 2),
                                               rel=1e-12)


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


# -- Found by mutation runs (tools/mutation.py) of detection.py: the per-world rules --
def test_one_guard_body_shadows_a_lamp():
    """Found by a mutation run: A lamp straight above the point, one guard body in between:
    only ambient remains. (detection.py:81, `len(bodies[0]) == 0` -> `== 1` would drop a
    lone body.)"""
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
    """Found by a mutation run: bodies = (box_min, box_max) must have matching shapes
    (detection.py:81 `bodies[0]`)."""
    lamp = Spotlight(position=[0.0, 4.0, 0.0], direction=[0.0, -1.0, 0.0],
                     outer_angle=math.radians(40), inner_angle=math.radians(30), range=8.0,
                     intensity=10.0)
    with pytest.raises(ValueError, match="differ"):
        detection.point_exposure(NO_OCC, [lamp, lamp], np.zeros((1, 3)), 0.05,
                                 bodies=(np.zeros((1, 3)), np.zeros((0, 3))))


def test_no_guards_give_empty_results_of_the_right_shapes():
    """Found by a mutation run: detection.py:197: (0, P), (0,), (0,)."""
    seen, perceived, rate = detection.perceive(NO_OCC, [], np.zeros((0, 3)), np.zeros((0, 2)),
                                               np.zeros(2), _dark_points(1.0, 1.0), np.zeros(3),
                                               Tuning())
    assert seen.shape == (0, 3) and perceived.shape == (0,) and rate.shape == (0,)


def test_close_rule_with_a_single_sample_point():
    """Found by a mutation run: One sample point is the centre (detection.py:203 index min(1, P
    - 1) = 0)."""
    seen, perceived, rate = _perceive_dark((10.0, 10.0), (10.5, 10.0), [[10.5, 0.85, 10.0]])
    assert perceived[0] and not seen.any() and rate[0] > 0


def test_close_rule_uses_floor_distance_away_from_the_origin():
    """Found by a mutation run: Guard at (10, 10), player 0.6 m away in the dark: within
    close_radius (1 m). (detection.py:204: guard_xz - player_xz, not +.)"""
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
    """Found by a mutation run: "the player's centre is within close_radius ... and in line of
    sight" (detection.py:205: the centre is points[1]; not points[2], not points[0])."""
    pts = _dark_points(10.6, 10.0)[:n_points]
    _, perceived, _ = _perceive_dark((10.0, 10.0), (10.6, 10.0), pts, occ=_CENTRE_WALL)
    assert not perceived[0]
    los = detection.line_of_sight(_CENTRE_WALL, [[10.0, 1.7, 10.0]], pts)[0]
    assert not los[1] and los[0] and los[-1 if n_points == 3 else 0]
    # Centre visible, head (or nothing else) hidden: the rule fires.
    _, perceived, rate = _perceive_dark((10.0, 10.0), (10.6, 10.0), pts, occ=_HEAD_WALL)
    assert perceived[0] and rate[0] > 0


# -- Found by mutation runs of the removed numpy batched sight (batch_sight.py) --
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
    """Found by a mutation run: d meter/dt = fill_rate * stance * L / (1 + (d /
    falloff_distance)^2) (docs/gameplay.md), here in the batched perception
    (batch_sight.py:262, 265), at several distances."""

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
    """Found by a mutation run: Exactly close_radius on the floor counts (batch_sight.py:249
    `<=`); just beyond does not."""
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
    """Found by a mutation run: A short lamp (range 2.1 m) 1.5 m from the player's column, 3 m
    up, aimed at the head: the head is within range (2.05 m), the feet and centre are not.
    The batched exposure must give the head the lamp's exposure (batch_sight.py:180: the
    range prefilter uses the floor distance x^2 + z^2 of the column)."""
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


# -- Found by mutation runs of the removed numpy batched sight (batch_sight.py), more --
def test_batched_sweep_of_a_guard_with_a_short_period(tmp_path):
    """Found by a mutation run: A sweep period under 1 s still sweeps (batch_sight.py:55
    `sweep_period > 0`): the batched offsets equal lights.sweep_offset's sine (phase 0.37
    per guard index)."""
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
    """Found by a mutation run: Any non-zero amplitude sweeps, 1 rad included
    (batch_sight.py:55 `sweep_angle != 0`)."""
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
    """Found by a mutation run: A point on the lamp's axis 2e-9 m inside its 4 m range still
    gets its (tiny but positive) exposure: the range prefilter's margin widens the range,
    never narrows it (batch_sight.py:74 `range * (1 + 1e-9) + 1e-9`)."""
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
    """Found by a mutation run: A level lamp lights the floor point past guard 1's body only
    when the body is out of the way: lamps ignore no body (batch_sight.py:187 skip -1 for
    lamps, not guard 1's)."""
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
    """Found by a mutation run: Two worlds, one guard each, the player lit 4 m away: in front
    of the guard in world 0 (perceived, rate > 0), behind it in world 1 (within sight
    distance, so looked at, but not perceived: rate exactly 0, batch_sight.py:269)."""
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


# -- Found by mutation runs (tools/mutation.py) of detection.py, more --
def test_line_of_sight_rejects_body_arrays_of_different_lengths():
    """Found by a mutation run: bodies = (box_min, box_max): one body's min without its max is
    an error, not "no bodies" (detection.py:155 tests len(bodies[0]), the mins)."""
    with pytest.raises(ValueError, match="differ"):
        detection.line_of_sight(NO_OCC, [[0.0, 1.7, 0.0]], [[3.0, 1.0, 0.0]],
                                bodies=(np.zeros((1, 3)), np.zeros((0, 3))))


def test_a_lamp_on_the_floor_lights_the_feet_past_a_guards_body_in_both_forms(tmp_path):
    """A guard's body is a box standing on the floor (y = 0 .. 1.8): a ray along the floor
    touches its bottom face without entering it, so a lamp on the floor lights the
    player's feet point (on the floor) past the guard, while the body shadows the centre
    and head. Both forms of the step agree. (A mutation run found the kernels' body
    bottom untested: one that reached below the floor shadowed the feet too.)"""
    lamp = """
[[lamp]]
name = "floor"
position = [3.0, 0.0, 5.0]
direction = [1.0, 0.0, 0.0]
outer_angle = 30.0
inner_angle = 20.0
range = 9.0
intensity = 20.0
"""
    # The guard between the lamp and the player, facing away from both (-x).
    lv = toml_level(tmp_path, lamp + guard_toml([(6.001, 5.0), (6.0, 5.0)], speed=0.0001),
                    start=(9.0, 5.0))
    A = Arena.from_level(lv)
    b = new_batch(A, [0])
    ref = step_batch(b, np.zeros((1, 4)), form="reference")
    fast = step_batch(b, np.zeros((1, 4)))
    feet = lv.ambient + exposure(lv.lamps[0].light, ref.world(0).sample_points()[:1])[0]
    assert feet > lv.ambient + 0.3
    assert ref.point_exposure[0].tolist() == [feet, lv.ambient, lv.ambient]
    assert fast.point_exposure.tobytes() == ref.point_exposure.tobytes()


def test_line_of_sight_of_no_eyes_or_no_points_is_an_empty_bool_array():
    """line_of_sight with no guards or no points: all False, shape (0, P) or (G, 0), of
    bool (a semantic mutation run found the empty case untested)."""
    for eyes, pts, shape in (([], [[3.0, 1.0, 0.0], [4.0, 1.0, 0.0]], (0, 2)),
                             ([[0.0, 1.7, 0.0]], [], (1, 0))):
        got = detection.line_of_sight(NO_OCC, eyes, pts)
        assert got.shape == shape and got.dtype == bool

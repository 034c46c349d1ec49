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
from umbra.engine.occlusion import Occluders
from umbra.game.world import detection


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

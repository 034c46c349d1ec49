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

"""Bodies occlude in detection exactly as they shadow on screen.

The guards' body boxes (:func:`umbra.game.world.bodies.guard_bodies`, the boxes
:func:`umbra.game.view.scene.build_frame` draws) block lamp light and other guards' sight in
:mod:`umbra.engine.occlusion`; a guard's own body blocks neither its own lamp nor its own
eyes, and the player's body never shadows its own sample points.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from test_game_gpu_light import LAMP, SIZE, pixel_floor_point
from test_game_support import guard_toml, toml_level

from umbra.engine.cone import Spotlight, exposure
from umbra.engine.frame import Camera
from umbra.engine.occlusion import Occluders, lit_exposure
from umbra.game.view.scene import build_frame
from umbra.game.world import Inputs, detection, new_world, step
from umbra.game.world.bodies import GUARD_SIZE, guard_bodies

OVERHEAD = Spotlight(position=(6.0, 3.2, 5.0), direction=(0.0, -1.0, 0.0), outer_angle=np.radians(40),
                     inner_angle=np.radians(28), range=7.0, intensity=12.0)
SHADOWED = (8.0, 5.0)   # floor point behind a guard standing at (7.2, 5.0), seen from the lamp


def test_body_box_is_the_drawn_box(tmp_path):
    lv = toml_level(tmp_path, guard_toml([(7.2, 5.0), (7.2, 5.5)], speed=0.01))
    w = new_world(lv)
    frame = build_frame(lv, Camera(eye=(0, 9, 0), target=(5, 0, 5)), w.time, w.guard_pos,
                        w.guard_heading, w.guard_yaw)
    bmin, bmax = guard_bodies(w.guard_pos)
    n = len(lv.boxes) + 1   # after the level's boxes and the exit marker
    np.testing.assert_array_equal(frame.box_min[n:n + 1], bmin)
    np.testing.assert_array_equal(frame.box_max[n:n + 1], bmax)
    np.testing.assert_allclose(bmax - bmin, [GUARD_SIZE], atol=1e-12)


def test_a_body_shadows_a_lamp_pool():
    bodies = guard_bodies(np.array([[7.2, 5.0]]))
    p = np.array([[SHADOWED[0], 0.0, SHADOWED[1]]])
    free = lit_exposure(None, [OVERHEAD], p)
    assert free[0] > 0.5
    # Lamps (owner -1) are blocked by every body; the body's own lamp (owner 0) is not.
    assert lit_exposure(None, [OVERHEAD], p, bodies[0], bodies[1], [-1])[0] == 0.0
    assert lit_exposure(None, [OVERHEAD], p, bodies[0], bodies[1], [0])[0] == free[0]
    e = detection.point_exposure(None, [OVERHEAD], p, 0.05, bodies=(np.zeros((0, 3)), np.zeros((0, 3))))
    assert e[0] == pytest.approx(0.05 + free[0])


def test_guards_see_past_their_own_body_but_not_through_others():
    occ = Occluders(np.zeros((0, 3)), np.zeros((0, 3)))
    guard_xz = np.array([[2.0, 5.0], [5.0, 5.0]])
    eyes = np.column_stack([guard_xz[:, 0], np.full(2, 1.7), guard_xz[:, 1]])
    target = np.array([[8.0, 1.0, 5.0], [8.0, 1.0, 8.0]])   # behind guard 1 / off to the side
    bodies = guard_bodies(guard_xz)
    los = detection.line_of_sight(occ, eyes, target, bodies)
    assert los.tolist() == [[False, True], [True, True]]
    assert detection.line_of_sight(occ, eyes, target).all()   # without bodies: all visible


def test_body_blocks_a_carried_lamp_in_the_world(tmp_path):
    # Guard "a" lights the floor ahead of it; guard "b" stands in that beam. The floor
    # behind b is dark in the game exactly where b's body shadows a's beam.
    body = (guard_toml([(3.0, 5.0), (3.01, 5.0)], speed=0.001, pitch=20.0, name="a", rng=12.0)
            + guard_toml([(6.0, 5.0), (6.0, 5.01)], speed=0.001, pitch=20.0, name="b",
                         intensity=0.01, rng=0.5))
    lv = toml_level(tmp_path, body, start=(1.0, 1.0))
    w = new_world(lv)
    lights = w.lights()
    behind = np.array([[7.2, 0.3, 5.0], [7.2, 0.3, 5.0 + 1.5]])     # in b's shadow / beside it
    lamp_a = lights[0]
    assert exposure(lamp_a, behind)[0] > 0.15
    e = detection.point_exposure(w.arena.occluders, lights, behind, lv.ambient, guard_bodies(w.guard_pos))
    assert e[0] == pytest.approx(lv.ambient, abs=1e-3)        # shadowed by b's body
    e_free = detection.point_exposure(w.arena.occluders, lights, behind, lv.ambient)
    assert e_free[0] > lv.ambient + 0.15                       # what the old model said
    # The world's own light meter uses the bodies: a player there reads the shadow.
    w2 = step(replace(w, player_pos=np.array([7.2, 5.0])), Inputs(sneak=True))
    ref = detection.point_exposure(w2.arena.occluders, w2.lights(), w2.sample_points(), lv.ambient,
                                   guard_bodies(w2.guard_pos))
    np.testing.assert_allclose(w2.point_exposure, ref, rtol=1e-12, atol=1e-12)


def test_the_player_does_not_shadow_itself(tmp_path):
    lv = toml_level(tmp_path, LAMP, start=(6.0, 5.0))
    w = step(new_world(lv), Inputs())
    pts = w.sample_points()
    ref = lv.ambient + lit_exposure(None, [lv.lamps[0].light], pts)
    np.testing.assert_allclose(w.point_exposure, ref, rtol=1e-12)
    assert w.exposure > 1.0


@pytest.fixture(scope="module")
def body_scene(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("gpu_bodies")
    # A guard stands still in the lamp's pool (its own light negligible): its body
    # shadows the floor on the far side from the lamp.
    body = LAMP + guard_toml([(7.2, 5.0), (7.2, 5.01)], speed=0.001, pitch=70.0, intensity=0.001,
                             rng=0.5)
    return toml_level(tmp, body, start=(1.0, 1.0))


@pytest.mark.gl
@pytest.mark.parametrize("spot", ["body_shadow", "lit_beside_body"])
def test_gpu_shadow_of_a_body_matches_game_exposure(gl_ctx, body_scene, spot):
    from umbra.engine.gl.renderer import standard_renderer
    from umbra.engine.gl.settings import RenderSettings

    scene = body_scene
    camera = Camera(eye=(6.0, 9.0, -1.0), target=(6.5, 0.0, 5.0), fov_y=50.0)
    aim = {"body_shadow": SHADOWED, "lit_beside_body": (6.4, 4.0)}[spot]
    cols, rows = np.meshgrid(np.arange(SIZE[0]), np.arange(SIZE[1]))
    best = None
    for c, r in zip(cols.ravel()[::3], rows.ravel()[::3]):
        p = pixel_floor_point(camera, SIZE, int(c), int(r))
        d = np.hypot(p[0] - aim[0], p[2] - aim[1])
        if best is None or d < best[0]:
            best = (d, int(c), int(r), p)
    _, col, row, p = best
    w = new_world(scene)
    w = step(replace(w, player_pos=np.array([p[0], p[2]])), Inputs())
    game_e = float(w.point_exposure[0]) - scene.ambient
    settings = RenderSettings(width=SIZE[0], height=SIZE[1], shadow_size=2048, shadow_pcf=1)
    r = standard_renderer(gl_ctx, settings)
    try:
        frame = build_frame(scene, camera, w.time, w.guard_pos, w.guard_heading, w.guard_yaw,
                            player_xz=None)
        r.render(frame)
        direct = r.read("direct")
    finally:
        r.release()
    lamp = scene.lamps[0].light
    to_light = lamp.position - p
    gpu_e = float(direct[row, col, 0]) / (to_light[1] / np.linalg.norm(to_light))
    lit_ref = 12.0 / (3.2 ** 2 + 1)
    if spot == "body_shadow":
        assert exposure(lamp, p) > 0.5          # in the cone: dark only because of the body
        assert game_e == pytest.approx(0.0, abs=1e-3)
        assert abs(gpu_e) <= 0.02 * lit_ref
    else:
        assert game_e > 0.1
        assert gpu_e == pytest.approx(game_e, rel=0.02)

"""A lamp that is off gives no light: not in the exposure, not in the frame.

The floor point under the switchable lamp is lit by nothing else, so its exposure is
exactly the ambient term while the lamp is off, in the engine's occluded exposure and
in the rendered frame's ``direct`` buffer (within 2 % of the lit value, as for the
bodies); the lamp's beam goes in the same frame, with no temporal history left.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_game_gpu_light import LAMP, SIZE, pixel_floor_point
from test_game_support import guard_toml, toml_level

from umbra.engine.cone import exposure
from umbra.engine.frame import Camera
from umbra.game.view.scene import SWITCH_OFF_COLOR, SWITCH_ON_COLOR, build_frame
from umbra.game.world import detection, new_world
from umbra.game.world.lights import lamp_lights, level_lights
from umbra.game.world.switches import switch_in_reach

SWITCH_LAMP = LAMP + "switch = [3.0, 2.0]\n"
FLOOR = np.array([6.4, 0.0, 5.3])        # in the lamp's core, nothing else reaches it
CAMERA = Camera(eye=(6.0, 9.0, -1.0), target=(5.5, 0.0, 5.0), fov_y=50.0)


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("lamp_light")
    body = SWITCH_LAMP + guard_toml([(18.0, 9.0), (18.5, 9.0)], speed=0.01, pitch=70.0,
                                    intensity=0.001, rng=0.5)
    return toml_level(tmp, body, start=(1.0, 1.0))


def _exposure(level, on) -> float:
    w = new_world(level)
    lights = level_lights(level, w.guard_pos, w.guard_heading, 0.0, w.guard_yaw,
                          np.array([on]))
    return float(detection.point_exposure(w.arena.occluders, lights, FLOOR[None],
                                          level.ambient)[0])


def test_exposure_of_a_point_lit_only_by_the_lamp_drops_to_ambient_when_off(scene):
    lit = _exposure(scene, True)
    assert lit - scene.ambient == pytest.approx(float(exposure(scene.lamps[0].light, FLOOR)),
                                                rel=1e-12)
    assert lit > scene.ambient + 0.5
    assert _exposure(scene, False) == scene.ambient   # exactly the ambient term


def test_lamp_lights_leave_out_the_lamps_that_are_off(scene):
    assert lamp_lights(scene, np.array([False])) == []
    assert lamp_lights(scene, np.array([True])) == [scene.lamps[0].light]
    assert lamp_lights(scene) == [scene.lamps[0].light]
    with pytest.raises(ValueError, match="lamps_on has 2 entries for 1 lamps"):
        lamp_lights(scene, np.array([True, False]))


def test_frame_has_no_light_of_an_off_lamp_and_a_plate_showing_its_state(scene):
    on = build_frame(scene, CAMERA, 0.0, lamps_on=np.array([True]))
    off = build_frame(scene, CAMERA, 0.0, lamps_on=np.array([False]))
    lamp = scene.lamps[0].light
    assert lamp in on.spotlights and lamp not in off.spotlights
    assert len(on.spotlights) == len(off.spotlights) + 1
    # the switch plate: the last box, centred on the switch, coloured by the state
    for fr, col in ((on, SWITCH_ON_COLOR), (off, SWITCH_OFF_COLOR)):
        centre = (fr.box_min[-1] + fr.box_max[-1]) / 2
        assert centre[[0, 2]].tolist() == [3.0, 2.0]
        assert fr.box_color[-1].tolist() == list(col)


def test_frame_defaults_to_the_levels_start_states(tmp_path):
    level = toml_level(tmp_path, SWITCH_LAMP + "on = false\n", start=(1.0, 1.0))
    fr = build_frame(level, CAMERA, 0.0)
    assert level.lamps[0].light not in fr.spotlights
    assert fr.box_color[-1].tolist() == list(SWITCH_OFF_COLOR)


def test_switch_in_reach_is_the_nearest_within_the_use_radius(tmp_path):
    second = LAMP.replace('name = "lamp"', 'name = "lamp-b"') + "switch = [4.5, 2.0]\n"
    level = toml_level(tmp_path, SWITCH_LAMP + second, start=(1.0, 1.0))
    assert switch_in_reach(level, (1.0, 1.0)) == -1
    assert switch_in_reach(level, (3.2, 2.0)) == 0
    assert switch_in_reach(level, (4.0, 2.0)) == 1
    assert switch_in_reach(level, (3.75, 2.0)) == 0      # a tie: the earlier lamp
    assert switch_in_reach(level, (5.5, 2.0)) == 1       # exactly use_radius away
    assert switch_in_reach(level, (5.5 + 1e-9, 2.0)) == -1


def _pixel_at(point_xz):
    cols, rows = np.meshgrid(np.arange(SIZE[0]), np.arange(SIZE[1]))
    best = None
    for c, r in zip(cols.ravel()[::3], rows.ravel()[::3]):
        p = pixel_floor_point(CAMERA, SIZE, int(c), int(r))
        d = np.hypot(p[0] - point_xz[0], p[2] - point_xz[1])
        if best is None or d < best[0]:
            best = (d, int(c), int(r), p)
    return best[1:]


@pytest.mark.gl
def test_gpu_light_at_the_floor_point_follows_the_lamp_state(gl_ctx, scene):
    from umbra.engine.gl.renderer import standard_renderer
    from umbra.engine.gl.settings import RenderSettings

    col, row, p = _pixel_at(FLOOR[[0, 2]])
    w = new_world(scene)
    settings = RenderSettings(width=SIZE[0], height=SIZE[1], shadow_size=2048, shadow_pcf=1)
    r = standard_renderer(gl_ctx, settings)
    lamp = scene.lamps[0].light
    to_light = np.asarray(lamp.position) - p
    cos = to_light[1] / np.linalg.norm(to_light)
    got = {}
    try:
        for on in (True, False, True):
            fr = build_frame(scene, CAMERA, 0.0, w.guard_pos, w.guard_heading, w.guard_yaw,
                             lamps_on=np.array([on]))
            view = r.render(fr)
            lights = [lv.light for lv in view.lights]
            assert (lamp in lights) == on          # no shadow map of an off lamp
            direct = r.read("direct")
            got.setdefault(on, []).append(float(direct[row, col, 0]) / cos)
    finally:
        r.release()
    game_lit = float(exposure(lamp, p))
    assert game_lit > 0.5
    for e in got[True]:
        assert e == pytest.approx(game_lit, rel=0.02)
    assert abs(got[False][0]) <= 0.02 * game_lit


@pytest.mark.gl
def test_switched_off_lamp_leaves_no_beam_in_the_temporal_history(gl_ctx, scene):
    from umbra.engine.gl.renderer import standard_renderer
    from umbra.engine.gl.settings import RenderSettings

    fast = RenderSettings(width=128, height=96, shadow_size=256, effects_scale=2, vl_scale=2,
                          temporal=True, ao_blur=False, vl_filter=0.0, ao_samples=4, vl_steps=4)
    w = new_world(scene)

    def frame(on, t):
        return build_frame(scene, CAMERA, t, w.guard_pos, w.guard_heading, w.guard_yaw,
                           lamps_on=np.array([on]))

    r = standard_renderer(gl_ctx, fast)
    fresh = standard_renderer(gl_ctx, fast)
    try:
        for k in range(6):
            r.render(frame(True, k / 60))
        beam = r.read("effects")[..., 1:4].sum(axis=-1).copy()
        view = r.render(frame(False, 6 / 60))
        assert view.history                    # the same scene: no reset, only rejection
        dark = r.read("effects")[..., 1:4].sum(axis=-1)
        assert (beam > 0.05).sum() > 50
        assert np.abs(dark[beam > 0.05]).max() < 1e-3
        for k in range(7, 10):
            r.render(frame(False, k / 60))
        relit = frame(True, 10 / 60)
        r.render(relit)
        fresh.render(relit)
        got = r.read("effects")[..., 1:4].sum(axis=-1)
        want = fresh.read("effects")[..., 1:4].sum(axis=-1)
        assert abs(got.sum() - want.sum()) < 0.1 * want.sum()   # the relit beam at once
    finally:
        r.release(), fresh.release()

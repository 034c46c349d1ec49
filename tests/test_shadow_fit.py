"""Moving lights' shadow maps sized to what their lit volume covers on screen
(RenderSettings.shadow_fit, umbra.engine.gl.shadow_size); static lamps keep shadow_size."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from umbra.engine.cone import Spotlight
from umbra.engine.frame import Camera
from umbra.engine.gl.renderer import standard_renderer
from umbra.engine.gl.settings import PRESETS, RenderSettings
from umbra.engine.gl.shadow_size import MIN_SHADOW_SIZE, fitted_shadow_size, screen_diameter


def test_screen_diameter_of_a_sphere():
    # 90 degree field of view, 200 px high: focal length 100 px; R = 1 at d = sqrt(2)
    d = screen_diameter((0, 0, -math.sqrt(2.0)), 1.0, (0, 0, 0), math.radians(90), 200)
    assert d == pytest.approx(200.0)
    assert screen_diameter((0, 0, -0.5), 1.0, (0, 0, 0), 1.0, 200) == math.inf


@pytest.mark.parametrize("diameter, fit, want", [(70, 1.0, MIN_SHADOW_SIZE), (300, 1.0, 512),
                                                 (300, 2.0, 1024), (5000, 1.0, 1024),
                                                 (math.inf, 1.0, 1024), (513, 1.0, 1024)])
def test_fitted_size_is_a_power_of_two_within_limits(diameter, fit, want):
    assert fitted_shadow_size(diameter, fit, 1024) == want


def test_presets_fit_moving_maps_and_baseline_does_not():
    assert PRESETS["baseline"].shadow_fit == 0.0
    assert all(PRESETS[n].shadow_fit > 0 for n in ("low", "medium", "high"))


LAMP = Spotlight(position=(0.0, 4.0, 0.0), direction=(0.2, -1.0, 0.1), outer_angle=np.radians(30),
                 inner_angle=np.radians(20), range=8.0, intensity=10.0)
FAR_CAM = Camera(eye=(30.0, 30.0, 40.0), target=(0.0, 0.0, 0.0))


@pytest.mark.gl
def test_a_moving_lamp_far_away_gets_a_small_map_a_still_one_the_full_map(gl_ctx, kit):
    s = RenderSettings(width=96, height=64, shadow_size=1024, ao_samples=4, vl=False, shadow_fit=1.0)
    r = standard_renderer(gl_ctx, s)
    try:
        box = [[-0.5, 0.0, -0.5], [0.3, 1.5, 0.3]]
        v = r.render(kit.frame(FAR_CAM, boxes=[box], spotlights=[LAMP]))
        assert v.lights[0].shadow_size == 1024                   # has not moved yet
        assert r.read("shadow_map0").shape[:2] == (1024, 1024)
        for k in range(1, 4):                                     # it walks
            moved = dataclasses.replace(LAMP, position=(0.1 * k, 4.0, 0.0))
            v = r.render(kit.frame(FAR_CAM, boxes=[box], spotlights=[moved]))
        side = v.lights[0].shadow_size
        assert side == MIN_SHADOW_SIZE                            # ~20 px across at 96x64
        assert r.read("shadow_map0").shape[:2] == (side, side)
        shadow = r.read("shadow_map0")[..., 0]
        assert shadow.min() < 0.999                               # the box is in it
    finally:
        r.release()

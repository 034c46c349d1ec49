"""Shadow hysteresis (RenderSettings.shadow_reuse_texels): a lamp that moves less than
about t shadow texels keeps its cached map (and the pose it was drawn from); a larger
move, or t = 0, re-renders it; lighting always follows the lamp's own pose."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from umbra.engine.cone import Spotlight
from umbra.engine.frame import Camera
from umbra.engine.gl.renderer import standard_renderer
from umbra.engine.gl.settings import RenderSettings

pytestmark = pytest.mark.gl

S = RenderSettings(width=96, height=64, shadow_size=256, ao_samples=4, vl=False)
LAMP = Spotlight(position=(0.0, 4.0, 0.0), direction=(0.2, -1.0, 0.1), outer_angle=np.radians(30),
                 inner_angle=np.radians(20), range=8.0, intensity=10.0)
CAM = Camera(eye=(3.0, 6.0, 6.0), target=(0.0, 0.0, 0.0))
PILLAR = [[-0.5, 0.0, -0.5], [0.3, 1.5, 0.3]]


def nudged(dx: float) -> Spotlight:
    return dataclasses.replace(LAMP, position=(dx, 4.0, 0.0))


@pytest.mark.parametrize("t", [0.0, 1.0])
def test_small_moves_reuse_the_map_large_ones_redraw(gl_ctx, kit, t):
    r = standard_renderer(gl_ctx, S.with_(shadow_reuse_texels=t))
    shadow = r.get("shadow")
    try:
        fov = 2 * LAMP.outer_angle + np.radians(2.0)
        footprint = 2 * 4.0 * np.tan(fov / 2) / 256          # texel at half the range
        v0 = r.render(kit.frame(CAM, boxes=[PILLAR], spotlights=[LAMP]))
        assert shadow.last_renders == 1
        first = r.read("shadow_map0").copy()
        tiny = nudged(0.3 * footprint)
        view = r.render(kit.frame(CAM, boxes=[PILLAR], spotlights=[tiny]))
        assert shadow.last_renders == (0 if t > 0 else 1)
        if t > 0:
            assert np.array_equal(r.read("shadow_map0"), first)
            # the map is sampled through the camera it was drawn with
            assert np.array_equal(view.lights[0].view_proj, v0.lights[0].view_proj)
        else:
            assert not np.array_equal(view.lights[0].view_proj, v0.lights[0].view_proj)
        # the lighting uses the lamp where it is
        expect = (view.view[:3, :3] @ np.asarray(tiny.position) + view.view[:3, 3])
        assert np.allclose(view.lights[0].position_view, expect, atol=1e-5)
        # a move of several texels re-renders
        r.render(kit.frame(CAM, boxes=[PILLAR], spotlights=[nudged(5 * footprint)]))
        assert shadow.last_renders == 1
    finally:
        r.release()

"""Shortcuts of the passes that give the same frame (issue 22, session 6), each a
``RenderSettings`` field compared with the way before on one scene."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.engine.cone import Spotlight
from umbra.engine.frame import Camera
from umbra.engine.gl.renderer import Renderer
from umbra.engine.gl.settings import RenderSettings

pytestmark = pytest.mark.gl

LAMP = Spotlight(position=(0.0, 4.0, 0.0), direction=(0.3, -1.0, 0.2), outer_angle=np.radians(35),
                 inner_angle=np.radians(20), range=8.0, intensity=14.0, color=(1.0, 0.8, 0.6))
TOP = Camera(eye=(0.5, 9.0, 6.0), target=(0.8, 0.0, 0.5))
BOX = ((-0.5, 0.0, -0.5), (0.5, 1.0, 0.5))


def test_gathered_pcf_gives_the_nine_taps_visibility(gl_ctx, kit):
    fr = kit.frame(TOP, boxes=[BOX], spotlights=[LAMP])
    got = {}
    for gather in (False, True):
        r = Renderer(gl_ctx, RenderSettings(width=96, height=64, shadow_size=128, shadow_pcf=1,
                                            shadow_gather=gather))
        r.render(fr)
        got[gather] = r.read("direct"), r.read("shadow")
        r.release()
    vis = got[False][1][..., 0]
    # the box's shadow has a penumbra: visibilities strictly between 0 and 1
    assert np.count_nonzero((vis > 0.05) & (vis < 0.95)) > 20
    np.testing.assert_allclose(got[True][1][..., 0], vis, atol=2e-3)
    np.testing.assert_allclose(got[True][0], got[False][0], atol=2e-3)

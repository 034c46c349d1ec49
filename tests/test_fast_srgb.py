"""RenderSettings.fast_srgb: the resolve's sRGB curve from three square roots
(SRGB_FIT) stays within a thousandth of an 8-bit level of the exact curve, in numpy and
in the rendered frame."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.engine.gl.passes.resolve import srgb_fast
from umbra.engine.gl.renderer import standard_renderer
from umbra.engine.gl.settings import PRESETS


def exact_srgb(c):
    c = np.clip(c, 0.0, 1.0)
    return np.where(c < 0.0031308, 12.92 * c, 1.055 * c ** (1.0 / 2.4) - 0.055)


def test_fast_srgb_curve_is_within_0_001_levels_of_the_exact_curve():
    c = np.linspace(0.0, 1.0, 200001)
    err = np.abs(srgb_fast(c) - exact_srgb(c)) * 255.0
    assert err.max() < 0.001
    assert srgb_fast(np.array([0.0]))[0] == 0.0
    assert srgb_fast(np.array([1.0]))[0] == pytest.approx(1.0, abs=4e-6)


@pytest.mark.gl
def test_fast_srgb_frame_differs_by_at_most_one_level(gl_ctx, kit):
    from umbra.engine.frame import Camera
    from umbra.engine.cone import Spotlight
    cam = Camera(eye=(0.5, 6.0, 6.0), target=(0.0, 0.0, 0.0))
    lamp = Spotlight(position=(0.0, 4.0, 0.0), direction=(0.2, -1.0, 0.1), outer_angle=0.6,
                     inner_angle=0.4, range=9.0, intensity=20.0, color=(1.0, 0.9, 0.7))
    fr = kit.frame(cam, boxes=[((-1.0, 0.0, -1.0), (1.0, 1.5, 1.0))], spotlights=[lamp])
    imgs = {}
    for fast in (False, True):
        r = standard_renderer(gl_ctx, PRESETS["medium"].with_(width=96, height=64, fast_srgb=fast))
        assert r.get("resolve").defines["SRGB_FAST"] == int(fast)
        r.render(fr)
        imgs[fast] = np.rint(r.read("final")[..., :3] * 255.0)
        r.release()
    diff = np.abs(imgs[True] - imgs[False])
    assert imgs[False].std() > 5.0                 # a frame with light and shade in it
    assert diff.max() <= 1.0
    assert diff.mean() < 0.002

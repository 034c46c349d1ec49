"""The ``baseline`` preset renders exactly what ``medium`` rendered before the
reduced-resolution pipeline: its buffers are compared with ones stored from the commit
before that change (``tests/data/frame_budget_baseline.npz``, made by rendering this
scene with that commit's ``PRESETS["medium"]`` at 160x96)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from umbra.engine.cone import Spotlight
from umbra.engine.frame import Camera
from umbra.engine.gl.renderer import standard_renderer
from umbra.engine.gl.settings import PRESETS

pytestmark = pytest.mark.gl

GOLDEN = Path(__file__).parent / "data" / "frame_budget_baseline.npz"
LAMP = Spotlight(position=(0.0, 4.0, 0.0), direction=(0.3, -1.0, 0.2), outer_angle=np.radians(35),
                 inner_angle=np.radians(20), range=8.0, intensity=14.0, color=(1.0, 0.8, 0.6))
GUARD = Spotlight(position=(-2.0, 1.5, 2.0), direction=(1.0, -0.4, -0.5), outer_angle=np.radians(25),
                  inner_angle=np.radians(15), range=7.0, intensity=8.0, color=(0.7, 0.8, 1.0))
CAM = Camera(eye=(3.0, 4.5, 7.0), target=(0.0, 0.5, 0.0))
BOXES = [[[-3.0, 0.0, -3.0], [-2.5, 2.0, -2.5]], [[0.4, 0.0, 0.4], [1.0, 1.2, 1.0]],
         [[-1.0, 0.0, -1.5], [0.2, 0.8, -0.5]]]


def test_baseline_preset_renders_the_stored_buffers(gl_ctx, kit):
    golden = np.load(GOLDEN)
    r = standard_renderer(gl_ctx, PRESETS["baseline"].with_(width=160, height=96))
    try:
        for _ in range(2):    # a second frame too: nothing temporal may creep in
            r.render(kit.frame(CAM, boxes=BOXES, spotlights=[LAMP, GUARD], ambient=0.3))
            for name in golden.files:
                got, want = r.read(name), golden[name]
                assert got.shape == want.shape, name
                # same GPU and driver as the stored run: bit-equal; another Mesa may round
                # differently, never by more than one 8-bit step or a half-float ulp or so
                tol = 1.0 / 255.0 if name == "final" else 2e-3 * max(1.0, float(np.abs(want).max()))
                assert np.abs(got - want).max() <= tol, name
        assert np.abs(golden["ao"] - 1).max() > 0.1 and golden["volumetric"][..., :3].max() > 0.05
    finally:
        r.release()


def test_baseline_keeps_every_effect_at_full_resolution():
    b = PRESETS["baseline"]
    assert (b.width, b.height, b.ao_samples, b.vl_steps, b.ao_blur_radius) == (960, 540, 10, 12, 4)
    assert b.effects_scale == 1 and not b.temporal and not b.fxaa and b.ambient_hemi == 0.0

"""RenderSettings.stats: without it the spotlight pass writes no ``shadow`` target and
the volumetric march no ``volumetric_count``, and every frame is the same (the march's
moved-light flag, which the temporal accumulation reads, travels in the alpha of
``volumetric_raw``); ``umbra render --view shadow`` turns it back on."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from umbra.commands.render import make_settings
from umbra.engine.cone import Spotlight
from umbra.engine.frame import Camera
from umbra.engine.gl.renderer import Renderer
from umbra.engine.gl.settings import PRESETS, RenderSettings
from render_support import render_sequence

LAMP = Spotlight(position=(0.0, 4.0, 0.0), direction=(0.3, -1.0, 0.2), outer_angle=np.radians(35),
                 inner_angle=np.radians(20), range=8.0, intensity=14.0, color=(1.0, 0.8, 0.6))
TOP = Camera(eye=(0.5, 9.0, 6.0), target=(0.8, 0.0, 0.5))


@pytest.mark.gl
def test_without_stats_direct_light_is_unchanged_and_no_shadow_target(gl_ctx, kit):
    fr = kit.frame(TOP, boxes=[((-0.5, 0.0, -0.5), (0.5, 1.0, 0.5))], spotlights=[LAMP])
    got = {}
    for stats in (True, False):
        r = Renderer(gl_ctx, RenderSettings(width=96, height=64, shadow_size=256, stats=stats))
        r.render(fr)
        got[stats] = (r.read("direct"), r.targets.has("shadow"))
        if stats:
            assert r.read("shadow")[..., 1].max() >= 1.0     # the cone covered pixels
        r.release()
    assert got[True][0].max() > 0.1
    np.testing.assert_array_equal(got[False][0], got[True][0])
    assert got[True][1] and not got[False][1]


def test_render_view_shadow_turns_stats_on_for_a_preset():
    assert not PRESETS["medium"].stats
    keys = ("ao_samples", "ao_radius", "vl_steps", "vl_density")
    args = argparse.Namespace(quality="medium", no_ao=False, no_vl=False, view="shadow",
                              **{k: None for k in keys})
    assert make_settings(args, (64, 48)).stats
    args.view = "final"
    assert not make_settings(args, (64, 48)).stats


@pytest.mark.gl
def test_without_stats_temporal_frames_with_a_moving_lamp_are_the_same(gl_ctx, kit):
    box = ((-0.5, 0.0, -0.5), (0.5, 1.0, 0.5))
    frames = [kit.frame(TOP, boxes=[box], spotlights=[Spotlight(
        position=(0.3 * k, 4.0, 0.0), direction=(0.3, -1.0, 0.2), outer_angle=np.radians(35),
        inner_angle=np.radians(20), range=8.0, intensity=14.0, color=(1.0, 0.8, 0.6))])
        for k in (0, 0, 1, 1, 2, 2)]                 # still, moved, still, ...
    def counted(stats):
        def check(r):
            assert r.targets.has("volumetric_count") == stats
            if not stats:
                with pytest.raises(RuntimeError, match="RenderSettings.stats"):
                    r.get("volumetric").sample_stats()
        return check

    got = {stats: render_sequence(gl_ctx, PRESETS["medium"].with_(width=96, height=64,
                                                                  stats=stats),
                                  frames, ("final", "volumetric"), counted(stats))
           for stats in (True, False)}
    assert max(float(v.max()) for _, v in got[True]) > 0.01   # the beam is in view
    for (f1, v1), (f0, v0) in zip(got[True], got[False]):
        np.testing.assert_array_equal(f0, f1)
        np.testing.assert_array_equal(v0, v1)

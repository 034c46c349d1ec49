"""Render settings off the presets' defaults reach the shaders' #defines, by value.

Every preset shares most defaults (no phase function, no extinction, shadows in the
beams, the normal-aware upsample), so a define that ignored its setting, or read
another one, rendered the presets unchanged (issue 19). Each setting is moved off its
default alone here and the defines its passes compile with are compared whole; no GL
is needed (the defines are plain dicts)."""

from __future__ import annotations

import pytest

from umbra.engine.gl.passes.ao import ao_defines
from umbra.engine.gl.passes.resolve import resolve_defines
from umbra.engine.gl.passes.volumetric import shader_defines
from umbra.engine.gl.settings import BASELINE, PRESETS, RenderSettings

VL_BASE = {"VL_METHOD": 3, "VL_STEPS": 12, "VL_MIN_STEPS": 2, "VL_SCALE": 2, "VL_FALLOFF": 0,
           "VL_SHADOWS": True, "VL_PHASE_HG": False, "VL_EXTINCTION": False}


def test_the_baselines_volumetric_defines():
    assert shader_defines(BASELINE) == VL_BASE


@pytest.mark.parametrize("change, diff", [
    ({"vl_phase_g": 0.3}, {"VL_PHASE_HG": True}),
    ({"vl_phase_g": -0.2}, {"VL_PHASE_HG": True}),
    ({"vl_extinction": 0.05}, {"VL_EXTINCTION": True}),
    ({"vl_shadows": False}, {"VL_SHADOWS": False}),
    ({"vl_method": "naive"}, {"VL_METHOD": 0}),
    ({"vl_method": "jittered"}, {"VL_METHOD": 2}),
    ({"vl_falloff": "inverse_square"}, {"VL_FALLOFF": 2}),
    ({"vl_falloff": "soft"}, {"VL_FALLOFF": 1}),
    ({"vl_steps": 1}, {"VL_STEPS": 1, "VL_MIN_STEPS": 1}),
    ({"vl_steps": 0}, {"VL_STEPS": 1, "VL_MIN_STEPS": 1}),
    ({"vl_half_res": False}, {"VL_SCALE": 1}),
    ({"vl_scale": 4}, {}),                                      # only read at effects_scale > 1
    ({"temporal": True}, {}),                                   # likewise
    ({"effects_scale": 2, "vl_scale": 4}, {"VL_SCALE": 4}),
    ({"effects_scale": 2, "vl_half_res": False}, {}),           # vl_scale decides there
    ({"effects_scale": 2, "temporal": True}, {"VL_TEMPORAL": 1}),
])
def test_each_volumetric_setting_alone(change, diff):
    assert shader_defines(BASELINE.with_(**change)) == {**VL_BASE, **diff}


def test_bad_volumetric_settings_are_errors():
    for change, msg in [({"vl_method": "exact"}, "vl_method must be one of"),
                        ({"vl_falloff": "linear"}, "vl_falloff must be one of"),
                        ({"effects_scale": 2, "vl_scale": 3}, "vl_scale must be 2 or 4")]:
        with pytest.raises(ValueError, match=msg):
            shader_defines(BASELINE.with_(**change))


def test_the_ao_defines_follow_every_setting():
    s = BASELINE.with_(ao_samples=7, ao_sigma=0.7, ao_beta=0.02, ao_epsilon=0.03, ao_contrast=1.5,
                       ao_radius=0.9, ao_pattern="seed")
    assert ao_defines(s) == {"AO_SAMPLES": 7, "AO_SIGMA": 0.7, "AO_BETA": 0.02, "AO_EPSILON": 0.03,
                             "AO_CONTRAST": 1.5, "AO_RADIUS": 0.9, "AO_PATTERN": 0, "AO_STRAIGHT": 0,
                             "AO_SPIRAL_STEP": 0}
    assert ao_defines(BASELINE)["AO_PATTERN"] == 1
    assert ao_defines(BASELINE.with_(ao_straight=True))["AO_STRAIGHT"] == 1
    assert ao_defines(BASELINE.with_(ao_spiral_step=True))["AO_SPIRAL_STEP"] == 1
    with pytest.raises(ValueError, match="ao_pattern must be one of"):
        ao_defines(BASELINE.with_(ao_pattern="blue"))


@pytest.mark.parametrize("change, want", [
    ({}, (1, 0, 0, 0.0)),
    ({"upsample_normals": False}, (0, 0, 0, 0.0)),
    ({"effects_scale": 2}, (1, 1, 0, 0.0)),
    ({"ambient_hemi": 0.5}, (1, 0, 1, 0.5)),
    ({"ambient_hemi": 1.0}, (1, 0, 1, 1.0)),
])
def test_the_resolve_defines_follow_each_setting(change, want):
    d = resolve_defines(BASELINE.with_(**change))
    assert (d["UP_NORMALS"], d["RESOLVE_EFFECTS"], d["AMBIENT_HEMI_ON"], d["AMBIENT_HEMI"]) == want
    assert d["UP_NEAREST_DEPTH"] == 0
    assert resolve_defines(BASELINE.with_(upsample_nearest_depth=True, **change))["UP_NEAREST_DEPTH"] == 1
    with pytest.raises(ValueError, match=r"ambient_hemi must be in \[0, 1\]"):
        resolve_defines(BASELINE.with_(ambient_hemi=1.5))


def test_the_presets_differ_from_the_baseline_where_they_say():
    # The fast presets' shared changes, and the passes only one preset uses.
    for name in ("low", "medium", "high"):
        p = PRESETS[name]
        assert (p.effects_scale, p.temporal, p.vl_filter, p.ambient_hemi) == (2, True, 0.0, 0.5)
        assert shader_defines(p)["VL_TEMPORAL"] == 1 and resolve_defines(p)["RESOLVE_EFFECTS"] == 1
    assert [n for n, p in PRESETS.items() if p.fxaa] == ["high"]
    assert [n for n, p in PRESETS.items() if p.ao_blur] == ["baseline", "high"]
    assert PRESETS["high"].ao_blur_radius == 2 and PRESETS["low"].shadow_pcf == 0


def test_the_one_pass_upscale_blur_widens_its_gaussian_to_the_radius():
    from umbra.engine.gl.passes.blur import blur_defines

    s = RenderSettings()
    assert s.ao_upscale_blur == 1 and s.ao_upscale_blur_2d
    assert blur_defines(s, 1, two_d=True)["BLUR_SIGMA"] == 1.0
    assert blur_defines(s, 1)["BLUR_SIGMA"] == 0.5          # the separable pair's
    assert blur_defines(s, 2)["BLUR_SIGMA"] == 1.0

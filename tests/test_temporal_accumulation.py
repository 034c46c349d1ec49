"""Temporal accumulation of AO and volumetric light (RenderSettings.temporal).

A static view converges to the many-sample result; a box moved away leaves no ghost; a
moved lamp leaves no beam behind; the history restarts on a camera cut, a resize, a
reload (``FrameDescription.cut`` / ``Renderer.reset_history``); no NaN/Inf anywhere."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from umbra.engine.cone import Spotlight
from umbra.engine.frame import Camera
from umbra.engine.gl.renderer import standard_renderer
from umbra.engine.gl.settings import RenderSettings

pytestmark = pytest.mark.gl

FAST = RenderSettings(width=128, height=96, shadow_size=256, effects_scale=2, vl_scale=2,
                      temporal=True, ao_blur=False, vl_filter=0.0, ao_samples=4, vl_steps=4,
                      ao_radius=0.8)
LAMP = Spotlight(position=(0.0, 3.5, 0.0), direction=(0.2, -1.0, 0.1), outer_angle=np.radians(35),
                 inner_angle=np.radians(20), range=7.0, intensity=12.0, color=(1.0, 0.9, 0.8))
CAM = Camera(eye=(2.5, 4.0, 5.0), target=(0.0, 0.3, 0.0))
WALL = [[-3.0, 0.0, -2.0], [3.0, 2.0, -1.6]]
BOX = [[-0.6, 0.0, -1.6], [0.4, 0.9, -0.6]]          # against the wall: creases all round
BOX_AWAY = [[6.0, 0.0, 6.0], [6.5, 0.5, 6.5]]        # moved out of view
BIG_BOX = [[-1.2, 0.0, -1.6], [0.9, 1.3, -0.2]]


def effects(r) -> np.ndarray:
    """(H/2, W/2, 4) half-resolution (ao, volumetric rgb) the resolve upsamples."""
    return r.read("effects")


def history_length(r) -> np.ndarray:
    """(H/2, W/2) frames accumulated in this frame's AO history texels (common/pack.glsl)."""
    name = r.targets.resolve("ao_pack")
    w, h = r.targets.spec(name).size
    texels = np.frombuffer(r.targets.get(name).read(), np.uint32).reshape(h, w, 4)[::-1]
    halves = np.ascontiguousarray(texels[..., 1]).view(np.float16).reshape(h, w, 2)
    return halves[..., 1].astype(float)


def float_targets_finite(r) -> bool:
    return all(np.isfinite(r.targets.read(n)).all() for n in r.targets.names()
               if r.targets.spec(n).dtype in ("f2", "f4"))


def test_static_view_converges_to_many_samples(gl_ctx, kit):
    fr = kit.frame(CAM, boxes=[WALL, BOX], spotlights=[LAMP], ambient=0.3)
    ref = standard_renderer(gl_ctx, FAST.with_(temporal=False, ao_samples=256, vl_steps=256))
    r = standard_renderer(gl_ctx, FAST)
    try:
        ref.render(fr)
        want = effects(ref)
        errs = []
        for k in range(16):
            r.render(fr)
            errs.append(np.abs(effects(r) - want)[..., :4].mean(axis=(0, 1)))
            assert float_targets_finite(r)
        errs = np.array(errs)
        ao_err, vl_err = errs[:, 0], errs[:, 1:4].mean(axis=1)
        # the view has creases and a beam to converge on
        assert (want[..., 0] < 0.9).mean() > 0.05 and want[..., 1:4].max() > 0.1
        # AO, 4 samples a frame: within 0.006 (mean) of s = 256 after 16 frames and 3x
        # closer than frame 1 (measured 0.0153 -> 0.0040); every frame closer than 4 before
        assert ao_err[-1] < 0.006 and ao_err[-1] < ao_err[0] / 3, ao_err
        assert np.all(ao_err[4:] < ao_err[:-4]), ao_err
        # light, 4 steps a frame: half the first frame's error or less (measured 4.5x less)
        assert vl_err[-1] < 0.5 * vl_err[0], vl_err
        assert r.last_view.history and r.history_frames == 15
    finally:
        r.release(), ref.release()


def test_box_moved_away_leaves_no_ghost(gl_ctx, kit):
    before = kit.frame(CAM, boxes=[WALL, BIG_BOX], spotlights=[LAMP], ambient=0.3)
    after = kit.frame(CAM, boxes=[WALL, BOX_AWAY], spotlights=[LAMP], ambient=0.3)
    s = FAST.with_(ao_samples=16)     # so that one frame's noise is well below a ghost's error
    r = standard_renderer(gl_ctx, s)
    fresh = standard_renderer(gl_ctx, s)
    try:
        for _ in range(8):
            r.render(before)
        old = effects(r)[..., 0].copy()
        old_depth = r.read("effects_depth")[..., 0].copy()
        view = r.render(after)
        assert view.history                     # same scene, same camera: no reset
        fresh.render(after)
        got, want = effects(r)[..., 0], effects(fresh)[..., 0]
        new_depth = r.read("effects_depth")[..., 0]
        uncovered = np.abs(new_depth - old_depth) > 0.05 * new_depth
        assert uncovered.sum() > 100
        # where the box stood, its AO is gone (it would be a ghost if it stayed)...
        assert np.abs(old[uncovered] - want[uncovered]).mean() > 0.1
        # ...and one frame later these pixels hold this frame's estimate alone (history
        # length 1), which matches the fresh render's up to the noise of another pattern
        assert (history_length(r)[uncovered] == 1).mean() > 0.97
        assert abs(got[uncovered].mean() - want[uncovered].mean()) < 0.03
        assert np.abs(got[uncovered] - want[uncovered]).mean() < 0.5 * np.abs(old[uncovered] - want[uncovered]).mean()
    finally:
        r.release(), fresh.release()


def test_moved_lamp_leaves_no_beam_behind(gl_ctx, kit):
    moved = dataclasses.replace(LAMP, position=(-2.5, 3.5, 2.0), direction=(0.0, -1.0, 0.0))
    r = standard_renderer(gl_ctx, FAST)
    fresh = standard_renderer(gl_ctx, FAST)
    try:
        for _ in range(6):
            r.render(kit.frame(CAM, boxes=[WALL], spotlights=[LAMP]))
        lit_before = effects(r)[..., 1:4].sum(axis=-1)
        fr = kit.frame(CAM, boxes=[WALL], spotlights=[moved])
        r.render(fr)
        fresh.render(fr)
        got = effects(r)[..., 1:4].sum(axis=-1)
        want = effects(fresh)[..., 1:4].sum(axis=-1)
        old_beam = (lit_before > 0.05) & (want < 1e-3)
        assert old_beam.sum() > 50
        assert np.abs(got[old_beam]).max() < 1e-3   # no trace of where the beam was
        # the new beam: this frame's march alone, as in a fresh render (another pattern)
        assert abs(got.sum() - want.sum()) < 0.1 * want.sum()
    finally:
        r.release(), fresh.release()


@pytest.mark.parametrize("how", ["cut flag", "camera jump", "reset_history", "resize"])
def test_history_resets(gl_ctx, kit, how):
    fr = kit.frame(CAM, boxes=[WALL, BOX], spotlights=[LAMP], ambient=0.3)
    r = standard_renderer(gl_ctx, FAST)
    fresh = standard_renderer(gl_ctx, FAST)
    try:
        for _ in range(5):
            r.render(fr)
        assert r.last_view.history
        # a small camera move keeps the history
        nudged = dataclasses.replace(fr, camera=dataclasses.replace(CAM, eye=(2.55, 4.0, 5.0)))
        assert r.render(nudged).history
        other = Camera(eye=(-4.0, 3.0, 3.0), target=(0.0, 0.5, -1.0))
        nxt = dataclasses.replace(fr, camera=other)
        if how == "cut flag":           # e.g. the level reloaded: the game sets cut
            nxt = dataclasses.replace(nxt, camera=dataclasses.replace(CAM, eye=(2.5, 4.0, 5.05)), cut=True)
        elif how == "reset_history":    # what the game calls on a reload
            nxt = dataclasses.replace(nxt, camera=dataclasses.replace(CAM, eye=(2.5, 4.0, 5.05)))
            r.reset_history()
        elif how == "resize":
            nxt = dataclasses.replace(nxt, camera=dataclasses.replace(CAM, eye=(2.5, 4.0, 5.05)))
            r.resize(96, 64)
            fresh.resize(96, 64)
        view = r.render(nxt)
        assert not view.history and r.history_frames == 0
        fresh.render(nxt)
        # nothing of the old history survives: the frame is a new renderer's first frame
        assert np.array_equal(effects(r), effects(fresh))
        assert np.array_equal(r.read("final"), fresh.read("final"))
        assert float_targets_finite(r)
        assert r.render(dataclasses.replace(nxt, cut=False)).history   # accumulation starts again
    finally:
        r.release(), fresh.release()


def test_no_nan_over_first_frames_cuts_resizes_and_reloads(gl_ctx, kit):
    inside = Camera(eye=(0.1, 2.5, 0.1), target=(0.3, 0.0, 0.2))     # inside the cone
    frames = [kit.frame(CAM, boxes=[WALL, BOX], spotlights=[LAMP]),
              kit.frame(CAM, boxes=[WALL, BOX], spotlights=[]),           # light gone
              kit.frame(inside, boxes=[WALL, BOX], spotlights=[LAMP]),    # cut, in the beam
              kit.frame(CAM, boxes=[WALL], spotlights=[LAMP], ambient=0.0),   # "reload"
              kit.frame(Camera(eye=(0, 30, 0.01), target=(0, 0, 0)), boxes=[], spotlights=[LAMP])]
    for settings in (FAST, FAST.with_(ao_blur=True, vl_scale=4, vl_filter=1.0, fxaa=True,
                                      ambient_hemi=0.5)):
        r = standard_renderer(gl_ctx, settings)
        try:
            for k, fr in enumerate(frames * 2):
                if k == 6:
                    r.resize(80, 50)
                r.render(fr)
                assert float_targets_finite(r), k
                assert np.isfinite(r.read("final")).all()
        finally:
            r.release()


def test_reset_frame_takes_fresh_frames_worth_of_ao_samples(gl_ctx, kit):
    # RenderSettings.ao_fresh_frames F: a frame without history estimates AO with F x
    # ao_samples (the same bits as that many samples a frame) and counts as F frames.
    fr = kit.frame(CAM, boxes=[WALL, BOX], spotlights=[LAMP], ambient=0.3)
    fresh = standard_renderer(gl_ctx, FAST.with_(ao_fresh_frames=4))
    plain = standard_renderer(gl_ctx, FAST)
    many = standard_renderer(gl_ctx, FAST.with_(ao_samples=16))
    ref = standard_renderer(gl_ctx, FAST.with_(temporal=False, ao_samples=256))
    try:
        ref.render(fr)
        want = effects(ref)[..., 0]
        for r in (fresh, plain, many):
            r.render(fr)
        geometry = r.read("effects_depth")[..., 0] < 0.999 * CAM.far
        np.testing.assert_array_equal(effects(fresh)[..., 0], effects(many)[..., 0])
        assert np.all(history_length(fresh)[geometry] == 4)
        assert np.all(history_length(plain)[geometry] == 1)
        err_fresh = np.abs(effects(fresh)[..., 0] - want).mean()
        err_plain = np.abs(effects(plain)[..., 0] - want).mean()
        assert err_fresh < 0.7 * err_plain, (err_fresh, err_plain)
        # the next frame is an ordinary one (4 samples) blended at 1/5 onto that history
        fresh.render(fr)
        assert np.all(history_length(fresh)[geometry] == 5)
        assert np.abs(effects(fresh)[..., 0] - want).mean() < err_plain * 0.7
    finally:
        for r in (fresh, plain, many, ref):
            r.release()


def test_accumulation_skipped_outside_the_light_volumes_gives_the_same_effects(gl_ctx, kit):
    # RenderSettings.vl_skip_unlit: the accumulation runs only on the texels the march
    # marked; outside them the light is 0 either way, so the effects values match.
    moved = dataclasses.replace(LAMP, position=(-1.0, 3.5, 1.0))
    frames = [kit.frame(CAM, boxes=[WALL, BOX], spotlights=[LAMP], ambient=0.3)] * 4
    frames += [kit.frame(CAM, boxes=[WALL, BOX], spotlights=[moved], ambient=0.3)] * 2
    plain = standard_renderer(gl_ctx, FAST)
    skip = standard_renderer(gl_ctx, FAST.with_(vl_skip_unlit=True))
    try:
        for fr in frames:
            plain.render(fr), skip.render(fr)
            a, b = effects(plain), effects(skip)
            assert np.abs(a - b).max() < 1e-3
            assert float_targets_finite(skip)
            marked = skip.read("vl_mask_tmp")[..., 0] < 1.0
            lit = skip.read("volumetric_raw")[..., :3].sum(axis=-1) > 0
            # the mask covers every texel the march lit, and it is not everything
            assert np.all(marked[lit]) and 0.02 < marked.mean() < 0.9, marked.mean()
            assert b[..., 1:4].max() > 0.05
    finally:
        plain.release(), skip.release()


def test_unmoved_camera_history_from_its_own_texel_equals_the_reprojection(gl_ctx, kit):
    # RenderSettings.temporal_same_view: with the camera unmoved the AO history is each
    # texel's own, with the same tests: the same AO as the four-texel reprojection, also
    # where a box moved away (no ghost); a moved camera takes the general path.
    still = [kit.frame(CAM, boxes=[WALL, BIG_BOX], spotlights=[LAMP], ambient=0.3)] * 4
    still += [kit.frame(CAM, boxes=[WALL, BOX_AWAY], spotlights=[LAMP], ambient=0.3)] * 2
    nudged = dataclasses.replace(CAM, eye=(2.55, 4.0, 5.0))
    frames = still + [kit.frame(nudged, boxes=[WALL, BOX_AWAY], spotlights=[LAMP], ambient=0.3)]
    plain = standard_renderer(gl_ctx, FAST)
    same = standard_renderer(gl_ctx, FAST.with_(temporal_same_view=True))
    try:
        for i, fr in enumerate(frames):
            plain.render(fr), same.render(fr)
            assert same.last_view.same_camera() == (0 < i < len(still))
            np.testing.assert_allclose(effects(same)[..., 0], effects(plain)[..., 0], atol=1e-3)
            np.testing.assert_array_equal(history_length(same), history_length(plain))
        assert history_length(same).max() > 4     # the history was kept, not restarted
    finally:
        plain.release(), same.release()


def test_moving_camera_caps_the_ao_history_at_temporal_frames_moving(gl_ctx, kit):
    # RenderSettings.temporal_frames_moving: while the camera moves the AO history is at
    # most that long (each reprojection resamples it); a still camera grows it again
    def at(eye):
        return kit.frame(dataclasses.replace(CAM, eye=eye), boxes=[WALL, BOX], spotlights=[LAMP], ambient=0.3)

    r = standard_renderer(gl_ctx, FAST.with_(temporal_frames_moving=3, temporal_same_view=True))
    try:
        for _ in range(6):
            r.render(at((2.5, 4.0, 5.0)))
        geometry = r.read("effects_depth")[..., 0] < 0.999 * CAM.far
        assert history_length(r)[geometry].max() == 6
        for k in range(1, 4):
            r.render(at((2.5 + 0.01 * k, 4.0, 5.0)))
            assert r.last_view.history and not r.last_view.same_camera()
            h = history_length(r)[geometry]
            assert h.max() <= 3 and np.median(h) == 3
        for _ in range(3):
            r.render(at((2.53, 4.0, 5.0)))
        assert history_length(r)[geometry].max() == 6
    finally:
        r.release()

"""Shortcuts of the passes that give the same frame (issue 22, sessions 6 and 7), each a
``RenderSettings`` field compared with the way before on one scene."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.engine.cone import Spotlight
from umbra.engine.frame import Camera
from umbra.engine.gl.renderer import Renderer
from umbra.engine.gl.settings import RenderSettings
from render_support import render_sequence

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


def test_half_resolution_direct_light_is_upsampled_to_nearly_the_full_one(gl_ctx, kit):
    from umbra.engine.gl.renderer import standard_renderer
    from umbra.engine.gl.settings import PRESETS

    fr = kit.frame(TOP, boxes=[BOX], spotlights=[LAMP])
    got = {}
    for scale in (1, 2):
        r = standard_renderer(gl_ctx, PRESETS["medium"].with_(width=128, height=96, direct_scale=scale))
        for _ in range(3):
            r.render(fr)
        got[scale] = r.read("final")[..., :3], r.targets.spec("direct").size
        r.release()
    assert got[1][1] == (128, 96) and got[2][1] == (64, 48)
    full, half = got[1][0], got[2][0]
    lit = full.mean(axis=2) > 0.35                 # the lamp's pool on the floor and the box
    assert lit.sum() > 200
    # the same picture but at the pool's rim and the box's edges, within a pixel
    assert np.abs(half - full).mean() < 1.0 / 255
    assert abs(half[lit].mean() - full[lit].mean()) < 0.01
    assert np.mean(np.abs(half - full).max(axis=2) > 8 / 255) < 0.03


def test_flat_gbuffer_varyings_give_the_same_targets(gl_ctx, kit):
    boxes = [BOX, ((1.0, 0.0, -2.0), (2.5, 2.0, -1.0))]
    fr = kit.frame(TOP, boxes=boxes, spotlights=[LAMP])
    got = {}
    for flat in (False, True):
        r = Renderer(gl_ctx, RenderSettings(width=96, height=64, ambient_hemi=0.5, hemi_in_albedo=True,
                                            gbuffer_flat=flat))
        r.render(fr)
        got[flat] = {t: r.read(t) for t in ("albedo", "normal", "depth")}
        r.release()
    assert len(np.unique(got[False]["albedo"][..., 3])) >= 3       # faces of several shades
    np.testing.assert_array_equal(got[True]["depth"], got[False]["depth"])
    np.testing.assert_allclose(got[True]["normal"], got[False]["normal"], atol=2e-3)
    np.testing.assert_allclose(got[True]["albedo"], got[False]["albedo"], atol=1.01 / 255)


def test_gbuffer_cleared_in_one_framebuffer_gives_the_same_targets(gl_ctx, kit):
    # a view with sky (depth cleared to far) and a box in the first frame only: any
    # target left uncleared would keep the box where the second frame sees the floor
    cam = Camera(eye=(0.0, 1.5, 6.0), target=(0.0, 1.0, 0.0))
    big = ((-1.0, 0.0, -1.0), (1.0, 2.0, 1.0))
    frames = [kit.frame(cam, boxes=[big], spotlights=[LAMP]), kit.frame(cam, boxes=[], spotlights=[LAMP])]
    got = {}
    for one in (False, True):
        r = Renderer(gl_ctx, RenderSettings(width=96, height=64, gbuffer_one_clear=one))
        seen = []
        for fr in frames:
            r.render(fr)
            seen.append({t: r.read(t) for t in ("albedo", "normal", "depth")})
        got[one] = seen
        r.release()
    before, after = got[False]
    far = after["depth"][..., 0].max()
    assert np.count_nonzero(after["depth"][..., 0] == far) > 100         # sky
    assert np.count_nonzero(before["depth"] != after["depth"]) > 100       # the box went
    for k in range(2):
        for t in ("albedo", "normal", "depth"):
            np.testing.assert_array_equal(got[True][k][t], got[False][k][t])


def test_gbuffer_without_the_boxes_back_faces_gives_the_same_targets(gl_ctx, kit):
    # boxes apart (no two faces in one plane: where faces touch, which one wins the depth
    # test is the draw order's), seen from above and from the side
    boxes = [BOX, ((1.0, 0.0, -2.0), (2.5, 2.0, -1.0)), ((-3.0, 0.0, 1.5), (-2.0, 0.7, 2.5))]
    for cam in (TOP, Camera(eye=(6.0, 2.0, 6.0), target=(0.0, 0.5, 0.0))):
        fr = kit.frame(cam, boxes=boxes, spotlights=[LAMP])
        got = {}
        for cull in (False, True):
            r = Renderer(gl_ctx, RenderSettings(width=96, height=64, gbuffer_cull=cull))
            r.render(fr)
            got[cull] = {t: r.read(t) for t in ("albedo", "normal", "depth", "direct")}
            r.release()
        depth = got[False]["depth"][..., 0]
        assert np.count_nonzero(depth < 0.9 * depth.max()) > 500          # boxes and floor
        for t in ("albedo", "normal", "depth", "direct"):
            np.testing.assert_array_equal(got[True][t], got[False][t])


def test_unlit_texels_from_the_ao_pass_give_the_same_effects(gl_ctx, kit):
    from umbra.engine.gl.settings import PRESETS

    # a lamp that stays, moves, stays (the history's light flag), seen by a panning camera
    frames = []
    for k, x in enumerate((0.0, 0.0, 0.4, 0.4, 0.4)):
        lamp = Spotlight(position=(x, 4.0, 0.0), direction=LAMP.direction, outer_angle=LAMP.outer_angle,
                         inner_angle=LAMP.inner_angle, range=LAMP.range, intensity=LAMP.intensity,
                         color=LAMP.color)
        cam = Camera(eye=(0.5 + 0.05 * k, 9.0, 6.0), target=TOP.target)
        frames.append(kit.frame(cam, boxes=[BOX], spotlights=[lamp]))
    got = {on: render_sequence(gl_ctx, PRESETS["medium"].with_(width=96, height=64,
                                                               vl_unlit_from_ao=on),
                               frames, ("effects_vl_tmp", "final"))
           for on in (False, True)}
    for (fx0, im0), (fx1, im1) in zip(got[False], got[True]):
        assert fx0[..., 1:].max() > 0.01                   # the beam is in the effects values
        np.testing.assert_array_equal(fx1, fx0)
        np.testing.assert_array_equal(im1, im0)


@pytest.mark.parametrize("effects_scale", [1, 2])
def test_straight_ao_loop_gives_the_same_ao(gl_ctx, kit, effects_scale):
    from umbra.engine.gl.renderer import standard_renderer
    from umbra.engine.gl.settings import PRESETS

    # boxes at the frame's edge too: samples off screen and outside the ball
    boxes = [BOX, ((1.0, 0.0, -2.0), (2.5, 2.0, -1.0)), ((-6.0, 0.0, -3.0), (-3.0, 1.5, 4.0))]
    fr = kit.frame(TOP, boxes=boxes, spotlights=[LAMP])
    base = PRESETS["medium"] if effects_scale == 2 else RenderSettings(ao_blur=False)
    got = {}
    for straight in (False, True):
        r = standard_renderer(gl_ctx, base.with_(width=96, height=64, ao_straight=straight))
        for _ in range(3):
            r.render(fr)
        got[straight] = r.read("ao" if effects_scale == 2 else "ao_raw"), r.read("final")
        r.release()
    ao = got[False][0][..., 0]
    assert ao.min() < 0.7 and ao.max() > 0.99             # occluded creases and open floor
    np.testing.assert_array_equal(got[True][0], got[False][0])
    np.testing.assert_array_equal(got[True][1], got[False][1])


@pytest.mark.parametrize("effects_scale", [1, 2])
def test_spiral_directions_by_rotation_give_nearly_the_same_ao(gl_ctx, kit, effects_scale):
    from umbra.engine.gl.renderer import standard_renderer
    from umbra.engine.gl.settings import PRESETS

    boxes = [BOX, ((1.0, 0.0, -2.0), (2.5, 2.0, -1.0)), ((-6.0, 0.0, -3.0), (-3.0, 1.5, 4.0))]
    fr = kit.frame(TOP, boxes=boxes, spotlights=[LAMP])
    base = PRESETS["medium"] if effects_scale == 2 else RenderSettings(ao_blur=False, ao_samples=16)
    got = {}
    for step in (False, True):
        r = standard_renderer(gl_ctx, base.with_(width=96, height=64, ao_spiral_step=step))
        for _ in range(3):
            r.render(fr)
        got[step] = r.read("ao" if effects_scale == 2 else "ao_raw")[..., 0]
        r.release()
    ao, stepped = got[False], got[True]
    assert ao.min() < 0.7 and ao.max() > 0.99             # occluded creases and open floor
    # a sample whose offset rounds the other way at float rounding moves by one pixel
    diff = np.abs(stepped - ao)
    assert diff.mean() < 1e-3 and np.mean(diff > 1e-3) < 0.02, (diff.mean(), np.mean(diff > 1e-3))


@pytest.mark.parametrize("view, scale", [("direct", 1), ("shadow", 1), ("final", 2), ("ao", 2)])
def test_render_views_of_the_direct_light_draw_it_at_full_size(view, scale):
    import argparse

    from umbra.commands.render import make_settings

    keys = ("ao_samples", "ao_radius", "vl_steps", "vl_density")
    args = argparse.Namespace(quality="medium", no_ao=False, no_vl=False, view=view,
                              **{k: None for k in keys})
    assert make_settings(args, (64, 48)).direct_scale == scale


def test_albedo_packed_beside_the_depth_gives_the_same_albedo_and_frame(gl_ctx):
    from umbra.engine.frame import FrameDescription
    from umbra.engine.gl.renderer import standard_renderer
    from umbra.engine.gl.settings import PRESETS

    # colours at the packing's edges: blue's top bit set and not (it travels in the
    # sign bit), full and zero channels; faces of several orientations (hemisphere input)
    boxes = np.array([BOX, ((1.0, 0.0, -2.0), (2.5, 2.0, -1.0)), ((-3.0, 0.0, 1.5), (-2.0, 0.7, 2.5)),
                      ((-2.5, 0.0, -2.5), (-1.5, 1.2, -1.5))], float)
    colors = np.array([(1.0, 0.0, 128 / 255), (0.0, 1.0, 127 / 255), (1.0, 1.0, 1.0), (0.2, 0.6, 0.9)])
    fr = FrameDescription(camera=Camera(eye=(5.0, 6.0, 7.0), target=(0.0, 0.5, 0.0)),
                          box_min=boxes[:, 0], box_max=boxes[:, 1], box_color=colors,
                          spotlights=(LAMP,), floor_min=np.array([-6.0, -6.0]),
                          floor_max=np.array([6.0, 6.0]), ambient=0.1)
    got = {}
    for packed in (False, True):
        r = standard_renderer(gl_ctx, PRESETS["medium"].with_(width=96, height=64, albedo_in_depth=packed))
        for _ in range(3):
            r.render(fr)
        spec = r.targets.spec("albedo")
        got[packed] = dict(final=r.read("final")[..., :3], albedo=r.read("albedo"), depth=r.read("depth"),
                           raw=r.targets.read("albedo"), spec=(spec.components, spec.dtype))
        r.release()
    old, new = got[False], got[True]
    assert old["spec"] == (4, "f1") and new["spec"] == (2, "f4")
    depth = old["depth"][..., 0]
    geo = depth < 0.999 * depth.max()
    assert 500 < geo.sum() < geo.size - 200                               # boxes, floor and sky
    # every colour of the scene is there, blue on both sides of 128
    blues = set(np.round(old["albedo"][geo][:, 2] * 255).astype(int))
    assert {127, 128, 255} <= blues
    # x: the linear depth but for its lowest bit; y: a normal finite float on geometry
    bits = new["raw"][..., 0].view(np.uint32) ^ depth.view(np.uint32)
    assert bits.max() <= 1 and bits[geo].any()                          # the input's low bit
    y = new["raw"][..., 1]
    assert np.all(np.isfinite(y)) and np.all(np.abs(y[geo]) >= np.finfo(np.float32).tiny)
    assert len(np.unique(old["albedo"][geo][:, 3])) >= 3                  # faces of several shades
    np.testing.assert_array_equal(new["albedo"][geo], old["albedo"][geo])
    assert np.all(new["albedo"][~geo][:, :3] == 0.0)                      # the sky: black
    # the resolve's depth a bit off at most: the same frame but for a rare rounding
    diff = np.abs(new["final"] - old["final"])
    assert diff.max() <= 1.01 / 255 and np.mean(diff > 0) < 0.01, (diff.max() * 255, np.mean(diff > 0))


def test_the_debug_view_of_a_packed_albedo_shows_its_colours(gl_ctx, kit, monkeypatch):
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    import pygame

    from umbra.engine.gl.renderer import standard_renderer
    from umbra.engine.gl.settings import PRESETS
    from umbra.game.view.hud import HudLayer

    pygame.font.init()
    size = (96, 64)
    fr = kit.frame(TOP, boxes=[BOX], spotlights=[LAMP], color=(0.9, 0.3, 0.6))
    r = standard_renderer(gl_ctx, PRESETS["medium"].with_(width=size[0], height=size[1], albedo_in_depth=True))
    r.render(fr)
    hud = HudLayer(gl_ctx, size)
    fbo = gl_ctx.simple_framebuffer(size)
    hud.show_view(fbo, r.targets.get("albedo"), "albedo")
    shown = np.frombuffer(fbo.read(components=3), np.uint8).reshape(size[1], size[0], 3)[::-1]
    want = np.round(r.read("albedo")[..., :3] * 255)
    assert len(np.unique(want.reshape(-1, 3), axis=0)) >= 2               # the box and the floor
    np.testing.assert_array_equal(shown, want)
    fbo.release(), r.release()


def test_shadow_maps_without_the_boxes_back_faces_are_the_same(gl_ctx, kit):
    # boxes off the floor and apart (no two faces in one plane, where the draw order
    # decides a tie), two lamps outside them
    boxes = [((-0.5, 0.2, -0.5), (0.5, 1.0, 0.5)), ((1.0, 0.3, -2.0), (2.5, 2.0, -1.0)),
             ((-3.0, 0.1, 1.5), (-2.0, 0.7, 2.5))]
    lamp2 = Spotlight(position=(-2.0, 3.0, -2.0), direction=(0.5, -1.0, 0.6), outer_angle=np.radians(40),
                      inner_angle=np.radians(25), range=9.0, intensity=10.0, color=(0.7, 0.8, 1.0))
    fr = kit.frame(Camera(eye=(6.0, 5.0, 6.0), target=(0.0, 0.5, 0.0)), boxes=boxes, spotlights=[LAMP, lamp2])
    got = {}
    for cull in (False, True):
        r = Renderer(gl_ctx, RenderSettings(width=96, height=64, shadow_size=256, shadow_cull=cull))
        r.render(fr)
        got[cull] = [r.read(f"shadow_map{i}") for i in range(2)], r.read("direct"), r.get("shadow").last_culled
        r.release()
    assert got[False][2] == 0 and got[True][2] == 2                      # both maps culled
    for a, b in zip(got[False][0], got[True][0]):
        near = a < np.quantile(a, 0.5)
        assert np.count_nonzero(a < 1.0) > 1000 and near.sum() > 1000     # the maps see the scene
        # where a front and a back face meet at a silhouette (the floor slab's rim) a
        # texel may take the other's depth: a few texels, a few 1e-4 of the depth apart
        diff = np.abs(a - b)
        assert np.mean(diff > 0) < 0.01 and diff.max() < 5e-4, (np.mean(diff > 0), diff.max())
    np.testing.assert_allclose(got[True][1], got[False][1], atol=2e-3)


def test_a_lamp_inside_a_box_keeps_both_sides_of_the_boxes_in_its_shadow_map(gl_ctx, kit):
    from umbra.engine.gl.passes.shadow import near_boxes

    shell = ((-1.0, 0.0, -1.0), (1.0, 2.5, 1.0))                          # the lamp (y = 2) inside
    inner = Spotlight(position=(0.0, 2.0, 0.0), direction=(0.2, -1.0, 0.1), outer_angle=np.radians(50),
                      inner_angle=np.radians(30), range=8.0, intensity=14.0, color=(1.0, 1.0, 1.0))
    fr = kit.frame(Camera(eye=(5.0, 6.0, 5.0), target=(0.0, 0.0, 0.0)), boxes=[shell], spotlights=[inner])
    got = {}
    for cull in (False, True):
        r = Renderer(gl_ctx, RenderSettings(width=96, height=64, shadow_size=256, shadow_cull=cull))
        r.render(fr)
        got[cull] = r.read("shadow_map0"), r.read("direct"), r.get("shadow").last_culled
        r.release()
    assert got[True][2] == 0                                              # drawn with both sides
    np.testing.assert_array_equal(got[True][0], got[False][0])
    np.testing.assert_array_equal(got[True][1], got[False][1])
    assert np.count_nonzero(got[True][0] < 1.0) == got[True][0].size      # the box all round
    # the test itself: inside, and within the near plane's reach of a face, count as near
    lo, hi = np.array([[-1.0, 0.0, -1.0]]), np.array([[1.0, 2.5, 1.0]])
    assert near_boxes((0.0, 2.0, 0.0), 0.02, lo, hi)
    assert near_boxes((0.0, 2.51, 0.0), 0.02, lo, hi)
    assert not near_boxes((0.0, 2.6, 0.0), 0.02, lo, hi)

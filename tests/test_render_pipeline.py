"""Deferred pipeline: direct light vs umbra.engine.cone, shadows vs umbra.engine.occlusion, culling,
finite buffers for hard cameras, pass insertion. Numbers from 128x96 read-backs."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.engine.cone import Spotlight, exposure
from umbra.engine.frame import Camera
from umbra.engine.gl.passes.base import Pass
from umbra.engine.gl.renderer import Renderer, light_reaches_view, frustum_planes
from umbra.engine.gl.settings import RenderSettings

pytestmark = pytest.mark.gl

SETTINGS = RenderSettings(width=128, height=96, shadow_size=512, ao_samples=8)
LAMP = Spotlight(position=(0.0, 4.0, 0.0), direction=(0.3, -1.0, 0.2), outer_angle=np.radians(35),
                 inner_angle=np.radians(20), range=8.0, intensity=14.0, color=(1.0, 0.8, 0.6))
TOP = Camera(eye=(0.5, 9.0, 6.0), target=(0.8, 0.0, 0.5))


@pytest.fixture
def renderer(gl_ctx):
    r = Renderer(gl_ctx, SETTINGS)
    yield r
    r.release()


def test_direct_light_matches_cone_model(renderer, kit):
    view = renderer.render(kit.frame(TOP, spotlights=[LAMP]))
    pw, nw, mask = kit.world_positions(renderer, view)
    direct = renderer.read("direct")[..., :3].astype(float)
    floor = mask & (nw[..., 1] > 0.99)
    e = exposure(LAMP, pw[floor])
    to_light = np.asarray(LAMP.position) - pw[floor]
    cos = np.maximum(0, np.sum(nw[floor] * to_light, axis=1) / np.linalg.norm(to_light, axis=1))
    expect = np.asarray(LAMP.color)[None] * (e * cos)[:, None]
    got = direct[floor]
    inside = e > 1e-3
    assert inside.sum() > 500, "test scene must put a sizeable pool on screen"
    rel = np.abs(got[inside] - expect[inside]) / expect[inside]
    # 1 % plus one half-float ulp of the pool's brightest value
    assert np.all(np.abs(got[inside] - expect[inside]) <= 0.01 * expect[inside] + 1e-3 * expect.max()), rel.max()
    outside = e == 0
    assert outside.sum() > 500
    assert np.all(got[outside] == 0.0)


def test_shadow_behind_box_matches_occlusion(renderer, kit):
    from umbra.engine import occlusion
    box = [[-0.1, 1.5, -1.2], [1.1, 1.9, -0.1]]   # a floating slab under the lamp
    # seen from the far side of its shadow, so the slab does not hide it
    cam = Camera(eye=(5.0, 8.0, -5.0), target=(1.2, 0.0, -0.6))
    fr = kit.frame(cam, boxes=[box], spotlights=[LAMP])
    view = renderer.render(fr)
    pw, nw, mask = kit.world_positions(renderer, view)
    shadow = renderer.read("shadow").astype(float)
    # The floor only: the slab's top, reconstructed from depth, lies up to ~1e-6 m
    # inside the slab, where exact occlusion (no end tolerance) rightly says "blocked".
    floor = mask & (nw[..., 1] > 0.99) & (shadow[..., 1] > 0) & (np.abs(pw[..., 1]) < 0.01)
    pts = pw[floor]
    occ = occlusion.Occluders(fr.box_min, fr.box_max, ())
    cpu = occlusion.visibility(occ, LAMP, pts) > 0.5
    # away from shadow edges: the CPU answer is the same 8 cm to every side
    same = np.ones(len(pts), bool)
    for dx, dz in ((0.08, 0), (-0.08, 0), (0, 0.08), (0, -0.08)):
        same &= (occlusion.visibility(occ, LAMP, pts + [dx, 0, dz]) > 0.5) == cpu
    gpu = shadow[floor][:, 0] / shadow[floor][:, 1] > 0.5
    assert (~cpu[same]).sum() > 100, "the box must cast a visible shadow"
    agree = np.mean(gpu[same] == cpu[same])
    assert agree >= 0.98, agree
    # and the shadowed floor gets no direct light
    direct = renderer.read("direct")[..., 0][floor]
    assert np.all(direct[same & ~cpu] < 1e-3)


def test_light_that_cannot_reach_view_is_culled(renderer, kit):
    behind = Spotlight(position=(0.5, 3.0, 20.0), direction=(0, -1, 0.2), outer_angle=0.4,
                       inner_angle=0.3, range=5.0, intensity=10.0, color=(1, 1, 1))
    view = renderer.render(kit.frame(TOP, spotlights=[behind, LAMP]))
    assert view.culled == 1 and len(view.lights) == 1 and view.lights[0].light is LAMP
    assert not renderer.targets.has("shadow_map1")
    planes = frustum_planes(view.view_proj)
    assert light_reaches_view(LAMP, planes) and not light_reaches_view(behind, planes)
    # culled alone: no shadow map drawn, no direct light
    view = renderer.render(kit.frame(TOP, spotlights=[behind]))
    assert view.lights == () and np.all(renderer.read("direct") == 0)


HARD_CAMERAS = {
    "inside-box": Camera(eye=(0.0, 0.5, 0.0), target=(1.0, 0.4, 0.3)),
    "inside-cone": Camera(eye=(0.6, 2.0, 0.4), target=(1.0, 0.0, 0.6)),
    "at-apex": Camera(eye=LAMP.position, target=(0.3, 3.0, 0.2)),
    "grazing-floor": Camera(eye=(-3.0, 0.051, 0.0), target=(3.0, 0.05, 0.3)),
    "straight-down": Camera(eye=(0.0, 6.0, 0.0), target=(0.0, 0.0, 0.0)),
}


@pytest.mark.parametrize("cam", sorted(HARD_CAMERAS))
def test_no_nan_or_inf_in_any_buffer(renderer, kit, cam):
    boxes = [[[-0.5, 0.0, -0.5], [0.5, 1.0, 0.5]], [[1.5, 0, 1.0], [2.0, 2.0, 3.0]]]
    renderer.render(kit.frame(HARD_CAMERAS[cam], boxes=boxes, spotlights=[LAMP]))
    for name in renderer.targets.names():
        data = renderer.read(name)
        assert np.all(np.isfinite(data)), f"{cam}: non-finite values in {name}"


def test_inserted_pass_feeds_resolve(renderer, kit, gl_ctx):
    class Glow(Pass):
        name = "volumetric"
        writes = ("volumetric",)

        def resize(self, w, h):
            self.targets.ensure("volumetric", (w, h), 4, "f2")

        def execute(self, frame, view):
            self.targets.framebuffer(("volumetric",)).clear(0.5, 0.5, 0.5, 0.0)

    fr = kit.frame(TOP, spotlights=[LAMP])
    renderer.render(fr)
    before = renderer.read("final")
    glow = renderer.insert_after("spotlights", Glow)
    assert [p.name for p in renderer.passes].index("volumetric") == 5
    renderer.render(fr)
    assert np.all(renderer.read("final")[..., :3] > before[..., :3] + 0.1)
    glow.enabled = False
    renderer.render(fr)
    assert np.allclose(renderer.read("final"), before)
    assert "volumetric" in renderer.view_names()


def test_resize_and_read_shapes(renderer, kit):
    renderer.resize(64, 40)
    renderer.render(kit.frame(TOP, spotlights=[LAMP]))
    assert renderer.read("final").shape == (40, 64, 4)
    assert renderer.read("depth").shape == (40, 64, 1)
    assert renderer.read("shadow_map").shape == (512, 512, 1)


@pytest.mark.parametrize("clock", ["wall", "gpu"])
def test_timed_render_reports_every_enabled_pass(renderer, kit, clock):
    renderer.render(kit.frame(TOP, spotlights=[LAMP]), timed=clock)
    enabled = {p.name for p in renderer.passes if p.enabled}
    assert set(renderer.pass_times) == enabled
    assert all(np.isfinite(t) and t >= 0 for t in renderer.pass_times.values())
    assert sum(renderer.pass_times.values()) > 0


def test_timed_render_rejects_an_unknown_clock(renderer, kit):
    with pytest.raises(ValueError, match="timed"):
        renderer.render(kit.frame(TOP), timed="sundial")

"""FXAA pass (RenderSettings.fxaa) and the normal-dependent ambient (ambient_hemi)."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.engine.frame import Camera
from umbra.engine.gl.passes.resolve import AMBIENT_AXIS
from umbra.engine.gl.renderer import standard_renderer
from umbra.engine.gl.settings import RenderSettings

pytestmark = pytest.mark.gl

S = RenderSettings(width=128, height=96, shadow_size=256, ao=False, vl=False)
CAM = Camera(eye=(3.0, 3.0, 4.0), target=(0.0, 0.4, 0.0))
# a box turned 30 degrees in view: its silhouette edges are diagonal, stair-stepped
BOX = [[-0.6, 0.0, -0.6], [0.6, 1.2, 0.6]]


def render(ctx, kit, settings, ambient=0.8):
    r = standard_renderer(ctx, settings)
    try:
        r.render(kit.frame(CAM, boxes=[BOX], ambient=ambient, color=(0.9, 0.9, 0.9)))
        return {n: r.read(n) for n in ("final", "ldr") if r.targets.has(n)}
    finally:
        r.release()


def test_fxaa_smooths_edges_and_leaves_flat_areas(gl_ctx, kit):
    plain = render(gl_ctx, kit, S)["final"][..., :3]
    out = render(gl_ctx, kit, S.with_(fxaa=True))
    aa, ldr = out["final"][..., :3], out["ldr"][..., :3]
    assert np.array_equal(ldr, plain)                 # the resolve is unchanged, into ldr
    lum = ldr.mean(-1)
    gy, gx = np.gradient(lum)
    edge = np.hypot(gx, gy) > 0.1
    flat = ~edge
    for _ in range(2):                                # and away from any edge
        flat[1:-1, 1:-1] &= flat[:-2, 1:-1] & flat[2:, 1:-1] & flat[1:-1, :-2] & flat[1:-1, 2:]
    assert edge.sum() > 100 and flat.sum() > 2000
    # flat areas pass through (within the 8-bit rounding of the filtered re-read)
    assert np.abs(aa[flat] - ldr[flat]).max() <= 1.5 / 255
    # along edges, FXAA puts in-between values: a step becomes a ramp, which spreads the
    # same contrast over more pixels, so the gradient energy drops
    energy = lambda img: (np.diff(img.mean(-1), axis=1) ** 2).sum() + (np.diff(img.mean(-1), axis=0) ** 2).sum()
    assert energy(aa) < 0.85 * energy(ldr), (energy(aa), energy(ldr))
    assert np.abs(aa[edge] - ldr[edge]).max() > 0.05


@pytest.mark.parametrize("effects_scale", [1, 2])
def test_hemisphere_ambient_tells_faces_apart(gl_ctx, kit, effects_scale):
    s = S.with_(effects_scale=effects_scale, upsample_normals=False)
    flat = render(gl_ctx, kit, s, ambient=0.3)["final"][..., :3]
    hemi = render(gl_ctx, kit, s.with_(ambient_hemi=0.5), ambient=0.3)["final"][..., :3]
    r = standard_renderer(gl_ctx, S)
    try:
        r.render(kit.frame(CAM, boxes=[BOX], ambient=0.8))
        pw, nw, mask = kit.world_positions(r, r.last_view)
    finally:
        r.release()
    box = mask & (pw[..., 1] > 0.02)
    faces = {"top": box & (nw[..., 1] > 0.9), "+x": box & (nw[..., 0] > 0.9), "+z": box & (nw[..., 2] > 0.9)}
    assert all(m.sum() > 50 for m in faces.values())
    shade = {k: hemi[m].mean() for k, m in faces.items()}
    flat_shade = {k: flat[m].mean() for k, m in faces.items()}
    # flat ambient: every face the same shade (a silhouette); hemisphere: three shades,
    # ordered as their normals' cosine to the sky axis (top > +z > +x for this axis)
    assert max(flat_shade.values()) - min(flat_shade.values()) < 2 / 255
    assert AMBIENT_AXIS[1] > AMBIENT_AXIS[2] > AMBIENT_AXIS[0] > 0
    assert shade["top"] > shade["+z"] + 4 / 255 and shade["+z"] > shade["+x"] + 3 / 255, shade
    # the model's mean over the sphere is the flat ambient: 1 + h n.a averages to 1
    n = np.random.default_rng(0).normal(size=(200000, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    assert abs(np.mean(1 + 0.5 * n @ np.asarray(AMBIENT_AXIS)) - 1) < 0.005


@pytest.mark.parametrize("effects_scale", [1, 2])
def test_hemisphere_input_from_albedo_alpha_gives_the_same_frame(gl_ctx, kit, effects_scale):
    # RenderSettings.hemi_in_albedo: the G-buffer writes 0.5 + 0.5 n_world . axis into
    # albedo's alpha and the resolve uses it instead of the normal: within the 8 bits'
    # rounding and the dither, the same frame
    s = S.with_(effects_scale=effects_scale, upsample_normals=False, ambient_hemi=0.5)
    want = render(gl_ctx, kit, s, ambient=0.3)["final"][..., :3]
    got = render(gl_ctx, kit, s.with_(hemi_in_albedo=True), ambient=0.3)["final"][..., :3]
    assert np.abs(got - want).max() <= 1.01 / 255
    r = standard_renderer(gl_ctx, s.with_(hemi_in_albedo=True))
    try:
        r.render(kit.frame(CAM, boxes=[BOX], ambient=0.3))
        alpha = r.read("albedo")[..., 3]
        pw, nw, mask = kit.world_positions(r, r.last_view)
    finally:
        r.release()
    top = mask & (pw[..., 1] > 0.02) & (nw[..., 1] > 0.9)
    assert top.sum() > 50
    np.testing.assert_allclose(alpha[top], 0.5 + 0.5 * AMBIENT_AXIS[1], atol=0.6 / 255)

"""The reduced-resolution pipeline's upsample keeps depth edges: a box edge over a far,
brightly lit floor gets none of the floor's light (no halo), and the floor next to the
box none of the box's shade, compared with the same effects at full resolution; with the
plane fit, by depth alone, and by depth alone with the cut-off weights
(``upsample_nearest_depth``)."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.engine.cone import Spotlight
from umbra.engine.frame import Camera
from umbra.engine.gl.renderer import standard_renderer
from umbra.engine.gl.settings import RenderSettings

pytestmark = pytest.mark.gl

SIZE = (160, 120)
# Converged effects either way, so that only the resolution differs: many samples, no
# blur or filter, no temporal.
FULL = RenderSettings(width=SIZE[0], height=SIZE[1], shadow_size=512, ao_samples=64, ao_blur=False,
                      vl_steps=64, vl_half_res=False, vl_filter=0.0, vl_density=1.0)
HALF = FULL.with_(effects_scale=2, vl_scale=2)
# A tall box close to the camera; behind it, far away, a floor in a strong beam.
CAM = Camera(eye=(0.0, 1.5, 6.0), target=(0.0, 1.0, 0.0), near=0.05)
BOX = [[-3.0, 0.0, 3.0], [0.03, 3.0, 3.6]]           # its right edge crosses the view
BEAM = Spotlight(position=(1.5, 4.0, -6.0), direction=(0.0, -1.0, 0.15), outer_angle=np.radians(40),
                 inner_angle=np.radians(30), range=12.0, intensity=40.0, color=(1.0, 1.0, 1.0))


def render(ctx, kit, settings):
    r = standard_renderer(ctx, settings)
    try:
        r.render(kit.frame(CAM, boxes=[BOX], spotlights=[BEAM], ambient=0.4, floor=40.0))
        return r.read("final")[..., :3], r.read("depth")[..., 0]
    finally:
        r.release()


@pytest.mark.parametrize("normals, nearest", [(True, False), (False, False), (False, True)])
def test_upsampled_effects_keep_the_box_edge(gl_ctx, kit, normals, nearest):
    full, depth = render(gl_ctx, kit, FULL)
    half, _ = render(gl_ctx, kit, HALF.with_(upsample_normals=normals, upsample_nearest_depth=nearest))
    near = depth < 3.5
    # the silhouette: columns where the box (near) meets the far floor
    edge = np.zeros_like(near)
    edge[:, :-1] |= near[:, :-1] != near[:, 1:]
    edge[:, 1:] |= near[:, :-1] != near[:, 1:]
    band = np.zeros_like(near)
    for dx in range(-3, 4):
        band |= np.roll(edge, dx, axis=1)
    band[:, :4] = band[:, -4:] = False
    lum = lambda img: img.mean(axis=-1)
    # rows where the beam is bright right behind the edge
    rows = np.any(band & ~near & (lum(full) > 0.75), axis=1)
    band &= rows[:, None]
    # (the floor, not the sky: against the sky the cone's own outline is what the half
    # resolution march blurs, not a depth edge)
    box_side, floor_side = band & near, band & ~near & (depth < 100.0)
    assert box_side.sum() > 50 and floor_side.sum() > 50
    # the two sides really differ (a halo would be visible): > 40 levels of 255
    assert lum(full)[floor_side].mean() - lum(full)[box_side].mean() > 40 / 255
    # and the half-resolution effects follow the full-resolution ones on both sides:
    # the box edge gets no floor light, the floor edge keeps it
    diff = np.abs(lum(half) - lum(full))
    assert diff[box_side].mean() < 2 / 255 and diff[floor_side].mean() < 4 / 255
    assert np.quantile(diff[box_side | floor_side], 0.99) < 16 / 255
    # right at the silhouette (the pixel on each side of it), where a plain bilinear
    # upsample blends the two surfaces half and half
    at_edge = edge & band
    assert diff[at_edge & near].mean() < 2 / 255 and diff[at_edge & ~near & (depth < 100)].mean() < 6 / 255
    # no bright fringe on the box anywhere along the edge
    assert lum(half)[box_side].max() < lum(full)[box_side].max() + 8 / 255

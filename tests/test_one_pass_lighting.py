"""One-pass lighting (RenderSettings.lighting = "one_pass", engine/gl/light_batch.py): the
resolve shades the visible spotlights itself, tile groups by light set; the image equals
the deferred cone volumes' within rounding, with more lights than a batch too."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.engine.cone import Spotlight
from umbra.engine.frame import Camera
from umbra.engine.gl.light_batch import LIGHT_SLOTS, TILE, cone_hull_view, hull_rect, tile_groups
from umbra.engine.gl.settings import PRESETS

CAM = Camera(eye=(3.0, 4.5, 7.0), target=(0.0, 0.5, 0.0))


def lamp(x, z, angle=30.0):
    return Spotlight(position=(x, 3.5, z), direction=(0.1, -1.0, 0.05), outer_angle=np.radians(angle),
                     inner_angle=np.radians(angle * 0.6), range=6.0, intensity=9.0)


def test_tile_groups_hold_every_tile_once():
    rects = np.array([[0, 0, 50, 40], [30, 20, 100, 64], [0, 0, 100, 64]], np.float32)
    groups = tile_groups(rects, (100, 64))
    tiles = np.concatenate([v.reshape(-1, 6, 2)[:, 0] for _, v in groups])
    assert len(tiles) == len({tuple(t) for t in tiles}) == 4 * 2
    for which, v in groups:
        for corner in v.reshape(-1, 6, 2)[:, 0]:
            inside = [i for i, (a, b, c, d) in enumerate(rects)
                      if corner[0] < c and corner[0] + TILE > a and corner[1] < d and corner[1] + TILE > b]
            assert tuple(inside) == which
    assert np.all(np.concatenate([v for _, v in groups]) <= [100, 64])


def test_hull_rect_holds_the_lit_volume():
    light = lamp(0.3, -0.2)
    view = CAM.view_matrix()
    proj = CAM.projection_matrix(160 / 96)
    rect = hull_rect(cone_hull_view(light, view), proj, (160, 96), CAM.near)
    rng = np.random.default_rng(1)
    d = rng.normal(size=(4000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    pts = np.asarray(light.position) + d * rng.uniform(0, light.range, (4000, 1))   # in the ball
    axis = np.asarray(light.direction) / np.linalg.norm(light.direction)
    inside = d @ axis >= np.cos(light.outer_angle)                                  # and the cone
    clip = np.c_[pts[inside], np.ones(inside.sum())] @ (proj @ view).T
    px = (clip[:, :2] / clip[:, 3:4] * 0.5 + 0.5) * (160, 96)
    assert np.all(px >= rect[:2] - 1e-3) and np.all(px <= rect[2:] + 1e-3)
    assert 0 < (rect[2] - rect[0]) * (rect[3] - rect[1]) < 0.6 * 160 * 96   # tighter than the view


@pytest.mark.gl
@pytest.mark.parametrize("n_lights", [2, LIGHT_SLOTS + 3])
def test_one_pass_matches_the_deferred_cone_volumes(gl_ctx, kit, n_lights):
    from umbra.engine.gl.renderer import standard_renderer

    xs = np.linspace(-4.0, 4.0, n_lights)
    lights = [lamp(x, 0.5 * np.sin(3 * x)) for x in xs]
    boxes = [[[-1.0, 0.0, -1.5], [0.2, 0.8, -0.5]], [[0.4, 0.0, 0.4], [1.0, 1.2, 1.0]]]
    frame = kit.frame(CAM, boxes=boxes, spotlights=lights, ambient=0.2)
    out = {}
    for mode in ("deferred", "one_pass"):
        # (the deferred lights at full resolution, as the one-pass lighting shades them)
        r = standard_renderer(gl_ctx, PRESETS["medium"].with_(width=160, height=96, lighting=mode,
                                                              direct_scale=1))
        try:
            for _ in range(3):
                r.render(frame)
            out[mode] = r.read("final")[..., :3]
            if mode == "one_pass":
                assert r.get("resolve").last_groups > 1        # tiles split by light sets
        finally:
            r.release()
    diff = np.abs(out["one_pass"] - out["deferred"]) * 255
    assert out["deferred"].max() > 0.5                         # lit
    assert diff.mean() < 0.2 and np.quantile(diff, 0.999) < 8.0

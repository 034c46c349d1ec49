"""Shadow-map cache: the same buffers with and without it over a moving sequence, the
maps re-rendered only when a light's shadow camera or the geometry it sees changes."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.engine.cone import Spotlight
from umbra.engine.frame import Camera
from umbra.engine.gl.renderer import frustum_planes, light_reaches_view, standard_renderer
from umbra.engine.gl.settings import RenderSettings

pytestmark = pytest.mark.gl

SETTINGS = RenderSettings(width=128, height=96, shadow_size=512, ao_samples=8)
LAMP = Spotlight(position=(0.0, 4.0, 0.0), direction=(0.3, -1.0, 0.2), outer_angle=np.radians(35),
                 inner_angle=np.radians(20), range=8.0, intensity=14.0, color=(1.0, 0.8, 0.6))
SIDE_LAMP = Spotlight(position=(5.0, 4.0, -3.0), direction=(0.0, -1.0, 0.1), outer_angle=np.radians(30),
                      inner_angle=np.radians(20), range=6.0, intensity=10.0)
TOP = Camera(eye=(0.5, 9.0, 6.0), target=(0.8, 0.0, 0.5))
# looks away to -x: SIDE_LAMP (at x = 5) is culled, LAMP still reaches the view
AWAY = Camera(eye=(-1.0, 5.0, 4.0), target=(-8.0, 0.0, 3.0))
PILLAR = [[-3.0, 0.0, -3.0], [-2.5, 2.0, -2.5]]
FAR_BOX = [[30.0, 0.0, 30.0], [31.0, 1.0, 31.0]]
NEAR_BOX = [[0.4, 0.0, 0.4], [1.0, 1.2, 1.0]]       # inside LAMP's beam


def guard(t: float) -> Spotlight:
    return Spotlight(position=(-3.0 + 0.6 * t, 1.5, 2.0), direction=(1.0, -0.5, -0.3 * t),
                     outer_angle=np.radians(25), inner_angle=np.radians(15), range=7.0,
                     intensity=8.0, color=(0.7, 0.8, 1.0))


def sequence(kit):
    """(frame, expected map renders with the cache) for each step."""
    lights = lambda t: [LAMP, SIDE_LAMP, guard(t)]
    return [
        (kit.frame(TOP, boxes=[PILLAR, FAR_BOX], spotlights=lights(0)), 3),   # cold
        (kit.frame(TOP, boxes=[PILLAR, FAR_BOX], spotlights=lights(1)), 1),   # guard moved
        (kit.frame(AWAY, boxes=[PILLAR, FAR_BOX], spotlights=lights(2)), 1),  # side lamp leaves
        (kit.frame(TOP, boxes=[PILLAR, FAR_BOX], spotlights=lights(3)), 1),   # ... re-enters: cached
        (kit.frame(TOP, boxes=[PILLAR, NEAR_BOX], spotlights=lights(3)), 2),  # box into LAMP's (and the guard's) view
        (kit.frame(TOP, boxes=[PILLAR, NEAR_BOX], spotlights=lights(3)), 0),  # nothing changed
        (kit.frame(TOP, boxes=[PILLAR, FAR_BOX], spotlights=lights(3)), 2),   # box leaves again
    ]


@pytest.fixture
def pair(gl_ctx):
    cached = standard_renderer(gl_ctx, SETTINGS)
    plain = standard_renderer(gl_ctx, SETTINGS.with_(shadow_cache=False))
    yield cached, plain
    cached.release(), plain.release()


def test_cache_gives_identical_buffers(pair, kit):
    cached, plain = pair
    shadow_c, shadow_p = cached.get("shadow"), plain.get("shadow")
    prev_direct = None
    for step, (fr, expect_renders) in enumerate(sequence(kit)):
        vc, vp = cached.render(fr), plain.render(fr)
        assert len(vc.lights) == len(vp.lights)
        assert shadow_p.last_renders == len(vp.lights)
        assert shadow_c.last_renders == expect_renders, step
        for name in ("direct", "shadow", "volumetric", "final"):
            a, b = cached.read(name), plain.read(name)
            assert np.array_equal(a, b), f"step {step}: {name} differs by {np.abs(a - b).max()}"
        for i in range(len(vc.lights)):
            assert np.array_equal(cached.read(f"shadow_map{i}"), plain.read(f"shadow_map{i}")), (step, i)
        assert not cached.targets.has(f"shadow_map{len(vc.lights)}")
        direct = cached.read("direct")
        if step == 4:     # the box moved into the lamp's beam: the shadow must show
            assert not np.array_equal(direct, prev_direct)
        prev_direct = direct
    # the AWAY step really culled the side lamp and kept the others
    planes = frustum_planes(cached.view_info(sequence(kit)[2][0]).view_proj)
    assert light_reaches_view(LAMP, planes) and not light_reaches_view(SIDE_LAMP, planes)


def test_static_scene_second_frame_renders_no_shadow_map(pair, kit):
    cached, _ = pair
    fr = kit.frame(TOP, boxes=[PILLAR, NEAR_BOX], spotlights=[LAMP, SIDE_LAMP])
    shadow = cached.get("shadow")
    cached.render(fr)
    assert shadow.last_renders == 2
    cached.render(fr)
    assert shadow.last_renders == 0 and shadow.last_hits == 2
    # intensity and colour do not change the map
    dimmer = Spotlight(position=LAMP.position, direction=LAMP.direction, outer_angle=LAMP.outer_angle,
                       inner_angle=LAMP.inner_angle, range=LAMP.range, intensity=3.0)
    cached.render(kit.frame(TOP, boxes=[PILLAR, NEAR_BOX], spotlights=[dimmer, SIDE_LAMP]))
    assert shadow.last_renders == 0
    shadow.invalidate()
    cached.render(fr)
    assert shadow.last_renders == 2
    assert shadow.renders == 4


def test_cache_slots_stay_bounded(pair, kit):
    cached, _ = pair
    shadow = cached.get("shadow")
    for t in range(12):     # a new key every frame
        cached.render(kit.frame(TOP, spotlights=[LAMP, guard(t * 0.1)]))
    slots = [n for n in cached.targets.names() if n.startswith("shadow_cache")]
    assert len(slots) <= 2 + 4
    assert shadow.last_renders == 1


def _reference_blur(ao_raw, depth, normal, inv_proj, far, radius, tol):
    """numpy version of the three-fetch-per-tap blur this pass had before it packed its
    inputs (two axes, intermediate rounded to half like the old R16F ao_blur_tmp)."""
    h, w = depth.shape
    xs = (np.arange(w) + 0.5) / w * 2 - 1
    ys = (np.arange(h) + 0.5) / h * 2 - 1       # GL row order (row 0 at the bottom)
    ndc = np.stack(np.broadcast_arrays(xs[None, :], ys[:, None], 1.0, 1.0), axis=-1)
    ray = ndc @ inv_proj.T
    ray = ray[..., :3] / ray[..., 3:]
    ray = ray / -ray[..., 2:3]
    p = ray * depth[..., None]
    sigma = max(0.5, radius / 2.0)
    src = ao_raw
    for axis in (1, 0):                         # x first, then y
        asum, wsum = src.copy(), np.ones_like(src)
        for i in range(-radius, radius + 1):
            if i == 0:
                continue
            sh = [0, 0]
            sh[axis] = i
            valid = np.zeros((h, w), bool)
            ys_, xs_ = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
            qy, qx = ys_ + sh[0], xs_ + sh[1]
            valid = (qy >= 0) & (qy < h) & (qx >= 0) & (qx < w)
            qy, qx = np.clip(qy, 0, h - 1), np.clip(qx, 0, w - 1)
            pq, nq, aq = p[qy, qx], normal[qy, qx], src[qy, qx]
            g = np.exp(-i * i / (2 * sigma * sigma))
            w_plane = np.maximum(0, 1 - np.abs(np.sum((pq - p) * normal, -1)) / (tol * depth))
            c = np.maximum(0, np.sum(nq * normal, -1)) ** 8
            wt = np.where(valid, g * w_plane * c, 0.0)
            wsum += wt
            asum += wt * aq
        out = np.where(depth >= 0.999 * far, src, asum / wsum)
        src = out.astype(np.float16).astype(np.float64) if axis == 1 else out
    return src


def test_packed_blur_matches_three_fetch_blur(gl_ctx, kit):
    from umbra.engine.gl.passes.blur import BLUR_PLANE_TOL

    r = standard_renderer(gl_ctx, SETTINGS)
    try:
        view = r.render(kit.frame(TOP, boxes=[PILLAR, NEAR_BOX, [[-1, 0, 1], [0, 0.6, 3]]],
                                  spotlights=[LAMP]))
        gl = lambda name: r.read(name)[::-1].astype(np.float64)   # GL row order
        ref = _reference_blur(gl("ao_raw")[..., 0], gl("depth")[..., 0], gl("normal")[..., :3],
                              view.inv_proj.astype(np.float64), view.far,
                              SETTINGS.ao_blur_radius, BLUR_PLANE_TOL)
        got = gl("ao")[..., 0]
        assert np.abs(gl("ao_raw")[..., 0] - ref).max() > 0.05     # the blur does something
        assert np.abs(got - ref).max() <= 1e-3
    finally:
        r.release()

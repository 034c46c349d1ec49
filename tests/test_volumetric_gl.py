"""Volumetric pass on llvmpipe against the numpy references of umbra.engine.volumetric_ref.

Closed form (hard-edged cone, no shadows, plain inverse-square falloff), adaptive
quadrature (real falloffs, a box shadowing the beam) and hard camera placements, all
from small read-backs (64 x 48) of ``volumetric_raw`` at full resolution.
"""

from __future__ import annotations

import numpy as np
import pytest

from umbra.engine import volumetric_ref as ref
from umbra.engine.cone import Spotlight
from umbra.engine.frame import Camera
from umbra.engine.gl.passes.volumetric import VolumetricPass
from umbra.engine.gl.renderer import Renderer
from umbra.engine.gl.settings import RenderSettings

pytestmark = pytest.mark.gl

W, H = 64, 48
BASE = RenderSettings(width=W, height=H, shadow_size=1024, ao=False, ao_blur=False,
                      vl_half_res=False, vl_filter=0.0, vl_density=0.3)
HARD = Spotlight(position=(0.0, 3.5, 0.0), direction=(0.3, -1.0, 0.2),
                 outer_angle=np.radians(35), inner_angle=np.radians(35), range=6.0,
                 intensity=10.0, color=(1.0, 0.8, 0.6))
SOFT = Spotlight(position=(0.0, 3.5, 0.0), direction=(0.3, -1.0, 0.2),
                 outer_angle=np.radians(35), inner_angle=np.radians(22), range=6.0,
                 intensity=10.0, color=(1.0, 0.8, 0.6))
SIDE = Camera(eye=(6.0, 2.0, 7.0), target=(0.3, 1.5, 0.2), fov_y=60.0)
BOX = [[-0.35, 1.7, -0.3], [0.45, 2.1, 0.4]]   # floating slab in the beam, under the lamp


def render(ctx, kit, camera, lights, boxes=(), **changes):
    """Render one frame; returns (renderer, volumetric pass, view)."""
    st = BASE.with_(**changes)
    r = Renderer(ctx, st)
    names = [p.name for p in r.passes]
    vp = r.get("volumetric") if "volumetric" in names else r.insert_after("spotlights", VolumetricPass)
    fr = kit.frame(camera, boxes=boxes, spotlights=lights)
    view = r.render(fr)
    return r, vp, view, fr


def pixel_rays(r, view):
    """Eye, (H, W, 3) world directions and (H, W) t_max of every pixel, as the shader has them."""
    depth = r.read("depth")[..., 0].astype(float)
    xs = (np.arange(W) + 0.5) / W * 2 - 1
    ys = 1 - (np.arange(H) + 0.5) / H * 2            # row 0 is the top of the image
    ndc = np.stack(np.broadcast_arrays(xs[None, :], ys[:, None], 1.0, 1.0), axis=-1)
    p = ndc @ view.inv_proj.astype(float).T
    ray = p[..., :3] / p[..., 3:]
    ray = ray / -ray[..., 2:3]
    length = np.linalg.norm(ray, axis=-1)
    dirs = (ray / length[..., None]) @ view.inv_view[:3, :3].astype(float).T
    return view.eye.astype(float), dirs, depth * length


def closed_form_image(r, view, light, falloff, density):
    eye, dirs, t_max = pixel_rays(r, view)
    o = np.broadcast_to(eye, dirs.shape).reshape(-1, 3)
    cf = ref.closed_form(light, o, dirs.reshape(-1, 3), t_max.reshape(-1), density=density,
                         falloff=falloff)
    return cf.reshape(H, W)


def luminance_of(raw, light):
    """The scalar integral of a pixel: raw rgb / light colour (the brightest channel)."""
    c = int(np.argmax(light.color))
    return raw[..., c].astype(float) / light.color[c]


@pytest.mark.parametrize("method,steps,tol", [
    ("clipped", 512, 0.005),
    ("jittered", 512, 0.005),
    ("equiangular", 16, 0.005),      # exact for the 1/(d^2+1) falloff at any budget
])
def test_closed_form_many_steps(gl_ctx, kit, method, steps, tol):
    r, vp, view, _ = render(gl_ctx, kit, SIDE, [HARD], vl_method=method, vl_steps=steps,
                            vl_falloff="soft", vl_shadows=False)
    try:
        got = luminance_of(r.read("volumetric_raw"), HARD)
        cf = closed_form_image(r, view, HARD, "soft", BASE.vl_density)
        sel = cf > 0.05 * cf.max()
        assert sel.sum() > 200, "the beam must cover a good part of the image"
        rel = np.abs(got[sel] - cf[sel]) / cf[sel]
        # printed for docs/benchmarks.md (pytest -s): the measured figure beside its bound
        print(f"\n[volumetric] closed form, {method} {steps} steps: max rel. error {rel.max():.2%}")
        assert rel.max() < tol, (method, rel.max())
        # outside the lit volume nothing at all
        assert np.all(got[cf == 0] == 0)
    finally:
        r.release()


def test_closed_form_inverse_square(gl_ctx, kit):
    r, vp, view, _ = render(gl_ctx, kit, SIDE, [HARD], vl_method="equiangular", vl_steps=16,
                            vl_falloff="inverse_square", vl_shadows=False)
    try:
        got = luminance_of(r.read("volumetric_raw"), HARD)
        cf = closed_form_image(r, view, HARD, "inverse_square", BASE.vl_density)
        sel = cf > 0.01 * cf.max()   # 1/d^2 peaks sharply where rays pass the apex
        rel = np.abs(got[sel] - cf[sel]) / cf[sel]
        assert sel.sum() > 200 and rel.max() < 0.005, rel.max()
    finally:
        r.release()


DEFAULT_BOUND = {"jittered": 0.10, "equiangular": 0.005, "clipped": 0.005}
"""Largest relative per-pixel error at the default budget (16) against the closed form
(hard cone, 1/(d^2+1)), 5 % brightest and up. Measured on this scene: jittered 6.5 %
(rms 1.1 %), clipped and equi-angular 0.09 % (the half-float target's rounding): the
unshadowed integrand is so smooth that a uniform midpoint rule is already exact, and
equi-angular sampling's pdf is the falloff itself."""


@pytest.mark.parametrize("method", sorted(DEFAULT_BOUND))
def test_closed_form_default_budget(gl_ctx, kit, method):
    r, vp, view, _ = render(gl_ctx, kit, SIDE, [HARD], vl_method=method,
                            vl_falloff="soft", vl_shadows=False)
    try:
        got = luminance_of(r.read("volumetric_raw"), HARD)
        cf = closed_form_image(r, view, HARD, "soft", BASE.vl_density)
        sel = cf > 0.05 * cf.max()
        rel = np.abs(got[sel] - cf[sel]) / cf[sel]
        print(f"\n[volumetric] closed form, {method} default budget: max rel. error "
              f"{rel.max():.2%}, rms {np.sqrt(np.mean(rel ** 2)):.2%}")
        assert rel.max() < DEFAULT_BOUND[method], (method, rel.max())
        stats = vp.sample_stats()
        assert stats["max"] <= BASE.vl_steps
    finally:
        r.release()


def _pick(mask, n, seed=0):
    idx = np.argwhere(mask)
    rng = np.random.default_rng(seed)
    return idx[rng.choice(len(idx), size=min(n, len(idx)), replace=False)]


@pytest.mark.parametrize("method,steps", [("equiangular", 1024), ("jittered", 2048)])
def test_shadowed_beam_matches_quadrature(gl_ctx, kit, method, steps):
    from umbra.engine import occlusion
    common = dict(vl_method=method, vl_steps=steps, shadow_size=2048)
    r, vp, view, fr = render(gl_ctx, kit, SIDE, [SOFT], boxes=[BOX], **common)
    r2, _, _, _ = render(gl_ctx, kit, SIDE, [SOFT], boxes=[BOX], vl_shadows=False, **common)
    try:
        lit = luminance_of(r.read("volumetric_raw"), SOFT)
        free = luminance_of(r2.read("volumetric_raw"), SOFT)
        eye, dirs, t_max = pixel_rays(r, view)
        # pixels whose ray crosses the box's shadow for a good part of its beam segment
        frac = np.divide(lit, free, out=np.ones_like(lit), where=free > 0)
        mask = (free > 0.2 * free.max()) & (frac > 0.2) & (frac < 0.85)
        assert mask.sum() >= 8, "the box must shadow part of the beam"
        occ = occlusion.Occluders(fr.box_min, fr.box_max)
        worst = 0.0
        for i, j in _pick(mask, 8):
            q = ref.quadrature(SOFT, eye, dirs[i, j], t_max[i, j], density=BASE.vl_density,
                               occluders=occ)
            # converged march vs quadrature: measured <= 0.2 %, what is left is the shadow
            # map's texels (2048 over 72 deg) and bias moving the shadow's edges
            assert lit[i, j] == pytest.approx(q, rel=0.01), (i, j, lit[i, j], q)
            worst = max(worst, abs(lit[i, j] - q) / q)
        print(f"\n[volumetric] shadowed beam, {method} {steps} steps vs quadrature: "
              f"max rel. error {worst:.2%} on 8 pixels")
    finally:
        r.release(), r2.release()


def _generator(light, angle_frac=1.0):
    """Unit direction on the cone at angle_frac * outer from the axis."""
    b = light.basis()
    a = light.outer_angle * angle_frac
    return np.cos(a) * b[2] + np.sin(a) * b[0]


P = np.asarray(HARD.position)
AX = np.asarray(HARD.direction)
HARD_CAMERAS = {
    "inside-beam": Camera(eye=tuple(P + 2.0 * AX + 0.3 * HARD.basis()[1]),
                          target=tuple(P + 2.0 * AX + HARD.basis()[0]), fov_y=70.0),
    "at-apex-down-axis": Camera(eye=tuple(P), target=tuple(P + AX), fov_y=70.0),
    "at-apex-oblique": Camera(eye=tuple(P), target=tuple(P + HARD.basis()[0] + AX), fov_y=90.0),
    "along-generator": Camera(eye=tuple(P - 1.0 * _generator(HARD)),
                              target=tuple(P + _generator(HARD)), fov_y=40.0),
    "near-plane-crossing": Camera(eye=tuple(P + 2.5 * _generator(HARD, 1.03)),
                                  target=tuple(P + 2.5 * _generator(HARD, 1.03) + HARD.basis()[1]),
                                  fov_y=60.0, near=0.2),
}


def _speckles(img, thresh):
    """Pixels differing from their 3x3 neighbourhood median by more than thresh."""
    from scipy.ndimage import median_filter
    med = median_filter(img, size=3, mode="nearest")
    return np.abs(img - med) > thresh


@pytest.mark.parametrize("name", sorted(HARD_CAMERAS))
def test_hard_cameras_closed_form(gl_ctx, kit, name):
    """Hard placements, unshadowed hard cone: finite, and the closed form pixel by pixel."""
    cam = HARD_CAMERAS[name]
    r, vp, view, _ = render(gl_ctx, kit, cam, [HARD], vl_falloff="soft", vl_shadows=False)
    try:
        raw = r.read("volumetric_raw")
        assert np.all(np.isfinite(raw)) and raw.min() >= 0
        got = luminance_of(raw, HARD)
        cf = closed_form_image(r, view, HARD, "soft", BASE.vl_density)
        assert cf.max() > 0, "the camera must see the beam"
        # 0.2 % of the brightest pixel absolute: rays grazing the cone's surface have
        # segments of float32-rounding length whose relative error means nothing
        err = np.abs(got - cf)
        assert np.all(err <= 0.01 * cf + 2e-3 * cf.max()), (name, (err / cf.max()).max())
    finally:
        r.release()


@pytest.mark.parametrize("name", sorted(HARD_CAMERAS))
def test_hard_cameras_default_pipeline_no_speckles(gl_ctx, kit, name):
    """Full default volumetric settings (half res, filter, shadows, a box in the beam)."""
    cam = HARD_CAMERAS[name]
    r, vp, view, _ = render(gl_ctx, kit, cam, [SOFT], boxes=[BOX], vl_half_res=True,
                            vl_filter=1.0)
    try:
        for target in ("volumetric_raw", "volumetric", "final"):
            data = r.read(target)
            assert np.all(np.isfinite(data)), (name, target)
        vol = r.read("volumetric")[..., :3].astype(float).sum(axis=2)
        assert vol.max() > 0
        bad = _speckles(vol, 0.25 * vol.max())
        assert bad.mean() < 0.002, (name, bad.sum())
        stats = vp.sample_stats()
        assert stats["max"] <= BASE.vl_steps
    finally:
        r.release()


def test_camera_inside_draws_fullscreen_and_outside_draws_cone(gl_ctx, kit):
    r, vp, view, _ = render(gl_ctx, kit, HARD_CAMERAS["inside-beam"], [HARD])
    assert vp.fullscreen_draws == 1
    r.release()
    r, vp, view, _ = render(gl_ctx, kit, SIDE, [HARD])
    assert vp.fullscreen_draws == 0
    r.release()


def test_noise_moves_with_time(gl_ctx, kit):
    """The seed's grain changes from frame to frame (dust), but its mean does not."""
    imgs = []
    for t in (0.0, 0.37):
        st = BASE.with_(vl_method="jittered")
        r = Renderer(gl_ctx, st)
        if "volumetric" not in [p.name for p in r.passes]:
            r.insert_after("spotlights", VolumetricPass)
        fr = kit.frame(SIDE, boxes=[BOX], spotlights=[SOFT])
        fr = type(fr)(**{**fr.__dict__, "time": t})
        r.render(fr)
        imgs.append(luminance_of(r.read("volumetric_raw"), SOFT))
        r.release()
    a, b = imgs
    beam = (a > 0.1 * a.max()) & (b > 0.1 * b.max())
    assert np.mean(a[beam] != b[beam]) > 0.5
    assert a[beam].mean() == pytest.approx(b[beam].mean(), rel=0.03)


def test_near_volume_test_in_plain_floats_matches_the_light_frame_form():
    from umbra.engine.gl.passes.volumetric import VOLUME_MARGIN, camera_near_volume

    # camera_near_volume in plain floats against its definition in the light's frame
    # (basis() @ offset): the same answer wherever the point is not within 1e-9 of the
    # grown cone's surface
    rng = np.random.default_rng(3)
    agree = near = 0
    for _ in range(400):
        light = Spotlight(position=rng.uniform(-3, 3, 3), direction=rng.normal(size=3),
                          outer_angle=rng.uniform(0.2, 1.3), inner_angle=0.1,
                          range=rng.uniform(2, 9), intensity=1.0)
        eye = light.position + rng.normal(size=3) * rng.uniform(0.1, 8)
        margin = rng.uniform(0.0, 0.5)
        local = light.basis() @ (eye - light.position)
        r, z = float(np.hypot(local[0], local[1])), float(local[2])
        side = (r - max(z, 0.0) * np.tan(light.outer_angle)) * np.cos(light.outer_angle)
        top = float(light.range) * VOLUME_MARGIN + margin
        slack = min(abs(z + margin), abs(z - top), abs(side - margin))
        want = -margin <= z <= top and side <= margin
        if slack > 1e-9:
            assert camera_near_volume(light, tuple(eye), margin) == want
            agree += 1
            near += want
    assert agree > 390 and 40 < near < agree - 40        # both answers, many times

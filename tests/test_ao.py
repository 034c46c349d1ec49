"""Alchemy AO: open floor is unoccluded, creases darken monotonically, noise is
stationary (all for both sample patterns), the stratified pattern is less noisy than
the seed's, the bilateral blur keeps AO from crossing depth edges."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.engine.frame import Camera
from umbra.engine.gl.passes.ao import AO_PATTERNS, ao_defines
from umbra.engine.gl.passes.base import ViewInfo
from umbra.engine.gl.passes.blur import BlurPass
from umbra.engine.gl.renderer import Renderer
from umbra.engine.gl.settings import RenderSettings
from umbra.engine.gl.targets import TargetPool

pytestmark = pytest.mark.gl

SETTINGS = RenderSettings(width=128, height=96, shadow_size=256)
PATTERNS = pytest.mark.parametrize("pattern", sorted(AO_PATTERNS))


def render_ao(ctx, kit, camera, boxes=(), **changes):
    r = Renderer(ctx, SETTINGS.with_(**changes))
    try:
        view = r.render(kit.frame(camera, boxes=boxes))
        pw, nw, mask = kit.world_positions(r, view)
        return r.read("ao_raw")[..., 0], r.read("ao")[..., 0], pw, nw, mask
    finally:
        r.release()


@pytest.mark.parametrize("camera", [
    Camera(eye=(0.0, 0.4, 0.0), target=(0.0, 0.0, -12.0)),   # grazing: ~2 degrees at the horizon
    Camera(eye=(0.0, 6.0, 0.0), target=(0.3, 0.0, -1.0)),    # steep
    Camera(eye=(0.0, 1.7, 0.0), target=(0.0, 0.0, -4.0)),    # eye height
], ids=["grazing", "steep", "standing"])
@PATTERNS
def test_open_floor_is_unoccluded(gl_ctx, kit, camera, pattern):
    raw, ao, pw, nw, mask = render_ao(gl_ctx, kit, camera, ao_samples=16, ao_pattern=pattern)
    floor = mask & (nw[..., 1] > 0.999)
    assert floor.sum() > 0.3 * floor.size
    assert np.all(np.abs(raw[floor] - 1.0) <= 0.02), raw[floor].min()
    assert np.all(np.abs(ao[floor] - 1.0) <= 0.02), ao[floor].min()


WALLS = [[[-6.0, 0.0, -0.3], [6.0, 2.5, 0.0]],     # wall along x, its face at z = 0
         [[-0.3, 0.0, -0.3], [0.0, 2.5, 6.0]]]     # wall along z, its face at x = 0
CORNER_CAM = Camera(eye=(2.6, 2.4, 2.8), target=(0.6, 0.0, 0.6))


def binned(values, dist, edges):
    idx = np.digitize(dist, edges) - 1
    return np.array([values[idx == i].mean() for i in range(len(edges) - 1)])


@PATTERNS
def test_wall_foot_and_corner_darken_towards_the_crease(gl_ctx, kit, pattern):
    radius = 0.6
    _, ao, pw, nw, mask = render_ao(gl_ctx, kit, CORNER_CAM, boxes=WALLS, ao_samples=32,
                                    ao_radius=radius, ao_pattern=pattern)
    floor = mask & (nw[..., 1] > 0.999)
    x, z, a = pw[..., 0][floor], pw[..., 2][floor], ao[floor]
    edges = np.linspace(0.0, radius, 7)
    # foot of the wall z = 0, far from the other wall
    foot = x > 1.2
    prof = binned(a[foot], z[foot], edges)
    open_floor = a[(x > 1.2) & (z > 1.2)].mean()
    assert open_floor > 0.98
    assert prof[0] < open_floor - 0.15, prof
    assert np.all(np.diff(prof) >= -0.01), prof           # brighter away from the crease
    # inside corner, along the diagonal x = z
    diag = np.abs(x - z) < 0.08
    cprof = binned(a[diag], np.maximum(x, z)[diag], edges)
    assert np.all(np.diff(cprof) >= -0.01), cprof
    assert cprof[0] < prof[0] - 0.05, (cprof, prof)       # the corner is darker than one wall


@PATTERNS
def test_ao_is_stationary(gl_ctx, kit, pattern):
    r = Renderer(gl_ctx, SETTINGS.with_(ao_pattern=pattern))
    try:
        fr = kit.frame(CORNER_CAM, boxes=WALLS)
        r.render(fr)
        first = r.read("ao_raw")
        r.render(kit.frame(Camera(eye=(5.0, 1.0, 5.0), target=(0.0, 0.0, 0.0)), boxes=WALLS))
        for _ in range(2):
            r.render(fr)
            assert np.array_equal(r.read("ao_raw"), first)
        assert first.std() > 0.01, "the scene must actually have some obscurance"
    finally:
        r.release()


def test_stratified_pattern_is_less_noisy_than_the_seed(gl_ctx, kit):
    # Wall foot and corner, s = 8, raw AO: mean |AO - AO_ref| over the crease pixels,
    # AO_ref the stratified pattern at s = 1024 (the seed pattern is not converged
    # there: its chained float32 fract(sin) sequence leaves a per-pixel error).
    ref = render_ao(gl_ctx, kit, CORNER_CAM, boxes=WALLS, ao_samples=1024,
                    ao_pattern="stratified")[0].astype(float)
    ref4 = render_ao(gl_ctx, kit, CORNER_CAM, boxes=WALLS, ao_samples=4096,
                     ao_pattern="stratified")[0].astype(float)
    crease = ref < 0.9
    assert crease.sum() > 500
    assert np.abs(ref4 - ref)[crease].mean() < 0.01          # the reference has converged
    err = {p: render_ao(gl_ctx, kit, CORNER_CAM, boxes=WALLS, ao_samples=8,
                        ao_pattern=p)[0][crease] - ref[crease] for p in AO_PATTERNS}
    mae = {p: float(np.abs(e).mean()) for p, e in err.items()}
    assert mae["stratified"] < 0.75 * mae["seed"], mae
    # Same expectation before eq. 1's max(0, .) clamp; the clamp biases a noisy estimate
    # upwards, so the less noisy pattern must not have the larger bias.
    bias = {p: float(e.mean()) for p, e in err.items()}
    assert abs(bias["stratified"]) <= abs(bias["seed"]) + 0.005, (bias, mae)


def test_unknown_pattern_is_refused():
    with pytest.raises(ValueError, match="ao_pattern"):
        ao_defines(SETTINGS.with_(ao_pattern="blue_noise"))


def _synthetic_blur(ctx, ao_left, ao_right, depth_left, depth_right, noise=0.0,
                    normal_right=(0.0, 0.0, 1.0)):
    """Run BlurPass on a hand-made G-buffer: two flat planes split at x = w/2, the left
    one screen-facing, the right one with view-space normal ``normal_right``."""
    w, h = 64, 16
    settings = SETTINGS.with_(width=w, height=h, ao_blur_radius=4)
    pool = TargetPool(ctx)
    blur = BlurPass(ctx, pool, settings)
    blur.resize(w, h)
    left = np.arange(w) < w // 2
    depth = np.where(left, depth_left, depth_right).astype(np.float32)[None].repeat(h, 0)
    rng = np.random.default_rng(1)
    ao = np.where(left, ao_left, ao_right)[None].repeat(h, 0) + noise * rng.standard_normal((h, w))
    normal = np.zeros((h, w, 4), np.float16)
    normal[..., 2], normal[..., 3] = 1.0, 1.0
    normal[:, ~left, :3] = normal_right
    pool.ensure("depth", (w, h), 1, "f4").write(depth.tobytes())
    pool.ensure("normal", (w, h), 4, "f2").write(normal.tobytes())
    pool.ensure("ao_raw", (w, h), 1, "f2").write(ao.astype(np.float16).tobytes())
    proj = Camera(eye=(0, 0, 0), target=(0, 0, -1)).projection_matrix(w / h)
    view = ViewInfo(view=np.eye(4, dtype=np.float32), proj=proj.astype(np.float32),
                    view_proj=proj.astype(np.float32), inv_view=np.eye(4, dtype=np.float32),
                    inv_proj=np.linalg.inv(proj).astype(np.float32), eye=np.zeros(3, np.float32),
                    near=0.05, far=200.0, size=(w, h))
    blur.execute(None, view)
    out = pool.read("ao")[..., 0][::-1]    # back to GL row order, like the inputs
    blur.release(), pool.release()
    return out, left


BLUR_EDGE_BOUND = 0.02   # darkening allowed across a depth edge


def test_blur_does_not_cross_depth_edges(gl_ctx):
    # dark near plane (2 m) in front of an open far plane (10 m)
    out, left = _synthetic_blur(gl_ctx, 0.0, 1.0, 2.0, 10.0)
    assert np.all(out[:, ~left] >= 1.0 - BLUR_EDGE_BOUND)
    assert np.all(out[:, left] <= BLUR_EDGE_BOUND)
    # ... and the other way round
    out, left = _synthetic_blur(gl_ctx, 1.0, 0.0, 2.0, 10.0)
    assert np.all(out[:, left] >= 1.0 - BLUR_EDGE_BOUND)


def test_blur_smooths_noise_on_one_surface(gl_ctx):
    out, left = _synthetic_blur(gl_ctx, 0.5, 0.5, 4.0, 4.0, noise=0.1)
    assert out[4:-4, 8:-8].std() < 0.35 * 0.1
    assert abs(out.mean() - 0.5) < 0.01


def test_blur_normal_weight_matches_the_closed_form(gl_ctx):
    s = np.sqrt(0.5)
    out, left = _synthetic_blur(gl_ctx, 0.0, 1.0, 4.0, 4.0, normal_right=(s, 0.0, s))
    r = 4
    sigma = max(0.5, r / 2.0)
    g = np.exp(-np.arange(1, r + 1) ** 2 / (2 * sigma ** 2))
    c8 = 0.5 ** 4                      # cos(45 deg)^8
    w = left.size // 2                 # first column of the tilted plane
    for k in (1, 2, 3):                # the k-th column left of the edge: taps k..r reach it
        right = g[k - 1:].sum() * c8
        same = 1.0 + g.sum() + g[:k - 1].sum()   # centre, the taps to its left, and right of it before the edge
        expected = right / (same + right)
        np.testing.assert_allclose(out[4, w - k], expected, atol=2e-3)


# --------------------------------------------------------------------------------------
# Moved from test_gaps_ao_beta.py, whose docstring said: Alchemy's beta term, by the
# amount it should remove, on a grazing floor. Eq. 1 (shaders/ao_alchemy.frag) adds
# ``z_C * beta`` (z_C = -depth) to each sample's ``v . n``. A floor pixel beside a thin
# slab of height h sees samples on the slab's top with ``v . n = h``; their term
# ``max(0, h - beta * depth)`` vanishes exactly beyond the depth ``d* = h / beta``. So,
# seen by a camera grazing the floor: with the default beta the slab's edge darkens the
# floor nearer than d* and leaves it exactly unoccluded beyond; with beta = 0 the edge
# darkens the floor at every depth; and d* moves with h and beta as h / beta says.
# Removing or mis-scaling the term fails this test.
# --------------------------------------------------------------------------------------

BETA_SETTINGS = RenderSettings(width=160, height=120, shadow_size=256)
DEFAULT_BETA = BETA_SETTINGS.ao_beta
# Eye 0.4 m above the floor looking 12 m ahead: the floor at about 2 degrees.
CAMERA = Camera(eye=(-0.3, 0.4, 0.0), target=(-0.3, 0.0, -12.0))


def edge_profile(ctx, kit, h, beta):
    """Raw AO of floor pixels within 0.3 m of the slab's edge (x = 0), and their depth."""
    r = Renderer(ctx, BETA_SETTINGS.with_(ao_beta=beta, ao_samples=32))
    try:
        view = r.render(kit.frame(CAMERA, boxes=[[[0.0, 0.0, -40.0], [6.0, h, -0.5]]]))
        pw, nw, mask = kit.world_positions(r, view)
        ao = r.read("ao_raw")[..., 0]
    finally:
        r.release()
    floor = mask & (nw[..., 1] > 0.999) & (pw[..., 1] < h / 2)
    open_floor = floor & (pw[..., 0] < -0.8)          # farther than the AO radius
    beside = floor & (pw[..., 0] > -0.3) & (pw[..., 0] < 0.0)
    return ao[beside], -pw[..., 2][beside], ao[open_floor]


@pytest.mark.parametrize("h, beta", [(0.01, DEFAULT_BETA), (0.02, DEFAULT_BETA),
                                     (0.01, 2 * DEFAULT_BETA)])
def test_beta_hides_a_step_lower_than_beta_times_depth(gl_ctx, kit, h, beta):
    ao, depth, open_ao = edge_profile(gl_ctx, kit, h, beta)
    d_star = h / beta
    beyond = (depth > 1.2 * d_star) & (depth < 12.0)
    before = (depth > 0.5) & (depth < 0.75 * d_star)
    assert beyond.sum() > 20 and before.sum() > 100
    np.testing.assert_allclose(ao[beyond], 1.0, atol=1e-3)   # the step's term is 0 there
    assert ao[before].min() < 0.99                            # nearer, it darkens
    assert open_ao.min() > 0.999


def test_without_beta_the_step_darkens_the_floor_at_every_depth(gl_ctx, kit):
    h = 0.01
    ao, depth, _ = edge_profile(gl_ctx, kit, h, 0.0)
    beyond = (depth > 1.2 * h / DEFAULT_BETA) & (depth < 12.0)
    assert beyond.sum() > 20
    assert ao[beyond].min() < 0.99 and ao[beyond].mean() < 0.997
    # Against the default beta on the same pixels: darker by at least 0.003 on average.
    ao_b, depth_b, _ = edge_profile(gl_ctx, kit, h, DEFAULT_BETA)
    np.testing.assert_array_equal(depth_b, depth)
    assert ao_b[beyond].mean() - ao[beyond].mean() > 0.003

"""Alchemy's beta term, by the amount it should remove, on a grazing floor.

Eq. 1 (shaders/ao_alchemy.frag) adds ``z_C * beta`` (z_C = -depth) to each sample's
``v . n``. A floor pixel beside a thin slab of height h sees samples on the slab's top
with ``v . n = h``; their term ``max(0, h - beta * depth)`` vanishes exactly beyond the
depth ``d* = h / beta``. So, seen by a camera grazing the floor: with the default beta
the slab's edge darkens the floor nearer than d* and leaves it exactly unoccluded
beyond; with beta = 0 the edge darkens the floor at every depth; and d* moves with h
and beta as h / beta says. Removing or mis-scaling the term fails this test.
"""

from __future__ import annotations

import numpy as np
import pytest

from umbra.engine.frame import Camera
from umbra.engine.gl.renderer import Renderer
from umbra.engine.gl.settings import RenderSettings

pytestmark = pytest.mark.gl

SETTINGS = RenderSettings(width=160, height=120, shadow_size=256)
DEFAULT_BETA = SETTINGS.ao_beta
# Eye 0.4 m above the floor looking 12 m ahead: the floor at about 2 degrees.
CAMERA = Camera(eye=(-0.3, 0.4, 0.0), target=(-0.3, 0.0, -12.0))


def edge_profile(ctx, kit, h, beta):
    """Raw AO of floor pixels within 0.3 m of the slab's edge (x = 0), and their depth."""
    r = Renderer(ctx, SETTINGS.with_(ao_beta=beta, ao_samples=32))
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

"""The GPU's light at the player's feet equals the exposure the game used (within 2%).

The renderer's ``direct`` buffer holds ``colour * E * max(0, n.l) * shadow`` per pixel.
For a white lamp and the floor's normal (0, 1, 0), dividing out the Lambert cosine
leaves ``E * shadow``: the GPU's shadow-mapped version of what
:func:`umbra.game.world.detection.point_exposure` computes with ray-cast occlusion, minus the
ambient term. The player is put exactly where a chosen pixel's centre ray meets the
floor, and drawn without its body (which would cover that pixel and shadow it).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from test_game_support import box_toml, guard_toml, toml_level

from umbra.engine.frame import Camera
from umbra.game.view.scene import build_frame
from umbra.game.world import Inputs, new_world, step

pytestmark = pytest.mark.gl

SIZE = (160, 120)

LAMP = """
[[lamp]]
name = "lamp"
position = [6.0, 3.2, 5.0]
target = [6.0, 0.0, 5.0]
outer_angle = 40.0
inner_angle = 28.0
range = 7.0
intensity = 12.0
"""


def pixel_floor_point(camera: Camera, size, col: int, row: int) -> np.ndarray:
    """Where the centre ray of pixel (col, row) (row 0 at the top) meets the floor y = 0."""
    w, h = size
    inv = np.linalg.inv(camera.projection_matrix(w / h) @ camera.view_matrix())
    ndc = np.array([(col + 0.5) / w * 2 - 1, 1 - (row + 0.5) / h * 2])
    near = inv @ np.array([ndc[0], ndc[1], -1.0, 1.0])
    far = inv @ np.array([ndc[0], ndc[1], 1.0, 1.0])
    a, b = near[:3] / near[3], far[:3] / far[3]
    t = a[1] / (a[1] - b[1])
    return a + t * (b - a)


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("gpu_light")
    # A crate west of the lamp casts a shadow on the floor (x from about 3.9 to 4.8,
    # inside the cone's core); the guard is far away.
    body = LAMP + box_toml("crate", (4.8, 0.0, 4.3), (5.3, 1.4, 5.7)) + guard_toml(
        [(18.0, 9.0), (18.5, 9.0)], speed=0.01, pitch=70.0)
    return toml_level(tmp, body, start=(1.0, 1.0))


@pytest.mark.parametrize("spot", ["lit", "lit_edge", "shadow"])
def test_direct_buffer_matches_game_exposure(gl_ctx, scene, spot):
    from umbra.engine.gl.renderer import standard_renderer
    from umbra.engine.gl.settings import RenderSettings

    camera = Camera(eye=(6.0, 9.0, -1.0), target=(5.5, 0.0, 5.0), fov_y=50.0)
    # Pick floor points by aiming pixels at them: the pixel whose ray lands nearest.
    aim = {"lit": (6.6, 5.3), "lit_edge": (7.9, 5.0), "shadow": (4.3, 5.0)}[spot]
    cols, rows = np.meshgrid(np.arange(SIZE[0]), np.arange(SIZE[1]))
    best = None
    for c, r in zip(cols.ravel()[::7], rows.ravel()[::7]):  # coarse search, tiny image
        p = pixel_floor_point(camera, SIZE, int(c), int(r))
        d = np.hypot(p[0] - aim[0], p[2] - aim[1])
        if best is None or d < best[0]:
            best = (d, int(c), int(r), p)
    _, col, row, p = best

    w = new_world(scene)
    w = step(replace(w, player_pos=np.array([p[0], p[2]])), Inputs())
    game_e = float(w.point_exposure[0]) - scene.ambient   # feet, spotlights only
    np.testing.assert_allclose(w.sample_points()[0], [p[0], 0.0, p[2]], atol=1e-9)

    settings = RenderSettings(width=SIZE[0], height=SIZE[1], shadow_size=2048, shadow_pcf=1)
    r = standard_renderer(gl_ctx, settings)
    try:
        frame = build_frame(scene, camera, w.time, w.guard_pos, w.guard_heading, w.guard_yaw,
                            player_xz=None)
        r.render(frame)
        direct = r.read("direct")
    finally:
        r.release()
    lamp = scene.lamps[0].light
    to_light = lamp.position - p
    ndl = to_light[1] / np.linalg.norm(to_light)
    gpu_e = float(direct[row, col, 0]) / ndl
    lit_ref = 12.0 * 1.0 / (3.2 ** 2 + 1)     # the spot under the lamp, for scale
    if spot == "shadow":
        from umbra.engine.cone import exposure

        assert exposure(lamp, p) > 0.5   # inside the cone: dark only because of the crate
        assert game_e == 0.0
        assert abs(gpu_e) <= 0.02 * lit_ref
    else:
        assert game_e > 0.1
        assert gpu_e == pytest.approx(game_e, rel=0.02)

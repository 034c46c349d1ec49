"""The default render camera shows a level the way round the top-down map does."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.game.level import load_level
from umbra.game.view.levelmap import default_scale, world_to_px
from umbra.game.view.scene import default_camera
from umbra.paths import resolve_level


def _ndc(camera, p, aspect=16 / 9):
    v = camera.projection_matrix(aspect) @ camera.view_matrix() @ np.append(p, 1.0)
    return v[:2] / v[3]


@pytest.mark.parametrize("name", ["tutorial", "warehouse", "courtyard"])
def test_frame_and_map_agree_on_left_right_and_up_down(name):
    level = load_level(resolve_level(name))
    lo, hi = np.asarray(level.world_min, float), np.asarray(level.world_max, float)
    c = (lo + hi) / 2
    q = 0.25 * (hi - lo)
    cam = default_camera(level)
    scale = default_scale(level)
    for dx, dz in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        p = c + q * np.array([dx, dz])
        frame = _ndc(cam, np.array([p[0], 0.0, p[1]])) - _ndc(cam, np.array([c[0], 0.0, c[1]]))
        mp = world_to_px(level, scale, p) - world_to_px(level, scale, c)   # pixels, y down
        # Same sign on both screen axes (NDC y is up, map pixel y is down).
        assert np.sign(frame[0]) == np.sign(mp[0]) and np.sign(frame[1]) == -np.sign(mp[1]), (dx, dz)


def test_the_north_camera_is_the_opposite_edge():
    level = load_level(resolve_level("tutorial"))
    south, north = default_camera(level), default_camera(level, side="north")
    assert south.eye[2] > level.world_max[1] and north.eye[2] < level.world_min[1]
    with pytest.raises(ValueError, match="side"):
        default_camera(level, side="east")

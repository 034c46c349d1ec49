"""The top-down map: size, colours at known places, light and shadow."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pygame  # noqa: E402  (a hard dependency: imported, never skipped)

from umbra.game.level import load_level, load_level_text  # noqa: E402
from umbra.game.view.levelmap import (
    EXIT_COLOR,
    default_scale,
    map_size,
    save_map,
    world_to_px,
)
from umbra.game.view.mapfield import floor_irradiance

LEVELS = Path(__file__).parent.parent / "levels"

# A lamp west of a box, aimed east and down: the floor west of the box is lit, the
# floor east of it is in the box's shadow (inside the cone, but occluded).
SHADOW = """
[level]
name = "Shadow test"
ambient = 0.05
[world]
min = [0.0, 0.0]
max = [20.0, 10.0]
[player]
start = [1.0, 9.0]
[exit]
min = [17.0, 8.0]
max = [19.5, 9.5]
[[box]]
name = "block"
min = [8.0, 0.0, 3.0]
max = [10.0, 2.0, 7.0]
[[lamp]]
name = "sun"
position = [4.0, 3.0, 5.0]
target = [11.0, 0.0, 5.0]
outer_angle = 40.0
inner_angle = 30.0
range = 14.0
intensity = 60.0
"""


def pixel(img, level, scale, xz):
    p = world_to_px(level, scale, xz)
    return np.array(img.get_at((int(p[0]), int(p[1])))[:3], float)


@pytest.fixture(scope="module")
def shadow_map(tmp_path_factory):
    out = tmp_path_factory.mktemp("map") / "shadow.png"
    level = load_level_text(SHADOW, out.parent / "shadow.toml")
    save_map(level, out, scale=20)
    return level, pygame.image.load(str(out)), 20.0


def test_map_file_and_size(shadow_map):
    level, img, scale = shadow_map
    assert img.get_size() == map_size(level, scale)


def test_exit_pixel_has_exit_colour(shadow_map):
    level, img, scale = shadow_map
    corner = level.exit_min + 0.15 * (level.exit_max - level.exit_min)
    np.testing.assert_array_equal(pixel(img, level, scale, corner), EXIT_COLOR)


def test_lit_floor_brighter_than_dark_floor(shadow_map):
    level, img, scale = shadow_map
    lit = pixel(img, level, scale, (6.5, 5.0)).sum()
    dark = pixel(img, level, scale, (3.0, 1.0)).sum()
    assert lit > dark + 60


def test_shadow_behind_box_darker_than_lit_side(shadow_map):
    level, img, scale = shadow_map
    e = floor_irradiance(level, np.array([[7.0, 5.0], [11.0, 5.0]]))
    assert e[0] > 0.5 and e[1] == 0.0
    lit = pixel(img, level, scale, (7.0, 4.2)).sum()
    shadow = pixel(img, level, scale, (11.0, 4.2)).sum()
    assert lit > shadow + 60


@pytest.mark.parametrize("name", ["tutorial", "warehouse", "courtyard"])
def test_bundled_maps(tmp_path, name):
    lv = load_level(LEVELS / f"{name}.toml")
    out = tmp_path / f"{name}.png"
    size = save_map(lv, out)
    img = pygame.image.load(str(out))
    assert img.get_size() == size
    c = lv.exit_min + 0.1 * (lv.exit_max - lv.exit_min)
    p = world_to_px(lv, default_scale(lv), c)
    assert tuple(img.get_at((int(p[0]), int(p[1])))[:3]) == EXIT_COLOR


def test_cli_map(tmp_path):
    out = tmp_path / "m.png"
    r = subprocess.run([sys.executable, "-m", "umbra.cli", "level", "map", "tutorial",
                        "--out", str(out), "--scale", "16"],
                       capture_output=True, text=True, cwd=Path(__file__).parent.parent)
    assert r.returncode == 0, r.stderr
    assert out.is_file() and pygame.image.load(str(out)).get_size()[0] > 16 * 16
    bad = subprocess.run([sys.executable, "-m", "umbra.cli", "level", "map",
                          str(Path(__file__).parent / "levels/bad/start_in_box.toml"),
                          "--out", str(tmp_path / "x.png")],
                         capture_output=True, text=True, cwd=Path(__file__).parent.parent)
    # A level with errors is still drawn (errors marked in red) and exits 1.
    assert bad.returncode == 1 and "Traceback" not in bad.stderr and "crate-1" in bad.stderr
    assert (tmp_path / "x.png").is_file()

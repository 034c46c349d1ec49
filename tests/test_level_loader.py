"""The bundled levels load into the typed, immutable Level with the expected values."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from umbra.game.level import (
    GUARD_LIGHT_DEFAULTS,
    Level,
    LevelError,
    Tuning,
    load_level,
    load_level_text,
)

LEVELS = Path(__file__).parent.parent / "levels"
ALL = ["tutorial", "warehouse", "courtyard", "stress"]


@pytest.fixture(scope="module")
def warehouse() -> Level:
    return load_level(LEVELS / "warehouse.toml")


def _seal_exit(level, door: float = 0.0) -> str:
    """TOML for four 0.1 m walls around the exit zone (0.05 m clear of it), with a
    ``door`` m wide opening in the middle of the wall facing the world's centre."""
    lo, hi = level.exit_min - 0.05, level.exit_max + 0.05
    t = 0.1
    walls = [((lo[0] - t, lo[1] - t), (hi[0] + t, lo[1])), ((lo[0] - t, hi[1]), (hi[0] + t, hi[1] + t))]
    side = [((lo[0] - t, lo[1]), (lo[0], hi[1])), ((hi[0], lo[1]), (hi[0] + t, hi[1]))]
    east_half = (lo[0] + hi[0]) > (level.world_min[0] + level.world_max[0])
    walls.append(side[1] if east_half else side[0])
    (x0, z0), (x1, z1) = side[0] if east_half else side[1]
    zm = (z0 + z1) / 2
    walls += [((x0, z0), (x1, zm - door / 2)), ((x0, zm + door / 2), (x1, z1))]
    return "".join(f'\n[[box]]\nname = "seal-{i}"\nmin = [{a[0]}, 0.0, {a[1]}]\nmax = [{b[0]}, 2.0, {b[1]}]\n'
                   for i, (a, b) in enumerate(walls))


@pytest.mark.parametrize("name", ALL)
def test_bundled_levels_load(name):
    path = LEVELS / f"{name}.toml"
    level = load_level(path)
    assert level.boxes and level.guards
    # The loader proves the exit reachable (re-asking the walk grid here would repeat
    # it): walled in, the same level is refused with the exit named; with a 1 m door in
    # the wall it loads again.
    with pytest.raises(LevelError, match=r"exit: exit zone .* cannot be reached on foot"):
        load_level_text(path.read_text() + _seal_exit(level), path)
    opened = load_level_text(path.read_text() + _seal_exit(level, door=1.0), path)
    assert len(opened.boxes) == len(level.boxes) + 5


def test_warehouse_values(warehouse):
    lv = warehouse
    assert lv.name == "Warehouse"
    assert lv.ambient == pytest.approx(0.06)
    np.testing.assert_array_equal(lv.world_min, [0, 0])
    np.testing.assert_array_equal(lv.world_max, [24, 16])
    np.testing.assert_array_equal(lv.player_start, [2, 2])
    crate3 = lv.boxes[lv.box_names.index("crate-3")]
    np.testing.assert_array_equal(crate3.min, [11, 0, 4])
    np.testing.assert_array_equal(crate3.max, [13, 1.2, 6])
    np.testing.assert_allclose(crate3.color, [0.5, 0.35, 0.18])
    wall = lv.boxes[0]
    np.testing.assert_allclose(wall.color, [0.5, 0.5, 0.5])  # default colour
    bay = next(l for l in lv.lamps if l.name == "bay-lamp").light
    np.testing.assert_allclose(bay.position, [20, 2.9, 12])
    d = np.array([1.0, -2.9, 0.5])
    np.testing.assert_allclose(bay.direction, d / np.linalg.norm(d))  # from `target`
    assert bay.outer_angle == pytest.approx(math.radians(35))
    assert bay.inner_angle == pytest.approx(math.radians(25))
    assert bay.range == 7.0 and bay.intensity == 14.0
    g1 = lv.guards[0]
    assert g1.name == "guard-1" and g1.mode == "loop" and g1.speed == 1.3
    np.testing.assert_array_equal(g1.patrol, [[3, 7], [3, 14.5], [9, 14.5], [9, 7]])
    assert g1.light.pitch == pytest.approx(math.radians(25))
    # sweep not given: documented defaults, in radians.
    assert g1.light.sweep_angle == pytest.approx(math.radians(GUARD_LIGHT_DEFAULTS["sweep_angle"]))
    assert g1.light.sweep_period == GUARD_LIGHT_DEFAULTS["sweep_period"]
    g2 = lv.guards[1]
    assert g2.mode == "pingpong"
    np.testing.assert_allclose(g2.light.color, GUARD_LIGHT_DEFAULTS["color"])
    assert lv.tuning.see_threshold == 0.15
    assert lv.tuning.walk_speed == Tuning().walk_speed
    assert lv.box_min.shape == (len(lv.boxes), 3)


def test_courtyard_mesh_instance():
    lv = load_level(LEVELS / "courtyard.toml")
    (m,) = lv.meshes
    assert m.name == "statue" and m.path.name == "statue.obj" and m.path.is_file()
    assert m.yaw == pytest.approx(math.radians(30)) and m.scale == 1.2
    lo, hi = m.bounds
    assert lo[1] == pytest.approx(0.0) and hi[1] == pytest.approx(2.9 * 1.2)
    centre = (lo + hi) / 2
    assert abs(centre[0] - 15) < 0.5 and abs(centre[2] - 11) < 0.5
    assert m.faces.dtype.kind == "i" and m.faces.max() < len(m.vertices)
    assert lv.tuning.view_distance == 16.0


def test_arrays_are_read_only(warehouse):
    lv = warehouse
    arrays = [lv.world_min, lv.world_max, lv.floor_color, lv.player_start, lv.exit_min,
              lv.exit_max, lv.box_min, lv.box_max]
    for b in lv.boxes:
        arrays += [b.min, b.max, b.color]
    for g in lv.guards:
        arrays += [g.patrol, g.light.color]
    for lamp in lv.lamps:
        arrays += [lamp.light.position, lamp.light.direction]
    for a in arrays:
        assert isinstance(a, np.ndarray) and not a.flags.writeable
        with pytest.raises(ValueError):
            a[...] = 0


def test_level_is_immutable(warehouse):
    with pytest.raises(dataclasses.FrozenInstanceError):
        warehouse.name = "x"
    with pytest.raises(dataclasses.FrozenInstanceError):
        warehouse.boxes[0].name = "x"
    with pytest.raises(dataclasses.FrozenInstanceError):
        warehouse.guards[0].speed = 9.0
    assert isinstance(warehouse.boxes, tuple) and isinstance(warehouse.guards, tuple)


MINIMAL = """
[level]
name = "Mini"
[world]
min = [0.0, 0.0]
max = [10.0, 6.0]
[player]
start = [1.0, 1.0]
[exit]
min = [8.0, 4.0]
max = [9.5, 5.5]
"""


def test_minimal_level_and_defaults(tmp_path):
    lv = load_level_text(MINIMAL, tmp_path / "mini.toml")
    assert lv.boxes == () and lv.lamps == () and lv.guards == () and lv.meshes == ()
    assert lv.tuning == Tuning() and lv.description == ""


def test_guard_light_inner_defaults_to_three_quarters_of_outer(tmp_path):
    text = MINIMAL + """
[[guard]]
name = "g"
patrol = [[2.0, 3.0], [6.0, 3.0]]
[guard.light]
outer_angle = 20.0
"""
    g = load_level_text(text, tmp_path / "g.toml").guards[0]
    assert g.light.inner_angle == pytest.approx(math.radians(15.0))
    assert g.mode == "loop"


def test_all_errors_collected(tmp_path):
    text = MINIMAL.replace('name = "Mini"', 'name = 3\ncolour = 1') + """
[[box]]
name = "b"
min = [1.0, 0.0, 1.0]
max = [1.0, 1.0, 2.0]
[[lamp]]
name = "l"
position = [5.0, 2.0, 3.0]
direction = [0.0, -1.0, 0.0]
outer_angle = 10.0
inner_angle = 20.0
range = -1.0
intensity = nan
"""
    err = pytest.raises(LevelError, load_level_text, text, tmp_path / "x.toml").value
    msgs = "\n".join(err.errors)
    for part in ["level.name: expected a string", "level.colour: unknown key",
                 "box[0]: max", "lamp[0].inner_angle", "lamp[0].range: must be > 0",
                 "lamp[0].intensity: value nan is not finite"]:
        assert part in msgs
    assert all(e.startswith(str(tmp_path / "x.toml") + ": ") for e in err.errors)


def test_a_lamp_with_a_target_and_a_bad_position_reports_the_position_only(tmp_path):
    # The direction from a target needs the position: a bad position must not be
    # subtracted from the target (a TypeError), only reported. Mutation run (issue 19).
    from umbra.game.level import LevelError, load_level_text

    text = ('[level]\nname = "l"\n[world]\nmin = [0.0, 0.0]\nmax = [10.0, 10.0]\n'
            '[player]\nstart = [1.0, 1.0]\n[exit]\nmin = [8.0, 8.0]\nmax = [9.0, 9.0]\n'
            '[[lamp]]\nname = "lamp"\nposition = "up"\ntarget = [5.0, 0.0, 5.0]\n'
            'outer_angle = 30.0\ninner_angle = 20.0\nrange = 6.0\nintensity = 5.0\n')
    with pytest.raises(LevelError) as info:
        load_level_text(text, tmp_path / "l.toml")
    errs = [e.removeprefix(f"{tmp_path / 'l.toml'}: ") for e in info.value.errors]
    assert len(errs) == 1 and errs[0].startswith("lamp[0].position: ")

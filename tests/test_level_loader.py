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
from umbra.game.level.geometry import _labels
from umbra.game.level.limits import MAX_PATROL_POINTS, MAX_WORLD_SIZE
from umbra.game.level.walkgrid import box_footprint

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


# --------------------------------------------------------------------------------------
# Moved from test_mutants_level.py, whose docstring said: Level loading behaviour the
# mutation run found unchecked (issue 14): the partial level of a file without a valid
# world, zero-size and oversized worlds, patrol limits, and the geometric checks' exact
# messages and places (edge clearance in a world whose origin is not (0, 0), meshes
# outside the world, segments of bad points, the exit's reasons). Every message is
# asserted whole (file and field path included), every place by value.
# --------------------------------------------------------------------------------------

# A unit cube with its origin at its minimum corner.
CUBE_OBJ = "".join(f"v {x} {y} {z}\n" for x in (0, 1) for y in (0, 1) for z in (0, 1)) + \
    "f 1 2 4\nf 1 4 3\nf 5 7 8\nf 5 8 6\nf 1 5 6\nf 1 6 2\n" \
    "f 3 4 8\nf 3 8 7\nf 1 3 7\nf 1 7 5\nf 2 6 8\nf 2 8 4\n"

HEAD = """
[level]
name = "m"
[world]
min = [{wx0}, {wz0}]
max = [{wx1}, {wz1}]
[player]
start = [{sx}, {sz}]
[exit]
min = [{ex0}, {ez0}]
max = [{ex1}, {ez1}]
"""


def head(world=((0.0, 0.0), (20.0, 10.0)), start=(1.0, 1.0), exit_=((18.0, 8.0), (19.5, 9.5))):
    (wx0, wz0), (wx1, wz1) = world
    (ex0, ez0), (ex1, ez1) = exit_
    return HEAD.format(wx0=wx0, wz0=wz0, wx1=wx1, wz1=wz1, sx=start[0], sz=start[1],
                       ex0=ex0, ez0=ez0, ex1=ex1, ez1=ez1)


def box(name, lo, hi) -> str:
    return f'[[box]]\nname = "{name}"\nmin = {list(lo)}\nmax = {list(hi)}\n'


def failure(text, path) -> LevelError:
    with pytest.raises(LevelError) as info:
        load_level_text(text, path)
    return info.value


# -- sections: the partial level of a file without a valid [world] ----------------------
def partial_doc(tmp_path, mesh_at):
    (tmp_path / "cube.obj").write_text(CUBE_OBJ)
    return f"""
[level]
name = "no world"
description = "a level whose world is missing"
[player]
start = [1.0, 2.0]
[exit]
min = [5.0, 4.0]
max = [6.0, 5.0]
[[mesh]]
name = "cube"
file = "cube.obj"
position = {list(mesh_at)}
"""


def test_partial_world_is_the_box_around_what_parsed_with_a_1_m_margin(tmp_path):
    # The cube (x -3..-2, z -2..-1) is the lowest-left thing, the exit the highest-right.
    err = failure(partial_doc(tmp_path, (-3.0, 0.5, -2.0)), tmp_path / "p.toml")
    assert err.errors == [f"{tmp_path / 'p.toml'}: world: missing required table [world]"]
    lv = err.partial
    np.testing.assert_array_equal(lv.world_min, [-4.0, -3.0])
    np.testing.assert_array_equal(lv.world_max, [7.0, 6.0])
    assert lv.name == "no world" and lv.description == "a level whose world is missing"
    np.testing.assert_array_equal(lv.player_start, [1.0, 2.0])


def test_partial_world_reaches_a_mesh_at_its_far_corner(tmp_path):
    # Now the cube (x 8..9, z 7..8) is the highest-right thing, the start the lowest-left.
    lv = failure(partial_doc(tmp_path, (8.0, 0.0, 7.0)), tmp_path / "p.toml").partial
    np.testing.assert_array_equal(lv.world_min, [0.0, 1.0])
    np.testing.assert_array_equal(lv.world_max, [10.0, 9.0])


def test_partial_world_is_at_most_max_world_size_a_side(tmp_path):
    text = partial_doc(tmp_path, (900.0, 0.0, 3.0))
    lv = failure(text, tmp_path / "p.toml").partial
    np.testing.assert_array_equal(lv.world_min, [0.0, 1.0])
    np.testing.assert_array_equal(lv.world_max, [MAX_WORLD_SIZE, 6.0])


# -- sections: [world], boxes, patrols, guard lights ---------------------------------------
def test_a_world_of_zero_size_on_one_axis_is_an_error(tmp_path):
    text = head(world=((0.0, 0.0), (20.0, 0.0)))
    err = failure(text, tmp_path / "w.toml")
    assert err.errors == [(f"{tmp_path / 'w.toml'}: world: max (20.0, 0.0) must be greater "
                           f"than min (0.0, 0.0) on both axes")]


def test_an_oversized_world_names_both_sides(tmp_path):
    err = failure(head(world=((0.0, 0.0), (600.0, 20.0))), tmp_path / "w.toml")
    assert err.errors == [(f"{tmp_path / 'w.toml'}: world: world is 600.0 x 20.0 m; at most "
                           f"500 m per side is supported")]


def test_a_box_below_the_floor_names_its_top_height(tmp_path):
    err = failure(head() + box("sunk", (3.0, -2.0, 4.0), (5.0, -1.5, 7.0)), tmp_path / "b.toml")
    assert err.errors == [(f"{tmp_path / 'b.toml'}: box[0]: box is entirely below the floor "
                           f"(max y = -1.5)")]


def test_a_box_of_no_size_names_the_axes(tmp_path):
    err = failure(head() + box("flat", (5.0, 1.0, 5.0), (4.0, 1.0, 6.0)), tmp_path / "b.toml")
    assert err.errors == [(f"{tmp_path / 'b.toml'}: box[0]: max (4.0, 1.0, 6.0) must be greater "
                           f"than min (5.0, 1.0, 5.0) (zero or negative size along x, y)")]
    assert err.places == [("rect", ((5.0, 5.0), (4.0, 6.0)))]


def test_a_file_without_a_level_table_has_the_default_name_and_ambient(tmp_path):
    text = head().replace('[level]\nname = "m"\n', "")
    err = failure(text, tmp_path / "nameless.toml")
    assert err.errors == [f"{tmp_path / 'nameless.toml'}: level: missing required table [level]"]
    lv = err.partial
    assert (lv.name, lv.description, lv.ambient) == ("nameless", "", 0.05)


LAMP = """[[lamp]]
name = "l"
position = [5.0, 3.0, 5.0]
direction = [0.0, -1.0, 0.0]
outer_angle = 30.0
range = 6.0
intensity = 10.0
"""


def test_a_lamp_with_an_error_is_left_out_of_the_partial_level(tmp_path):
    err = failure(head() + LAMP + "colour = [1.0, 1.0, 1.0]\n", tmp_path / "l.toml")
    assert err.errors == [(f"{tmp_path / 'l.toml'}: lamp[0].colour: unknown key; did you mean "
                           f"'color'?")]
    assert err.places == [("point", (5.0, 5.0))]
    assert err.partial.lamps == ()
    assert load_level_text(head() + LAMP, tmp_path / "l.toml").lamps[0].name == "l"


def test_suspicious_at_may_equal_alert_at_but_not_exceed_it(tmp_path):
    lv = load_level_text(head() + "[tuning]\nsuspicious_at = 50.0\nalert_at = 50.0\n",
                         tmp_path / "t.toml")
    assert (lv.tuning.suspicious_at, lv.tuning.alert_at) == (50.0, 50.0)
    err = failure(head() + "[tuning]\nsuspicious_at = 50.5\nalert_at = 50.0\n", tmp_path / "t.toml")
    assert err.errors == [(f"{tmp_path / 't.toml'}: tuning.suspicious_at: must be <= alert_at "
                           f"(50), got 50.5")]


def test_a_low_box_above_the_floor_loads(tmp_path):
    lv = load_level_text(head() + box("step", (3.0, 0.0, 4.0), (5.0, 0.5, 7.0)),
                         tmp_path / "b.toml")
    np.testing.assert_array_equal(lv.boxes[0].max, [5.0, 0.5, 7.0])


def patrol_text(points, extra="") -> str:
    pts = ", ".join(f"[{x!r}, {z!r}]" for x, z in points)
    return f'[[guard]]\nname = "g"\nmode = "pingpong"\npatrol = [{pts}]\n{extra}'


def test_a_patrol_of_exactly_max_patrol_points_loads(tmp_path):
    # A zigzag inside the world: consecutive points always differ.
    pts = [(2.0 + (k % 100) * 0.1, 2.0 + (k // 100) * 0.1 + (k % 2) * 0.05)
           for k in range(MAX_PATROL_POINTS)]
    lv = load_level_text(head(world=((0.0, 0.0), (20.0, 10.0))) + patrol_text(pts),
                         tmp_path / "g.toml")
    assert lv.guards[0].patrol.shape == (MAX_PATROL_POINTS, 2)
    err = failure(head() + patrol_text(pts + [(1.0, 1.0)]), tmp_path / "g.toml")
    assert err.errors == [(f"{tmp_path / 'g.toml'}: guard[0].patrol: {MAX_PATROL_POINTS + 1} "
                           f"patrol points; at most {MAX_PATROL_POINTS} are allowed")]


def test_patrol_points_1e_6_apart_repeat_and_farther_apart_do_not(tmp_path):
    lv = load_level_text(head() + patrol_text([(6.0, 3.0), (6.0000015, 3.0), (9.0, 3.0)]),
                         tmp_path / "g.toml")
    np.testing.assert_array_equal(lv.guards[0].patrol[:, 0], [6.0, 6.0000015, 9.0])
    err = failure(head() + patrol_text([(6.0, 3.0), (6.0000005, 3.0), (9.0, 3.0)]),
                  tmp_path / "g.toml")
    assert err.errors == [(f"{tmp_path / 'g.toml'}: guard[0].patrol[1]: point (6.0, 3.0) "
                           f"repeats the previous point")]
    assert err.places == [("point", (6.0000005, 3.0))]


def test_a_guard_light_without_sweep_loads_and_a_negative_sweep_is_an_error(tmp_path):
    light = "[guard.light]\nsweep_angle = 0.0\n"
    lv = load_level_text(head() + patrol_text([(6.0, 3.0), (9.0, 3.0)], light),
                         tmp_path / "g.toml")
    assert lv.guards[0].light.sweep_angle == 0.0
    bad = "[guard.light]\nsweep_angle = -1.0\n"
    err = failure(head() + patrol_text([(6.0, 3.0), (9.0, 3.0)], bad), tmp_path / "g.toml")
    assert err.errors == [(f"{tmp_path / 'g.toml'}: guard[0].light.sweep_angle: must be >= 0, "
                           f"got -1")]
    assert err.places == [("point", (6.0, 3.0))]


def test_a_slow_guard_loads_with_its_speed(tmp_path):
    lv = load_level_text(head() + patrol_text([(6.0, 3.0), (9.0, 3.0)], "speed = 0.5\n"),
                         tmp_path / "g.toml")
    assert lv.guards[0].speed == 0.5


# -- geometry: clearance from every edge of a world that does not start at (0, 0) -------
OFFSET_WORLD = ((-5.0, 2.0), (15.0, 12.0))


def test_edge_clearance_is_measured_from_each_edge_of_the_world(tmp_path):
    text = head(world=OFFSET_WORLD, start=(0.0, 7.0), exit_=((10.0, 6.0), (11.0, 7.0))) + \
        '[[guard]]\nname = "g"\npatrol = [[-4.8, 7.0], [5.0, 2.2], [14.8, 7.0], [5.0, 11.8]]\n'
    err = failure(text, tmp_path / "e.toml")
    f = tmp_path / "e.toml"
    tail = "m from the edge of the world; a guard needs 0.30 m of clearance"
    assert err.errors == [f"{f}: guard[0].patrol[0]: point (-4.8, 7.0) is 0.20 {tail}",
                          f"{f}: guard[0].patrol[1]: point (5.0, 2.2) is 0.20 {tail}",
                          f"{f}: guard[0].patrol[2]: point (14.8, 7.0) is 0.20 {tail}",
                          f"{f}: guard[0].patrol[3]: point (5.0, 11.8) is 0.20 {tail}"]
    assert err.places == [("point", (-4.8, 7.0)), ("point", (5.0, 2.2)),
                          ("point", (14.8, 7.0)), ("point", (5.0, 11.8))]


def test_points_clear_of_every_edge_of_an_offset_world_load(tmp_path):
    text = head(world=OFFSET_WORLD, start=(0.0, 7.0), exit_=((10.0, 6.0), (11.0, 7.0))) + \
        '[[guard]]\nname = "g"\npatrol = [[-4.6, 7.0], [5.0, 2.4], [14.6, 7.0], [5.0, 11.6]]\n'
    lv = load_level_text(text, tmp_path / "e.toml")
    assert len(lv.guards[0].patrol) == 4


# -- geometry: meshes outside the world ---------------------------------------------------
def test_a_mesh_outside_the_world_is_reported_at_its_floor_rectangle(tmp_path):
    (tmp_path / "cube.obj").write_text(CUBE_OBJ)
    mesh = '[[mesh]]\nname = "far"\nfile = "cube.obj"\nposition = [30.0, 0.5, 4.0]\nscale = 2.0\n'
    err = failure(head() + mesh, tmp_path / "m.toml")
    assert err.errors == [(f"{tmp_path / 'm.toml'}: mesh[0]: mesh 'far' lies entirely outside "
                           f"the world")]
    assert err.places == [("rect", ((30.0, 4.0), (32.0, 6.0)))]


@pytest.mark.parametrize("x", [20.0, -2.0])
def test_a_mesh_touching_the_world_edge_from_outside_is_inside(tmp_path, x):
    # Its x range (20..22 or -2..0) touches the world's max or min x: not entirely outside.
    (tmp_path / "cube.obj").write_text(CUBE_OBJ)
    mesh = f'[[mesh]]\nname = "edge"\nfile = "cube.obj"\nposition = [{x}, 0.0, 4.0]\nscale = 2.0\n'
    lv = load_level_text(head() + mesh, tmp_path / "m.toml")
    assert lv.meshes[0].name == "edge"


# -- geometry: patrol segments of bad points, a bad start ---------------------------------
def test_a_patrol_point_inside_a_box_reports_the_point_and_none_of_its_segments(tmp_path):
    text = head() + box("crate", (4.0, 0.0, 4.0), (6.0, 2.0, 6.0)) + \
        patrol_text([(2.0, 2.0), (5.0, 5.0), (8.0, 2.0)])
    err = failure(text, tmp_path / "s.toml")
    assert err.errors == [(f"{tmp_path / 's.toml'}: guard[0].patrol[1]: point (5.0, 5.0) is "
                           f"inside box 'crate'")]


def test_a_start_inside_a_box_is_reported_once(tmp_path):
    text = head(start=(5.0, 5.0)) + box("crate", (4.0, 0.0, 4.0), (6.0, 2.0, 6.0))
    err = failure(text, tmp_path / "s.toml")
    assert err.errors == [(f"{tmp_path / 's.toml'}: player.start: point (5.0, 5.0) is inside "
                           f"box 'crate'")]


def test_a_loop_of_two_points_checks_its_one_segment_once(tmp_path):
    text = head() + box("crate", (4.0, 0.0, 4.0), (6.0, 2.0, 6.0)) + \
        '[[guard]]\nname = "g"\npatrol = [[2.0, 5.0], [8.0, 5.0]]\n'
    err = failure(text, tmp_path / "s.toml")
    assert err.errors == [(f"{tmp_path / 's.toml'}: guard[0].patrol[0->1]: segment (2.0, 5.0) -> "
                           f"(8.0, 5.0) crosses box 'crate'")]
    assert err.places == [("segment", ((2.0, 5.0), (8.0, 5.0)))]


# Clearance shortfalls up to 1e-9 m are float noise and forgiven; more is reported.
SHORT = 0.3 - 1.5e-9      # 1.5e-9 m short of the guard's 0.3 m
FORGIVEN = 0.3 - 1e-9     # exactly at the tolerance


def test_a_patrol_point_just_inside_a_boxs_clearance_is_reported(tmp_path):
    crate = box("crate", (4.0, 0.0, 4.0), (6.0, 2.0, 6.0))
    err = failure(head() + crate + patrol_text([(6.0 + SHORT, 5.0), (9.0, 5.0)]),
                  tmp_path / "c.toml")
    assert err.errors == [(f"{tmp_path / 'c.toml'}: guard[0].patrol[0]: point (6.3, 5.0) is "
                           f"0.30 m from box 'crate'; a guard needs 0.30 m of clearance")]
    lv = load_level_text(head() + crate + patrol_text([(6.0 + 0.3 - 0.5e-9, 5.0), (9.0, 5.0)]),
                         tmp_path / "c.toml")
    assert lv.guards[0].patrol[0, 0] == 6.0 + 0.3 - 0.5e-9


def test_a_patrol_point_at_exactly_the_edge_tolerance_loads(tmp_path):
    lv = load_level_text(head() + patrol_text([(FORGIVEN, 5.0), (3.0, 5.0)]), tmp_path / "c.toml")
    assert lv.guards[0].patrol[0, 0] == FORGIVEN
    err = failure(head() + patrol_text([(SHORT, 5.0), (3.0, 5.0)]), tmp_path / "c.toml")
    assert err.errors == [(f"{tmp_path / 'c.toml'}: guard[0].patrol[0]: point (0.3, 5.0) is "
                           f"0.30 m from the edge of the world; a guard needs 0.30 m of clearance")]


def test_a_patrol_segment_just_inside_a_boxs_clearance_is_reported(tmp_path):
    crate = box("crate", (4.0, 0.0, 4.0), (6.0, 2.0, 6.0))
    err = failure(head() + crate + patrol_text([(2.0, 6.0 + SHORT), (8.0, 6.0 + SHORT)]),
                  tmp_path / "c.toml")
    assert err.errors == [(f"{tmp_path / 'c.toml'}: guard[0].patrol[0->1]: segment (2.0, 6.3) -> "
                           f"(8.0, 6.3) passes 0.30 m from box 'crate'; a guard needs 0.30 m of "
                           f"clearance")]
    z = 6.0 + 0.3 - 0.5e-9
    lv = load_level_text(head() + crate + patrol_text([(2.0, z), (8.0, z)]), tmp_path / "c.toml")
    assert len(lv.guards[0].patrol) == 2


# -- geometry: why an exit cannot be used -------------------------------------------------
@pytest.mark.parametrize("exit_", [((5.1, 6.0), (5.2, 6.5)), ((9.0, 2.1), (9.5, 2.2)),
                                   ((24.8, 6.0), (24.9, 6.5)), ((9.0, 11.8), (9.5, 11.9))],
                         ids=["x min", "z min", "x max", "z max"])
def test_an_exit_against_an_edge_of_an_offset_world_names_the_edge(tmp_path, exit_):
    # A 0.1 m strip 0.1 m inside one edge of the world (5, 2)-(25, 12): no point of it
    # is 0.3 m clear of that edge, and nothing else is near.
    text = head(world=((5.0, 2.0), (25.0, 12.0)), start=(10.0, 6.0), exit_=exit_)
    err = failure(text, tmp_path / "x.toml")
    (x0, z0), (x1, z1) = exit_
    assert err.errors == [(f"{tmp_path / 'x.toml'}: exit: exit zone ({x0}, {z0})-({x1}, {z1}) has "
                           f"no point where the player (radius 0.3 m) can stand: all of it is "
                           f"closer than 0.3 m to the edge of the world")]
    assert err.places == [("rect", exit_)]


def test_an_exit_filled_by_a_box_names_the_box_and_not_the_edge(tmp_path):
    text = head(world=((5.0, 2.0), (25.0, 12.0)), start=(10.0, 6.0),
                exit_=((14.0, 6.0), (15.0, 7.0))) + box("plug", (13.9, 0.0, 5.9), (15.1, 2.0, 7.1))
    err = failure(text, tmp_path / "x.toml")
    assert err.errors == [(f"{tmp_path / 'x.toml'}: exit: exit zone (14.0, 6.0)-(15.0, 7.0) has "
                           f"no point where the player (radius 0.3 m) can stand: all of it is "
                           f"closer than 0.3 m to box 'plug'")]


def test_an_exit_closed_off_by_walls_names_them_and_the_opening_width(tmp_path):
    # A room of four walls around the start; the exit is outside it.
    walls = [("south", (2.0, 0.0, 2.0), (8.0, 2.0, 2.4)), ("north", (2.0, 0.0, 7.6), (8.0, 2.0, 8.0)),
             ("west", (2.0, 0.0, 2.0), (2.4, 2.0, 8.0)), ("east", (7.6, 0.0, 2.0), (8.0, 2.0, 8.0))]
    text = head(start=(5.0, 5.0)) + "".join(box(n, lo, hi) for n, lo, hi in walls)
    err = failure(text, tmp_path / "x.toml")
    assert err.errors == [(f"{tmp_path / 'x.toml'}: exit: exit zone (18.0, 8.0)-(19.5, 9.5) cannot "
                           f"be reached on foot from the player start (5.0, 5.0): the start's area "
                           f"is closed off by box 'south', box 'north', box 'west', box 'east' "
                           f"(no opening is 0.7 m wide: the player's 0.6 m plus two 0.05 m "
                           f"walk-grid cells; player radius 0.3 m)")]
    assert err.places == [("rect", ((18.0, 8.0), (19.5, 9.5)))]


@pytest.mark.parametrize("n, expected", [
    (3, "box 'b0', box 'b1', box 'b2'"),
    (4, "box 'b0', box 'b1', box 'b2', box 'b3'"),
    (5, "box 'b0', box 'b1', box 'b2', box 'b3' and 1 more"),
    (7, "box 'b0', box 'b1', box 'b2', box 'b3' and 3 more"),
])
def test_labels_name_four_footprints_and_count_the_rest(n, expected):
    fps = [box_footprint(f"b{i}", (i, 0, 0), (i + 0.5, 1, 1)) for i in range(n)]
    assert _labels(fps) == expected


def test_guard_light_angles_are_stored_in_radians(tmp_path):
    light = "[guard.light]\nouter_angle = 30.0\ninner_angle = 20.0\npitch = 10.0\n"
    g = load_level_text(head() + patrol_text([(6.0, 3.0), (9.0, 3.0)], light),
                        tmp_path / "g.toml").guards[0]
    assert g.light.outer_angle == pytest.approx(math.radians(30.0))
    assert g.light.inner_angle == pytest.approx(math.radians(20.0))
    assert g.light.pitch == pytest.approx(math.radians(10.0))

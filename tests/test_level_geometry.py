"""Geometric level checks: vectorised = loop, openings the player fits through, true reasons."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.game.level import LevelError, load_level_text
from umbra.game.level.checker import Checker
from umbra.game.level.geometry import check_geometry
from umbra.game.level.walkgrid import (
    PolygonSet,
    WalkGrid,
    box_footprint,
    check_cell,
    convex_hull_2d,
    polygon_distance,
    segment_polygon_distance,
)
import textwrap
from umbra.game.world.pathing import PathFinder

HEAD = """
[level]
name = "g"
[world]
min = [0.0, 0.0]
max = [{W}, {H}]
[player]
start = [{sx}, {sz}]
[exit]
min = [{ex0}, {ez0}]
max = [{ex1}, {ez1}]
"""


def level_text(boxes=(), W=12.0, H=8.0, start=(1.0, 4.0), exit_=((10.5, 3.5), (11.5, 4.5)),
               extra=""):
    t = HEAD.format(W=W, H=H, sx=start[0], sz=start[1], ex0=exit_[0][0], ez0=exit_[0][1],
                    ex1=exit_[1][0], ez1=exit_[1][1])
    for i, (x0, z0, x1, z1) in enumerate(boxes):
        t += (f'[[box]]\nname = "w{i}"\nmin = [{x0}, 0.0, {z0}]\nmax = [{x1}, 2.5, {z1}]\n')
    return t + extra


def wall_with_door(door: float, x=6.0, H=8.0, centre=4.0):
    """A wall across the world at x with one door of width ``door`` centred at z=centre."""
    return [(x - 0.1, 0.0, x + 0.1, centre - door / 2), (x - 0.1, centre + door / 2, x + 0.1, H)]


def errors(text):
    try:
        load_level_text(text, "t.toml")
    except LevelError as exc:
        return exc.errors
    return []


# -- vectorised distances ---------------------------------------------------------------
def test_polygon_set_matches_scalar_distances():
    rng = np.random.default_rng(3)
    polys = [box_footprint("b", (x, 0, z), (x + w, 1, z + h)).polygon
             for x, z, w, h in rng.uniform(0, 5, (25, 4))]
    polys += [convex_hull_2d(rng.uniform(2, 4, (15, 2))), np.array([[1.0, 1.0]]),
              np.array([[1.0, 1.0], [2.0, 3.0]])]
    ps = PolygonSet.of(polys)
    a = rng.uniform(-1, 11, (200, 2))
    b = a + rng.normal(0, 2, (200, 2))
    b[:10] = a[:10]                      # zero-length segments
    ref = np.array([[segment_polygon_distance(p, q, poly) for poly in polys]
                    for p, q in zip(a, b)])
    np.testing.assert_allclose(ps.segment_distances(a, b), ref, atol=1e-12)
    refp = np.array([[float(polygon_distance(poly, p)) for poly in polys] for p in a])
    np.testing.assert_allclose(ps.point_distances(a), refp, atol=1e-12)
    # `within` only skips pairs farther than it.
    near = ref < 0.4
    d = ps.segment_distances(a, b, within=0.4)
    np.testing.assert_allclose(d[near], ref[near], atol=1e-12)
    assert (d[~near] >= 0.4).all()
    assert (ref == 0).any() and (ref > 0).any()


def serpentine(n_points, lanes=9):
    t = np.linspace(0, 1, n_points)
    lane = np.minimum((t * lanes).astype(int), lanes - 1)
    f = t * lanes - lane
    return np.column_stack([10.0 * (lane + 1), np.where(lane % 2 == 0, 2 + 96 * f, 98 - 96 * f)])


def big_level(n_points, offset=0.0):
    boxes = [(10 * i + 4, 10 * j + 4, 10 * i + 6, 10 * j + 6) for i in range(10)
             for j in range(10)]
    pts = serpentine(n_points) + [offset, 0.0]
    patrol = ", ".join(f"[{x:.4f}, {z:.4f}]" for x, z in pts)
    return level_text(boxes, W=100.0, H=100.0, start=(1.0, 1.0),
                      exit_=((98.0, 98.0), (99.5, 99.5)),
                      extra=f'[[guard]]\nname = "g"\nmode = "pingpong"\npatrol = [{patrol}]\n')


def test_long_patrol_among_100_boxes_loads():
    lv = load_level_text(big_level(1500), "t.toml")
    assert len(lv.boxes) == 100 and len(lv.guards[0].patrol) == 1500


def test_vectorised_and_loop_report_the_same_errors(monkeypatch):
    import umbra.game.level.sections as sections
    from umbra.game.level import geometry

    crossing = big_level(200, offset=-5.5)     # lanes at x = 10k + 4.5 run through boxes
    grazing = big_level(200, offset=-3.9)      # lanes 0.1 m beside the boxes
    out = {}
    for method in ("vectorised", "loop"):
        monkeypatch.setattr(sections, "check_geometry",
                            lambda *a, m=method, **k: geometry.check_geometry(*a, method=m, **k))
        for name, text in (("crossing", crossing), ("grazing", grazing)):
            with pytest.raises(LevelError) as info:
                load_level_text(text, "t.toml")
            out[method, name] = (info.value.errors, info.value.places)
    for name in ("crossing", "grazing"):
        assert out["vectorised", name] == out["loop", name]
    errs = out["vectorised", "crossing"][0]
    assert sum("crosses box" in e for e in errs) > 10
    assert any("passes 0.10 m from box" in e for e in out["vectorised", "grazing"][0])
    # Every segment error is placed on its segment.
    for e, place in zip(*out["vectorised", "crossing"]):
        if "segment" in e:
            assert place[0] == "segment"


def test_check_geometry_rejects_unknown_method():
    with pytest.raises(ValueError):
        check_geometry(Checker("x"), np.zeros(2), np.ones(2), None, None, None, [], [], [],
                       [], 0.3, method="fast")


# -- openings and the walk grid -----------------------------------------------------------
@pytest.mark.parametrize("door", [0.8, 0.71, 1.0])
def test_a_door_the_player_fits_through_is_open(door):
    assert errors(level_text(wall_with_door(door))) == []


@pytest.mark.parametrize("door,centre", [(0.8, 4.013), (0.8, 3.977), (0.75, 4.1)])
def test_door_open_wherever_it_sits_between_cell_centres(door, centre):
    assert errors(level_text(wall_with_door(door, centre=centre))) == []


@pytest.mark.parametrize("door", [0.59, 0.5, 0.3])
def test_a_door_narrower_than_the_player_is_closed(door):
    errs = errors(level_text(wall_with_door(door)))
    assert len(errs) == 1
    assert "cannot be reached on foot from the player start (1.0, 4.0)" in errs[0]
    assert "closed off by box 'w0', box 'w1'" in errs[0]
    assert "no opening is 0.7 m wide: the player's 0.6 m plus two 0.05 m walk-grid cells" in errs[0]


def test_diagonal_gap_between_two_boxes():
    # Two boxes meeting corner to corner with a 0.8 m diagonal gap between them, in a
    # wall that closes the rest: the player (0.6 m) walks through the diagonal gap.
    g = 0.8 / np.sqrt(2)
    boxes = [(5.0, 0.0, 6.0, 4.0), (6.0 + g, 4.0 + g, 7.0 + g, 8.0)]
    # A wall closing x = 5..6 above z = 4 and x = 6+g..7+g below: only the gap is open.
    boxes += [(5.0, 4.0 + g + 0.3, 6.0, 8.0), (6.0 + g, 0.0, 7.0 + g, 4.0 - 0.3)]
    assert errors(level_text(boxes)) == []


def test_tiny_exit_in_an_empty_world_is_reachable():
    assert errors(level_text(exit_=((10.0, 4.0), (10.01, 4.01)))) == []


def test_exit_too_close_to_geometry_names_it():
    # A 1 cm exit 0.2 m from a box: the player's centre cannot stand there.
    errs = errors(level_text([(10.2, 3.0, 11.0, 5.0)], exit_=((10.0, 4.0), (10.01, 4.01))))
    assert len(errs) == 1
    assert "has no point where the player (radius 0.3 m) can stand" in errs[0]
    assert "closer than 0.3 m to box 'w0'" in errs[0]
    errs = errors(level_text(exit_=((11.8, 4.0), (11.9, 4.2))))
    assert "closer than 0.3 m to the edge of the world" in errs[0]


def test_walk_grid_joins_points_between_cell_centres_exactly():
    fps = [box_footprint("b", (4.0, 0, 0.0), (4.2, 2, 3.7))]
    g = WalkGrid.from_footprints((0, 0), (8, 4), fps, cell=0.25, radius=0.3)
    # The free band above the box is z in [4.0 - 0.3] ... only 0.0 m: closed. Cells see
    # nothing there; a 1 cm rectangle beside the box is joined by an exact segment.
    assert g.reachable_rect([1, 2], [3.5, 1.0], [3.51, 1.01])
    assert not g.reachable_rect([1, 2], [3.85, 1.0], [3.86, 1.01])   # 0.15 m from the box
    assert g.clear_segments([[1.0, 2.0]], [[3.6, 2.0]])[0]
    assert not g.clear_segments([[1.0, 2.0]], [[3.8, 2.0]])[0]
    assert not g.clear_segments([[1.0, 2.0]], [[0.2, 2.0]])[0]       # world edge


def test_check_cell():
    assert check_cell((0, 0), (24, 16)) == pytest.approx(0.05)
    assert check_cell((0, 0), (500, 500)) == pytest.approx(0.25)


@pytest.mark.parametrize("angle", [0.0, 17.0, 45.0, 71.0, 90.0])
def test_rotated_wall_gap_open_with_margin_closed_below_the_width(angle):
    """A wall across a 12 x 12 m world at any angle, with one gap: open when the gap is
    at least 2 r + 2 cells wide, closed when it is narrower than 2 r."""
    from umbra.game.level.walkgrid import Footprint

    th = np.radians(angle)
    along = np.array([np.cos(th), np.sin(th)])
    normal = np.array([-along[1], along[0]])
    c = np.array([6.0, 6.0])

    def rect(t0, t1):
        pts = [c + along * t + normal * s for t in (t0, t1) for s in (-0.1, 0.1)]
        return Footprint("mesh", f"w{t0}", convex_hull_2d(pts))

    cell = check_cell((0, 0), (12, 12))
    start, goal = c - normal * 3.0, c + normal * 3.0
    for gap, open_ in ((2 * 0.3 + 2 * cell, True), (0.9, True), (0.59, False), (0.4, False)):
        for offset in (0.0, 0.013, 0.031):
            fps = [rect(-20.0, offset - gap / 2), rect(offset + gap / 2, 20.0)]
            g = WalkGrid.from_footprints((0, 0), (12, 12), fps, cell=cell, radius=0.3)
            got = g.reachable_rect(start, goal - 0.2, goal + 0.2)
            assert got == open_, (angle, gap, offset)


# --------------------------------------------------------------------------------------
# Moved from test_gaps_level.py, whose docstring said: Level checks the audit's mutants
# slipped past: lamp height against boxes in the loader, and walk-grid connectivity
# through a diagonal gap between two boxes.
# --------------------------------------------------------------------------------------

# crate-2 spans x 12..14, y 0..2, z 6..8; the lamp is placed around it.
LEVEL = textwrap.dedent("""
    [level]
    name = "Lamp and crate"
    ambient = 0.05
    [world]
    min = [0.0, 0.0]
    max = [20.0, 12.0]
    [player]
    start = [2.0, 2.0]
    [exit]
    min = [17.0, 9.0]
    max = [19.5, 11.5]
    [[box]]
    name = "crate-2"
    min = [12.0, 0.0, 6.0]
    max = [14.0, 2.0, 8.0]
    [[lamp]]
    name = "lamp-1"
    position = [{x}, {y}, {z}]
    direction = [0.0, -1.0, 0.0]
    outer_angle = 30.0
    inner_angle = 20.0
    range = 6.0
    intensity = 10.0
""")


def load_with_lamp(x, y, z):
    return load_level_text(LEVEL.format(x=x, y=y, z=z), "lamp.toml")


@pytest.mark.parametrize("y", [2.0 + 1e-6, 2.5, 4.0])
def test_lamp_above_a_box_is_valid(y):
    """Over the crate's floor rectangle but above its top: a ceiling lamp over a crate."""
    level = load_with_lamp(13.0, y, 7.0)
    np.testing.assert_array_equal(level.lamps[0].light.position, [13.0, y, 7.0])


@pytest.mark.parametrize("x, y, z", [(13.0, 2.0 - 1e-6, 7.0), (13.0, 1.0, 7.0),
                                     (12.0 + 1e-6, 1e-6, 8.0 - 1e-6)])
def test_lamp_inside_a_box_is_an_error(x, y, z):
    with pytest.raises(LevelError) as err:
        load_with_lamp(x, y, z)
    msg = str(err.value)
    assert "lamp.toml" in msg and "lamp[0].position" in msg and "inside box 'crate-2'" in msg, msg


@pytest.mark.parametrize("x, z", [(11.9, 7.0), (14.1, 7.0), (13.0, 5.9), (13.0, 8.1)])
def test_lamp_beside_a_box_at_its_height_is_valid(x, z):
    level = load_with_lamp(x, 1.0, z)
    assert level.lamps[0].light.position[1] == 1.0


# -- walk grid: two boxes meeting at a corner ----------------------------------------
# Box A covers x 4..5, z 0..3 and box B x 5..6, z 3..6: together a wall across the
# 10 x 6 m world whose only "gap" is the shared corner (5, 3), zero wide. With 0.25 m
# cells and a thin walker (radius 0.05 m) the cells either side of the corner, centres
# (4.875, 3.125) and (5.125, 2.875), are free and touch only diagonally.
CELL, RADIUS = 0.25, 0.05
WALL = [box_footprint("A", (4.0, 0.0, 0.0), (5.0, 2.0, 3.0)),
        box_footprint("B", (5.0, 0.0, 3.0), (6.0, 2.0, 6.0))]


def corner_grid(footprints=WALL):
    return WalkGrid.from_footprints((0.0, 0.0), (10.0, 6.0), footprints, cell=CELL, radius=RADIUS)


def test_diagonal_gap_between_two_boxes_is_not_passable():
    g = corner_grid()
    left, right = g.to_cell([[4.875, 3.125], [5.125, 2.875]])
    # The construction: the two cells are free, diagonal neighbours, both orthogonal
    # cells between them blocked.
    assert g.free[tuple(left)] and g.free[tuple(right)]
    assert (right - left).tolist() == [1, -1]
    assert not g.free[left[0] + 1, left[1]] and not g.free[left[0], left[1] - 1]
    # ... and they are not connected, nor is anything left of the wall to the right of it.
    assert g.labels[tuple(left)] != g.labels[tuple(right)]
    assert g.component([1.0, 3.0]) > 0 and g.component([9.0, 3.0]) > 0
    assert not g.reachable([1.0, 3.0], [9.0, 3.0])
    assert not g.reachable_rect([1.0, 3.0], [8.5, 0.5], [9.5, 5.5])
    assert len(np.unique(g.labels[g.free])) == 2
    # The guards' path finder agrees: no path squeezes through the corner.
    assert PathFinder(g).path([1.0, 3.0], [9.0, 3.0]) is None


def test_opening_the_corner_connects_both_sides():
    """The control: move box B 0.25 m up (a real 0.25 m gap) and the sides join."""
    opened = [WALL[0], box_footprint("B", (5.0, 0.0, 3.25), (6.0, 2.0, 6.0))]
    g = corner_grid(opened)
    assert g.reachable([1.0, 3.0], [9.0, 3.0])
    assert len(np.unique(g.labels[g.free])) == 1
    path = PathFinder(g).path([1.0, 3.0], [9.0, 3.0])
    assert path is not None and np.allclose(path[-1], [9.0, 3.0])


def test_a_lamp_inside_boxes_is_reported_once_per_box_in_file_order():
    lamps = ('[[lamp]]\nname = "l0"\nposition = [5.0, 1.0, 6.5]\ndirection = [0.0, -1.0, 0.0]\n'
             'outer_angle = 30.0\nrange = 5.0\nintensity = 4.0\n'
             '[[lamp]]\nname = "l1"\nposition = [5.0, 2.0, 1.0]\ndirection = [0.0, -1.0, 0.0]\n'
             'outer_angle = 30.0\nrange = 5.0\nintensity = 4.0\n')
    boxes = [(4.0, 6.0, 6.0, 7.0), (0.5, 0.5, 1.5, 1.5), (4.5, 6.2, 5.5, 6.8)]
    got = [e for e in errors(level_text(boxes, extra=lamps)) if "lamp" in e]
    assert got == ["t.toml: lamp[0].position: lamp (5.0, 1.0, 6.5) is inside box 'w0'",
                   "t.toml: lamp[0].position: lamp (5.0, 1.0, 6.5) is inside box 'w2'"]

"""Walk grid rasterisation, coordinates and reachability."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from umbra.game.level import load_level
from umbra.game.level.walkgrid import (
    PLAYER_RADIUS,
    WalkGrid,
    box_footprint,
    convex_hull_2d,
    polygon_distance,
    segment_polygon_distance,
)
from umbra.game.level.footprints import _seg_seg_distance
from umbra.game.level.walkgrid import MAX_CHECK_CELLS, Footprint, PolygonSet, check_cell, mesh_footprint

LEVELS = Path(__file__).parent.parent / "levels"


def grid(boxes, world=(10.0, 6.0), cell=0.25, radius=PLAYER_RADIUS):
    fps = [box_footprint(f"b{i}", (b[0], 0, b[1]), (b[2], 2, b[3])) for i, b in enumerate(boxes)]
    return WalkGrid.from_footprints((0, 0), world, fps, cell=cell, radius=radius)


def test_shape_coordinates_round_trip():
    g = grid([])
    assert g.shape == (40, 24) and g.free.dtype == bool and not g.free.flags.writeable
    ij = np.array([[0, 0], [3, 7], [39, 23]])
    np.testing.assert_array_equal(g.to_cell(g.to_world(ij)), ij)
    np.testing.assert_allclose(g.to_world([0, 0]), [0.125, 0.125])
    np.testing.assert_array_equal(g.to_cell([[2.3, 1.1]]), [[9, 4]])


def test_world_edge_and_box_inflated_by_radius():
    g = grid([(4.0, 2.0, 6.0, 4.0)])
    assert not g.is_free([0.1, 3.0]) and g.is_free([0.5, 3.0])   # world edge
    assert not g.is_free([5.0, 3.0])                            # inside the box
    assert not g.is_free([3.85, 3.0])                           # within 0.3 m
    assert g.is_free([3.6, 3.0])
    # Every free cell centre keeps the radius from the box.
    centres = g.to_world(np.argwhere(g.free))
    d = box_footprint("b", (4, 0, 2), (6, 2, 4)).distance(centres)
    assert d.min() >= PLAYER_RADIUS


def test_reachability_with_a_wall_and_a_gap():
    wall = (4.8, 0.0, 5.2, 6.0)
    assert not grid([wall]).reachable([1, 3], [9, 3])
    gap = [(4.8, 0.0, 5.2, 4.0)]  # 2 m gap at z > 4
    g = grid(gap)
    assert g.reachable([1, 3], [9, 3])
    # A gap narrower than the player's diameter is closed.
    assert not grid([(4.8, 0.0, 5.2, 5.6)]).reachable([1, 3], [9, 3])
    assert g.reachable_rect([1, 3], [8, 1], [9.5, 2])


def test_neighbours_no_corner_cutting():
    g = grid([])
    n = dict(g.neighbours((10, 10)))
    assert len(n) == 8 and n[(11, 11)] == pytest.approx(0.25 * np.sqrt(2))
    g2 = grid([(2.0, 2.0, 3.0, 3.0)])
    ij = tuple(g2.to_cell([1.55, 1.55]))
    for (a, b), _ in g2.neighbours(ij):
        assert g2.free[a, b]


def test_nearest_free():
    g = grid([(4.0, 2.0, 6.0, 4.0)])
    assert g.nearest_free([5.0, 3.0]) is None
    ij = g.nearest_free([3.8, 3.0], max_dist=0.5)
    assert ij is not None and g.free[ij]


def test_polygon_and_segment_distance():
    sq = box_footprint("s", (0, 0, 0), (1, 1, 1)).polygon
    np.testing.assert_allclose(polygon_distance(sq, [[0.5, 0.5], [2, 0.5], [2, 2]]),
                               [0, 1, np.sqrt(2)])
    assert segment_polygon_distance(np.array([-1.0, 0.5]), np.array([2.0, 0.5]), sq) == 0
    assert segment_polygon_distance(np.array([-1.0, 1.5]), np.array([2.0, 1.5]), sq) == pytest.approx(0.5)
    hull = convex_hull_2d([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]])
    assert len(hull) == 4


@pytest.mark.parametrize("name", ["tutorial", "warehouse", "courtyard", "stress"])
def test_from_level_start_and_patrols_on_free_cells(name):
    lv = load_level(LEVELS / f"{name}.toml")
    g = WalkGrid.from_level(lv)
    assert g.component(lv.player_start) > 0
    # Not reachable_rect again (load_level has already asked it): a walk to the exit
    # found by the guards' path finder ends inside the exit zone, each straight leg
    # clear by the exact segment test; and the same grid with the exit walled in
    # (0.1 m walls 0.05 m around it) cannot reach it.
    from umbra.game.world.pathing import PathFinder

    centre = (np.asarray(lv.exit_min) + lv.exit_max) / 2
    path = PathFinder(g).path(lv.player_start, centre)
    assert path is not None and len(path) > 0
    legs = np.vstack([lv.player_start, path])
    assert g.clear_segments(legs[:-1], legs[1:]).all()
    assert g.is_free(legs).all()
    assert np.all(path[-1] >= lv.exit_min) and np.all(path[-1] <= lv.exit_max)
    lo, hi = np.asarray(lv.exit_min) - 0.05, np.asarray(lv.exit_max) + 0.05
    seal = [box_footprint(f"seal-{i}", (a[0], 0, a[1]), (b[0], 2, b[1])) for i, (a, b) in enumerate([
        ((lo[0] - 0.1, lo[1] - 0.1), (hi[0] + 0.1, lo[1])), ((lo[0] - 0.1, hi[1]), (hi[0] + 0.1, hi[1] + 0.1)),
        ((lo[0] - 0.1, lo[1]), (lo[0], hi[1])), ((hi[0], lo[1]), (hi[0] + 0.1, hi[1]))])]
    sealed = WalkGrid.from_footprints(lv.world_min, lv.world_max, list(g.footprints) + seal,
                                      cell=g.cell, radius=g.radius)
    assert not sealed.reachable_rect(lv.player_start, lv.exit_min, lv.exit_max)
    for guard in lv.guards:
        for p in guard.patrol:
            assert g.component(p) > 0


def test_component_and_nearest_free_beside_the_grids_low_edges():
    # A grid free to its edges (no footprints, no clearance): a point in the first cell
    # of either axis still joins the one component and finds its own cell. Mutation run
    # (issue 19): a window clamped with min() for max() starts at a negative index,
    # which numpy slices from the far end (nothing found).
    from umbra.game.level.walkgrid import WalkGrid

    g = WalkGrid.from_footprints((-2.0, 1.0), (3.0, 4.0), [], cell=0.5, radius=0.0)
    for p in [(-1.9, 2.1), (0.1, 1.1), (-1.9, 1.1), (2.9, 3.9)]:
        assert g.component(p) == 1, p
        c = g.to_cell(np.asarray(p))
        assert g.nearest_free(p) == (int(c[0]), int(c[1])), p


# --------------------------------------------------------------------------------------
# Moved from test_mutants_walkgrid.py, whose docstring said: Footprint geometry and
# walk-grid bookkeeping by value (issue 14's mutation run found them unchecked): hulls
# and distances against hand-computed answers, the grid against a brute-force
# rasterisation in worlds whose origin is not (0, 0), the window edges of
# ``rect_reach_labels``, ``blockers`` at exactly its reach, exact neighbour lists.
# --------------------------------------------------------------------------------------

OFF = np.array([10.0, 20.0])   # shifts every shape off the origin: x and z differ
R2 = np.sqrt(2.0)


# -- footprints: hulls, outlines, distances -----------------------------------------------
def test_convex_hull_of_a_pentagon_with_inner_points_is_its_corners_ccw():
    corners = np.array([[0, 0], [4, 0], [5, 3], [2, 5], [-1, 3]], float)
    inner = np.array([[2, 2], [1, 1], [3, 2], [4, 1], [0, 2], [2, 4]], float)
    hull = convex_hull_2d(np.vstack([inner, corners]) + OFF)
    # Starts at the lexicographically smallest point, counter-clockwise.
    np.testing.assert_array_equal(hull, corners[[4, 0, 1, 2, 3]] + OFF)


def test_convex_hull_drops_points_on_an_edge():
    pts = np.array([[0, 0], [1, 0], [2, 0], [2, 1], [2, 2], [1, 2], [0, 2], [0, 1]], float) + OFF
    np.testing.assert_array_equal(convex_hull_2d(pts), np.array([[0, 0], [2, 0], [2, 2], [0, 2]]) + OFF)


def test_mesh_footprint_is_the_hull_of_its_part_in_the_blocking_band():
    # An upside-down pyramid (apex on the floor, 4 m base at 3.6 m): what blocks a walker
    # is its cut at the top of the band (1.8 m), a 2 m square, not its 4 m bounds.
    v = [[0.0, 0.0, 0.0], [-2.0, 3.6, -2.0], [2.0, 3.6, -2.0], [2.0, 3.6, 2.0], [-2.0, 3.6, 2.0]]
    f = [[0, 2, 1], [0, 3, 2], [0, 4, 3], [0, 1, 4], [1, 2, 3], [1, 3, 4]]
    fp = mesh_footprint("m", v, f)
    got = fp.polygon[np.lexsort(fp.polygon.T[::-1])]
    np.testing.assert_allclose(got, [[-1.0, -1.0], [-1.0, 1.0], [1.0, -1.0], [1.0, 1.0]],
                               atol=1e-12)
    x, z = fp.polygon.T
    assert 0.5 * float(x @ np.roll(z, -1) - z @ np.roll(x, -1)) == pytest.approx(4.0)   # CCW
    assert fp.label == "mesh 'm'"


TRIANGLE = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]]) + OFF          # CCW
# Points: inside, on an edge, below, left, beyond the hypotenuse, past a corner.
TRI_POINTS = np.array([[1.0, 1.0], [2.0, 0.0], [2.0, -1.0], [-1.0, 1.0], [3.0, 3.0], [5.0, 0.0]]) + OFF
TRI_DIST = [0.0, 0.0, 1.0, 1.0, R2, 1.0]


def test_polygon_distance_of_a_triangle_off_the_origin():
    np.testing.assert_allclose(polygon_distance(TRIANGLE, TRI_POINTS), TRI_DIST, atol=1e-12)


def test_polygon_set_point_distances_of_a_triangle_off_the_origin():
    ps = PolygonSet.of([TRIANGLE])
    np.testing.assert_allclose(ps.point_distances(TRI_POINTS)[:, 0], TRI_DIST, atol=1e-12)
    # Within 2 m every pair is computed, so the answer is the same.
    np.testing.assert_allclose(ps.point_distances(TRI_POINTS, within=2.0)[:, 0], TRI_DIST,
                               atol=1e-12)


def test_polygon_set_within_includes_a_pair_at_exactly_that_distance():
    sq = box_footprint("s", (0, 0, 0), (1, 1, 1)).polygon
    ps = PolygonSet.of([sq])
    d = ps.point_distances([[1.5, 0.5], [0.5, -0.5], [1.75, 0.5]], within=0.5)
    np.testing.assert_array_equal(d[:, 0], [0.5, 0.5, np.inf])
    s = ps.segment_distances([[1.5, 0.2], [-0.5, 2.0]], [[1.5, 0.8], [-0.5, 3.0]], within=0.5)
    np.testing.assert_array_equal(s[:, 0], [0.5, np.inf])


def test_polygon_set_segment_distance_to_a_vertex_between_the_ends():
    # The segment x = 2, z -1..3 passes 1 m from the square's right edge; its ends are
    # sqrt(2) and sqrt(5) from the square: the distance comes from the square's corners.
    sq = box_footprint("s", (0, 0, 0), (1, 1, 1)).polygon
    ps = PolygonSet.of([sq, TRIANGLE - OFF + [3.0, 0.0]])
    d = ps.segment_distances([[2.0, -1.0]], [[2.0, 3.0]])
    np.testing.assert_allclose(d, [[1.0, 1.0]], atol=1e-12)


def test_segment_polygon_distance_to_the_middle_of_a_square_edge():
    sq = box_footprint("s", (0, 0, 0), (2, 1, 2)).polygon + OFF
    a, b = np.array([3.0, 0.5]) + OFF, np.array([3.0, 1.5]) + OFF
    assert segment_polygon_distance(a, b, sq) == pytest.approx(1.0, abs=1e-12)
    a, b = np.array([0.5, -1.5]) + OFF, np.array([1.5, -1.5]) + OFF
    assert segment_polygon_distance(a, b, sq) == pytest.approx(1.5, abs=1e-12)
    # The closing edge (last vertex -> first) of a triangle.
    a, b = np.array([-1.0, 1.0]) + OFF, np.array([-1.0, 3.0]) + OFF
    assert segment_polygon_distance(a, b, TRIANGLE) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("p0, p1, q0, q1, expected", [
    ((0, 0), (4, 4), (0, 4), (4, 0), 0.0),          # proper crossing
    ((0, 0), (4, 0), (2, 1), (2, 3), 1.0),          # T: closest is mid-segment
    ((0, 0), (4, 0), (1, 2), (3, 2), 2.0),          # parallel, overlapping in x
    ((0, 0), (1, 0), (4, 4), (5, 4), 5.0),          # apart: end to end
    ((0, 0), (0, 4), (1, 1), (3, 3), 1.0),          # skew, not crossing
])
@pytest.mark.parametrize("off", [OFF, -OFF], ids=["+x+z", "-x-z"])
def test_segment_segment_distance_off_the_origin(p0, p1, q0, q1, expected, off):
    args = [np.asarray(p, float) + off for p in (p0, p1, q0, q1)]
    assert _seg_seg_distance(*args) == pytest.approx(expected, abs=1e-12)
    assert _seg_seg_distance(*args[2:], *args[:2]) == pytest.approx(expected, abs=1e-12)


# -- walk grid: rasterisation against brute force ---------------------------------------
def brute_free(lo, hi, cell, radius, fps):
    """free[i, j] straight from the definition: the disc at the cell centre lies in the
    world and keeps ``radius`` from every footprint."""
    n = np.maximum(np.ceil((np.asarray(hi) - lo) / cell - 1e-9).astype(int), 1)
    ii, jj = np.meshgrid(np.arange(n[0]), np.arange(n[1]), indexing="ij")
    c = np.asarray(lo) + (np.stack([ii, jj], axis=-1) + 0.5) * cell
    free = ((c >= np.asarray(lo) + radius) & (c <= np.asarray(hi) - radius)).all(axis=-1)
    for fp in fps:
        free &= fp.distance(c) >= radius
    return free


def scene(lo):
    lo = np.asarray(lo, float)
    boxes = [box_footprint("a", (lo[0] + 1.3, 0, lo[1] + 0.9), (lo[0] + 2.1, 1, lo[1] + 3.7)),
             box_footprint("b", (lo[0] + 4.2, 0, lo[1] + 2.6), (lo[0] + 4.9, 1, lo[1] + 3.1)),
             box_footprint("c", (lo[0] + 6.55, 0, lo[1] - 1.0), (lo[0] + 9.0, 1, lo[1] + 0.6)),
             # against the world's min-x edge
             box_footprint("d", (lo[0] - 1.0, 0, lo[1] + 4.1), (lo[0] + 0.08, 1, lo[1] + 4.6))]
    tri = Footprint("mesh", "t", np.array([[3.1, 4.2], [5.3, 4.4], [3.4, 5.5]]) + lo)
    return boxes + [tri]


@pytest.mark.parametrize("lo", [(3.2, 1.7), (-3.2, -1.7)])
@pytest.mark.parametrize("radius", [0.05, 0.3])
def test_grid_matches_the_brute_force_definition(lo, radius):
    lo = np.asarray(lo)
    hi = lo + [8.0, 6.0]
    fps = scene(lo)
    g = WalkGrid.from_footprints(lo, hi, fps, cell=0.25, radius=radius)
    expected = brute_free(lo, hi, 0.25, radius, fps)
    assert g.shape == (32, 24)
    np.testing.assert_array_equal(g.free, expected)
    assert 0 < expected.sum() < expected.size   # the footprints and edges do block cells


def test_a_cell_centre_exactly_radius_from_the_world_edge_is_free():
    g = WalkGrid.from_footprints((0.0, 0.0), (10.0, 6.0), [], cell=0.25, radius=0.125)
    assert g.free.all()
    g = WalkGrid.from_footprints((0.0, 0.0), (10.0, 6.0), [], cell=0.25, radius=0.126)
    assert g.free.sum() == 38 * 22 and not g.free[0].any() and not g.free[:, -1].any()


def test_grid_adds_a_cell_only_past_float_noise():
    assert WalkGrid.from_footprints((0, 0), (10.0 + 1e-10, 6.0), []).shape == (40, 24)
    assert WalkGrid.from_footprints((0, 0), (10.0 + 4e-10, 6.0), []).shape == (41, 24)


def test_check_cell_of_a_long_thin_world_counts_its_true_area():
    # 40 km x 0.5 m: 20000 m^2 needs cells of sqrt(20000 / 4e6) = 0.0707 m -> 0.071 m.
    assert check_cell((0.0, 0.0), (40000.0, 0.5)) == 0.071
    assert (40000.0 / 0.071) * (0.5 / 0.071) <= MAX_CHECK_CELLS
    assert check_cell((0.0, 0.0), (20.0, 10.0)) == 0.05


def test_in_grid_on_each_bound_of_a_non_square_grid():
    g = WalkGrid.from_footprints((0, 0), (10.0, 6.0), [], cell=0.25)
    assert g.shape == (40, 24)
    ij = np.array([[0, 0], [39, 23], [-1, 0], [0, -1], [40, 0], [0, 24], [30, 5], [5, 30],
                   [39, 0], [0, 23]])
    np.testing.assert_array_equal(g.in_grid(ij), [1, 1, 0, 0, 0, 0, 1, 0, 1, 1])


# -- rect_reach_labels at the edges of its window ----------------------------------------
# A wall 0.2..0.55 m from one edge of a 10 m x 6 m world (it blocks the second row of
# cells) cuts off a one-cell strip along that edge; the rectangle lies in the strip, between the edge and the strip's cell
# centres, so only the strip's cells can walk into it.
STRIPS = {
    "x min": ((0.2, -1.0, 0.55, 7.0), (0.0, 2.0, 0.1, 3.0), (0, 9)),
    "z min": ((-1.0, 0.2, 11.0, 0.55), (2.0, 0.0, 3.0, 0.1), (9, 0)),
    "x max": ((9.45, -1.0, 9.8, 7.0), (9.9, 2.0, 10.0, 3.0), (39, 9)),
    "z max": ((-1.0, 5.45, 11.0, 5.8), (2.0, 5.9, 3.0, 6.0), (9, 23)),
}


@pytest.mark.parametrize("edge", list(STRIPS))
def test_rect_reach_labels_finds_a_strip_along_each_edge(edge):
    (x0, z0, x1, z1), (rx0, rz0, rx1, rz1), strip_cell = STRIPS[edge]
    wall = box_footprint("w", (x0, 0, z0), (x1, 2, z1))
    g = WalkGrid.from_footprints((0, 0), (10.0, 6.0), [wall], cell=0.25, radius=0.05)
    strip = int(g.labels[strip_cell])
    assert strip > 0 and g.labels[20, 12] > 0 and strip != g.labels[20, 12]
    np.testing.assert_array_equal(g.rect_reach_labels((rx0, rz0), (rx1, rz1)), [strip])


def test_rect_reach_labels_outside_the_grid_is_empty_with_the_labels_dtype():
    g = WalkGrid.from_footprints((0, 0), (10.0, 6.0), [], cell=0.25, radius=0.05)
    assert g.rect_reach_labels((2.0, 2.0), (3.0, 3.0)).tolist() == [1]
    for lo, hi in [((20.0, 2.0), (21.0, 3.0)), ((2.0, 20.0), (3.0, 21.0)),
                   ((-9.0, 2.0), (-8.0, 3.0)), ((20.0, 20.0), (21.0, 21.0))]:
        for labs in (g.rect_reach_labels(lo, hi), g.rect_labels(lo, hi)):
            assert labs.shape == (0,) and labs.dtype == g.labels.dtype


def hand_grid(free, cell=1.0, radius=0.5, footprints=(), bounded=True):
    free = np.asarray(free, bool)
    world_max = np.array(free.shape, float) * cell if bounded else None
    return WalkGrid(origin=np.zeros(2), cell=cell, radius=radius, free=free,
                    world_max=world_max, footprints=tuple(footprints))


def test_an_unbounded_grid_reaches_a_rectangle_just_past_its_last_cells():
    # world_max None: nothing stops a walk off the grid's far side, so the last column
    # (row) walks into a rectangle half a cell past it; a bounded grid does not.
    for bounded, expected in [(False, [1]), (True, [])]:
        g = hand_grid(np.ones((4, 3), bool), radius=0.25, bounded=bounded)
        assert g.rect_reach_labels((4.6, 1.2), (5.0, 1.8)).tolist() == expected
        assert g.rect_reach_labels((1.2, 3.6), (1.8, 4.0)).tolist() == expected


def test_rect_labels_are_the_cells_whose_centres_lie_in_the_rectangle():
    free = np.ones((6, 5), bool)
    free[2, :] = False                      # two rooms: columns 0-1 and 3-5
    g = hand_grid(free)
    # Centres at 0.5, 1.5, ...: x 1.7..4.6 holds centres 2.5 (blocked), 3.5, 4.5.
    labs = g.rect_labels((1.7, 0.4), (4.6, 1.6))
    np.testing.assert_array_equal(labs, [0, 0, 2, 2, 2, 2])
    np.testing.assert_array_equal(g.rect_labels((0.5, 0.5), (1.5, 0.5)), [1, 1])
    assert g.rect_labels((1.6, 0.6), (2.4, 1.4)).tolist() == []
    # One column of centres (x = 1.5), and a rectangle larger than the grid.
    np.testing.assert_array_equal(g.rect_labels((1.5, 0.5), (1.5, 2.5)), [1, 1, 1])
    np.testing.assert_array_equal(g.rect_labels((-10.0, -10.0), (100.0, 100.0)),
                                  g.labels.ravel())


def test_blockers_counts_a_footprint_at_exactly_its_reach():
    free = np.zeros((8, 4), bool)
    free[3:, :] = True           # the component; column 2 (centres x = 2.5) rings it
    # reach = radius + 1.5 * cell = 2.0
    at_reach = box_footprint("at", (-0.5, 0, 0.0), (0.5, 1, 4.0))        # 2.0 m left
    beyond = box_footprint("beyond", (-0.6, 0, 0.0), (0.4, 1, 4.0))     # 2.1 m left
    above = box_footprint("above", (2.0, 0, 5.5), (3.0, 1, 6.0))        # 2.0 m above (2.5, 3.5)
    far_above = box_footprint("far", (2.0, 0, 5.6), (3.0, 1, 6.0))      # 2.1 m
    g = hand_grid(free, footprints=[beyond, at_reach, far_above, above])
    assert [fp.name for fp in g.blockers(1)] == ["at", "above"]


# -- neighbours -------------------------------------------------------------------------
def test_neighbours_of_an_open_cell_in_order():
    g = hand_grid(np.ones((5, 5), bool), cell=0.5)
    d = 0.5 * np.sqrt(2.0)
    assert g.neighbours((2, 2)) == [((3, 2), 0.5), ((1, 2), 0.5), ((2, 3), 0.5), ((2, 1), 0.5),
                                    ((3, 3), d), ((3, 1), d), ((1, 3), d), ((1, 1), d)]
    assert g.neighbours((2, 2), diagonal=False) == [((3, 2), 0.5), ((1, 2), 0.5), ((2, 3), 0.5),
                                                    ((2, 1), 0.5)]
    assert g.neighbours((0, 0)) == [((1, 0), 0.5), ((0, 1), 0.5), ((1, 1), d)]


def test_neighbours_skip_diagonals_past_a_blocked_side():
    free = np.ones((5, 5), bool)
    free[2, 3] = False
    g = hand_grid(free, cell=0.5)
    d = 0.5 * np.sqrt(2.0)
    assert g.neighbours((2, 2)) == [((3, 2), 0.5), ((1, 2), 0.5), ((2, 1), 0.5),
                                    ((3, 1), d), ((1, 1), d)]

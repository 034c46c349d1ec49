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

"""Level checks the audit's mutants slipped past: lamp height against boxes in the
loader, and walk-grid connectivity through a diagonal gap between two boxes."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from umbra.game.level import LevelError, load_level_text
from umbra.game.level.walkgrid import WalkGrid, box_footprint
from umbra.game.world.pathing import PathFinder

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

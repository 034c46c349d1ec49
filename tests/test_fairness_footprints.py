"""One footprint per mesh: what the walk grid calls walkable, collision never moves.

The loader's checks, the walk grid, the guards' paths, the player's collision and the
map all use :func:`umbra.game.level.walkgrid.mesh_footprint` (the convex hull of the mesh
over the blocking band of heights); once the walk grid used the convex hull and
collision the rectangle of the bounds, so a level that passed ``level check`` could leave
the planner stuck against empty floor.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from test_game_support import toml_level

from umbra.game.level import load_level
from umbra.game.level.walkgrid import WalkGrid, level_footprints
from umbra.game.world import Arena, Inputs, new_world, step
from umbra.game.world.player import colliders, push_out

ROOT = Path(__file__).resolve().parent.parent
STATUE = (ROOT / "levels" / "meshes" / "statue.obj").resolve()


def _mesh_level(tmp_path, yaw, scale):
    (tmp_path / "statue.obj").write_bytes(STATUE.read_bytes())
    body = f"""
[[mesh]]
name = "statue"
file = "statue.obj"
position = [6.0, 0.0, 5.0]
yaw = {yaw}
scale = {scale}
"""
    return toml_level(tmp_path, body, world=(12.0, 10.0), start=(1.0, 1.0),
                      exit_=((10.5, 8.5), (11.8, 9.8)))


def _free_centres(level, cell):
    r = level.tuning.player_radius
    grid = WalkGrid.from_level(level, cell=cell, radius=r)
    ij = np.argwhere(grid.free)
    return grid.to_world(ij), r


@pytest.mark.parametrize("yaw, scale", [(0.0, 1.0), (30.0, 1.2), (45.0, 0.7), (117.0, 2.0)])
def test_walkable_positions_are_not_moved_by_collision(tmp_path, yaw, scale):
    lv = _mesh_level(tmp_path, yaw, scale)
    pts, r = _free_centres(lv, 0.1)
    rmin, rmax, meshes = colliders(lv)
    moved = [p for p in pts if not np.array_equal(push_out(p, r, rmin, rmax, meshes=meshes), p)]
    assert not moved, moved[:3]
    # The same through the world's step (the batched collision): standing still there
    # stays there.
    arena = Arena.from_level(lv)
    near = pts[np.argsort(np.hypot(*(pts - [6.0, 5.0]).T))[:40]]   # the cells next to the mesh
    for p in near[::4]:
        w = step(replace(new_world(arena), player_pos=p.copy()), Inputs())
        np.testing.assert_array_equal(w.player_pos, p)


def test_courtyard_statue_has_one_footprint():
    lv = load_level(ROOT / "levels" / "courtyard.toml")
    fps = [f for f in level_footprints(lv) if f.kind == "mesh"]
    rmin, rmax, meshes = colliders(lv)
    assert len(fps) == len(meshes) == 1
    for j, f in enumerate(fps):
        np.testing.assert_array_equal(meshes.polygon(j), f.polygon)
    pts, r = _free_centres(lv, 0.25)
    assert all(np.array_equal(push_out(p, r, rmin, rmax, meshes=meshes), p) for p in pts)

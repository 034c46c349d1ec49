"""A mesh collides with its shape, not its bounding rectangle.

The test level ``tests/levels/slab_door.toml`` stands a 6 m x 0.3 m wall slab turned 45
degrees beside a 1.6 m door: the rectangle of the slab's bounds (4.45 m square) would
cover the doorway, its own footprint passes 1.55 m from the door's west post. The
loader, the walk grid (and so guards' paths and the planner), the player's collision in
both step forms, the RL occupancy and the map all use that one footprint.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from umbra.game.level import LevelError, load_level, load_level_text
from umbra.game.level.footprints import Footprint, level_footprints, mesh_footprint
from umbra.game.level.outline import MIN_THICKNESS, band_outline
from umbra.game.level.walkgrid import WalkGrid, check_cell
from umbra.game.world import Arena, Inputs, new_world, rollout, step
from umbra.game.world.compiled.mesh_walls import deepest_mesh as deepest_compiled
from umbra.game.world.mesh_walls import MeshWalls, deepest_mesh
from umbra.game.world.player import push_out
from umbra.game.world.reference import step_reference

LEVEL = Path(__file__).parent / "levels" / "slab_door.toml"
CENTRE = np.array([6.4, 4.2])                       # the slab's position (x, z)
ALONG = np.array([1.0, -1.0]) / math.sqrt(2.0)      # its long axis after yaw 45
ACROSS = np.array([1.0, 1.0]) / math.sqrt(2.0)      # its face normal, towards the door
HALF_LEN, HALF_THICK = 3.0, 0.15
DOOR = (np.array([7.0, 6.0]), np.array([8.6, 6.4]))


@pytest.fixture(scope="module")
def level():
    return load_level(LEVEL)


@pytest.fixture(scope="module")
def arena(level):
    return Arena.from_level(level)


def _slab_corners():
    return np.array([CENTRE + a * HALF_LEN * ALONG + b * HALF_THICK * ACROSS
                     for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))])


def _sorted(poly):
    return poly[np.lexsort(np.asarray(poly).T[::-1])]


def test_turned_slab_footprint_is_its_own_rectangle(level):
    (fp,) = [f for f in level_footprints(level) if f.kind == "mesh"]
    np.testing.assert_allclose(_sorted(fp.polygon), _sorted(_slab_corners()), atol=1e-12)
    x, z = fp.polygon.T
    area = 0.5 * float(x @ np.roll(z, -1) - z @ np.roll(x, -1))
    assert area == pytest.approx(2 * HALF_LEN * 2 * HALF_THICK)     # CCW, 1.8 m^2
    lo, hi = level.meshes[0].bounds
    assert hi[0] - lo[0] == pytest.approx(4.45477, abs=1e-5)         # not the bounds' 19.8 m^2


def test_footprint_is_cut_to_the_blocking_band():
    # A 1 m cube floating from 1.5 m to 2.5 m blocks with the part below 1.8 m; one
    # wholly above 1.8 m does not block; a quad seen edge on gets a 1 mm sliver.
    import trimesh

    cube = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    v, f = np.asarray(cube.vertices), np.asarray(cube.faces)
    low = mesh_footprint("c", v + [0.0, 2.0, 0.0], f)
    np.testing.assert_allclose(_sorted(low.polygon), [[-0.5, -0.5], [-0.5, 0.5], [0.5, -0.5],
                                                      [0.5, 0.5]])
    assert band_outline(v + [0.0, 2.4, 0.0], f, 0.0, 1.8) is None
    quad = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    sliver = band_outline(quad, [[0, 1, 2], [0, 2, 3]], 0.0, 1.8)
    np.testing.assert_allclose(_sorted(sliver), [[-5e-4, -5e-4], [-5e-4, 5e-4],
                                                 [2.0005, -5e-4], [2.0005, 5e-4]])
    assert MIN_THICKNESS == 1e-3


def test_grid_clearance_of_a_many_sided_hull_is_its_exact_distance():
    # The walk grid's fast raster (edge lines bound the distance) gives exactly
    # polygon_distance >= radius, for hulls of 3 to 60 vertices and any radius.
    from umbra.game.level.footprints import grid_clear_of_polygon, polygon_distance
    from umbra.game.level.outline import convex_outline

    rng = np.random.default_rng(2)
    xs, zs = np.linspace(-1.0, 4.0, 61), np.linspace(-1.0, 4.0, 47)
    gx, gz = np.meshgrid(xs, zs, indexing="ij")
    for k in (3, 5, 12, 60):
        poly = convex_outline(rng.uniform(0.0, 3.0, (k, 2)))
        for r in (0.05, 0.3, 0.7):
            want = polygon_distance(poly, np.stack([gx, gz], axis=-1)) >= r
            got = grid_clear_of_polygon(poly, xs, zs, r)
            assert (got == want).all() and want.any() and (~want).any()


def test_the_door_beside_the_slab_is_open_and_was_closed_by_the_rectangle(level):
    fps = level_footprints(level)
    r = level.tuning.player_radius
    cell = check_cell(level.world_min, level.world_max)
    grid = WalkGrid.from_footprints(level.world_min, level.world_max, fps, cell=cell, radius=r)
    assert grid.reachable_rect(level.player_start, level.exit_min, level.exit_max)
    # The former rule (the mesh as the rectangle of its bounds) closes the door.
    lo, hi = level.meshes[0].bounds
    rect = Footprint("mesh", "slab", np.array([[lo[0], lo[2]], [hi[0], lo[2]], [hi[0], hi[2]],
                                               [lo[0], hi[2]]]))
    old = WalkGrid.from_footprints(level.world_min, level.world_max,
                                   [f if f.kind == "box" else rect for f in fps], cell=cell,
                                   radius=r)
    assert not old.reachable_rect(level.player_start, level.exit_min, level.exit_max)


def test_loader_checks_points_against_the_slab_not_its_bounds(level):
    text = LEVEL.read_text()
    # The guard's first patrol point lies inside the slab's bounds, 1.41 m off its face.
    p = np.array(level.guards[0].patrol[0])
    lo, hi = level.meshes[0].bounds
    assert (p > lo[[0, 2]]).all() and (p < hi[[0, 2]]).all()
    assert float((p - CENTRE) @ ACROSS) - HALF_THICK == pytest.approx(1.4056, abs=1e-4)
    inside = CENTRE + 2.0 * ALONG
    bad = text.replace("patrol = [[8.2, 4.6], [11.0, 4.6]]",
                       f"patrol = [[{inside[0]:.4f}, {inside[1]:.4f}], [11.0, 4.6]]")
    with pytest.raises(LevelError) as exc:
        load_level_text(bad, LEVEL)
    assert any("guard[0].patrol[0]" in e and "inside mesh 'slab'" in e
               for e in exc.value.errors), exc.value.errors


def test_guard_path_goes_round_the_slab_and_through_the_door(arena):
    r = arena.tuning.player_radius
    path = np.asarray(arena.paths.path(arena.level.player_start, [10.0, 9.0]))
    assert len(path) >= 3
    poly = arena.mesh_walls.polygon(0)
    d = Footprint("mesh", "slab", poly).distance(path)
    assert d.min() >= r - 1e-9
    lo, hi = DOOR
    # The one crossing of the wall's line is inside the doorway.
    k = int(np.argmax(path[:, 1] > 6.2))
    a, b = path[k - 1], path[k]
    x = a[0] + (6.2 - a[1]) / (b[1] - a[1]) * (b[0] - a[0])
    assert lo[0] + r <= x <= hi[0] - r
    # It rounds the slab's north end (no way past its south end, which meets the wall).
    assert path[:, 0].max() > (CENTRE + HALF_LEN * ALONG)[0]


def test_planner_escapes_through_the_door(arena):
    from umbra.game.sim import run_episode

    res = run_episode(arena, "planner", seed=0, max_seconds=60.0, record_inputs=True)
    assert res.status == "escaped"
    worlds = rollout(new_world(arena, seed=0), np.asarray(res.inputs))
    pos = np.array([w.player_pos for w in worlds])
    lo, hi = DOOR
    through = (pos[:, 0] >= lo[0]) & (pos[:, 0] <= hi[0]) & (pos[:, 1] >= lo[1]) & \
        (pos[:, 1] <= hi[1])
    assert through.any()
    # ... and never closer to the slab than its radius (collision never had to act
    # where the walk grid said free).
    d = Footprint("mesh", "slab", arena.mesh_walls.polygon(0)).distance(pos)
    assert d.min() >= arena.tuning.player_radius - 1e-9


@pytest.mark.parametrize("form", ["reference", "compiled"])
def test_player_slides_along_the_slab_face(arena, form):
    # Pressed east against the slab's north-west face (inside the bounds rectangle),
    # the disc slides along the face at speed / sqrt(2), one radius off it.
    T = arena.tuning
    r = T.player_radius
    p0 = CENTRE - (HALF_THICK + r) * ACROSS
    lo, hi = arena.level.meshes[0].bounds
    assert (p0 > lo[[0, 2]] + r).all() and (p0 < hi[[0, 2]] - r).all()
    w = dataclasses.replace(new_world(arena), player_pos=p0.copy())
    east = Inputs(move_x=1.0)
    n = 24
    for _ in range(n):
        w = step_reference(w, east) if form == "reference" else step(w, east,
                                                                     form="compiled")
    assert w.status == "playing"
    dt = 1.0 / 60.0
    expect = p0 + n * (0.5 * T.walk_speed * dt) * np.array([1.0, -1.0])
    np.testing.assert_allclose(w.player_pos, expect, atol=1e-9)
    assert float((w.player_pos - CENTRE) @ ACROSS) == pytest.approx(-(HALF_THICK + r), abs=1e-12)
    np.testing.assert_allclose(w.player_vel, [0.5 * T.walk_speed, -0.5 * T.walk_speed],
                               atol=1e-9)


def test_both_step_forms_give_the_same_bits_against_the_slab(arena):
    # Random starts around the slab (some inside it, as if spawned there) and random
    # moves; the reference and the compiled step agree bit for bit every tick.
    rng = np.random.default_rng(5)
    starts = CENTRE + rng.uniform(-3.2, 3.2, (12, 2))
    for i, p in enumerate(starts):
        a = b = dataclasses.replace(new_world(arena, seed=i), player_pos=p)
        for t in range(10):
            inp = Inputs(*rng.uniform(-1, 1, 2), sprint=bool(t % 3 == 0))
            a, b = step_reference(a, inp), step(b, inp, form="compiled")
            assert a.player_pos.tobytes() == b.player_pos.tobytes(), (i, t)
            assert a.player_vel.tobytes() == b.player_vel.tobytes(), (i, t)


def test_a_centre_inside_the_slab_leaves_by_its_nearest_face(arena):
    r = arena.tuning.player_radius
    p = CENTRE + 1.0 * ALONG + 0.05 * ACROSS            # 0.1 m inside the south-east face
    out = push_out(p, r, arena.rect_min, arena.rect_max, meshes=arena.mesh_walls)
    np.testing.assert_allclose(out, p + (0.1 + r) * ACROSS, atol=1e-12)


def test_polygon_push_is_the_same_in_both_forms():
    rng = np.random.default_rng(11)
    polys = [band_outline(np.column_stack([q[:, 0], rng.uniform(0, 1, 9), q[:, 1]]),
                          [[0, k, k + 1] for k in range(1, 8)], 0.0, 1.8)
             for q in rng.uniform(0, 4, (5, 9, 2))]
    polys.append(_slab_corners())
    walls = MeshWalls.of(polys)
    pts = rng.uniform(-1, 8, (3000, 2))
    pts[:40] = np.repeat(walls.vertices[:, :1, :], 8, axis=1).reshape(-1, 2)[:40]  # on corners
    seen = set()
    for p in pts:
        d, q = deepest_mesh(p, 0.3, walls)
        dc, q0, q1 = deepest_compiled(p[0], p[1], 0.3, walls.as_tuple())
        assert np.float64(d).tobytes() == np.float64(dc).tobytes()
        assert q.tobytes() == np.array([q0, q1]).tobytes()
        seen.add("inside" if d == np.inf else "touch" if d > 0 else "far")
    assert seen == {"inside", "touch", "far"}


def test_map_draws_the_polygons_collision_uses(level, arena, tmp_path):
    from umbra.game.view.levelmap import mesh_outlines, render_map, world_to_px

    ((mesh, poly, blocks),) = mesh_outlines(level)
    assert blocks
    np.testing.assert_array_equal(poly, arena.mesh_walls.polygon(0))
    import pygame

    scale = 40.0
    img = pygame.surfarray.array3d(render_map(level, scale=scale))   # (w, h, 3)

    def at(xz):
        x, y = world_to_px(level, scale, xz)
        return tuple(int(c) for c in img[int(x), int(y)])

    slab = tuple(int(round(c * 255)) for c in mesh.color)
    assert at(CENTRE + 1.5 * ALONG) == slab                   # on the slab, off its label
    assert at(CENTRE - 1.5 * ALONG) == slab
    lo, hi = mesh.bounds
    empty = np.array([lo[0] + 0.6, lo[2] + 0.6])                # inside the bounds, off the slab
    assert at(empty) != slab


def test_rl_occupancy_marks_the_slab_not_its_bounds(arena):
    from umbra.game.rl.observe import Observer

    obs = Observer(arena, patch=9, cell=0.25)
    h = obs.patch // 2
    X = obs.lo[0] + (np.arange(obs.occ.shape[1]) - h + 0.5) * obs.cell
    Z = obs.lo[1] + (np.arange(obs.occ.shape[0]) - h + 0.5) * obs.cell
    cx, cz = np.meshgrid(X, Z)
    want = Footprint("mesh", "slab", arena.mesh_walls.polygon(0)).distance(
        np.stack([cx, cz], axis=-1)) == 0.0
    lo, hi = arena.level.meshes[0].bounds
    in_bounds = (cx > lo[0]) & (cx < hi[0]) & (cz > lo[2]) & (cz < hi[2]) & \
        (cz < DOOR[0][1])                                   # south of the wall
    assert want[in_bounds].sum() > 20
    np.testing.assert_array_equal(obs.occ[in_bounds] == 1.0, want[in_bounds])

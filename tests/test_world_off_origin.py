"""A level moved off the origin plays, observes, counts and draws as the same level.

Every shipped level's world starts at (0, 0), where a coordinate used without the
world's minimum subtracted (or added twice, or its x taken for its z) gives the right
answer; several realistic one-line bugs hid there (issue 19). Here one level is built
twice, at the origin and moved by (-37.5, 21.25) (binary fractions, so the move itself
rounds nothing), and everything downstream must agree up to the move: the world step on
both backends, the player stopping at each edge of the world, the Gymnasium observation,
the simulation's coverage and light grids, and the level map's pixels."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.game.level import load_level_text
from umbra.game.rl.observe import observer_of
from umbra.game.sim.batched import Coverage, LightField
from umbra.game.sim.episodes import load_arena
from umbra.game.world import batch as batch_mod
from umbra.game.world import update
from umbra.game.world.update import new_batch, step_batch

SHIFT = np.array([-37.5, 21.25])


def level_text(dx: float, dz: float, extra: str = "") -> str:
    def p(x, z):
        return f"[{x + dx}, {z + dz}]"

    def p3(x, y, z):
        return f"[{x + dx}, {y}, {z + dz}]"

    return f"""
[level]
name = "moved"
ambient = 0.05
[world]
min = {p(0.0, 0.0)}
max = {p(16.0, 10.0)}
[player]
start = {p(2.0, 2.0)}
[exit]
min = {p(14.0, 8.0)}
max = {p(15.5, 9.5)}
[[box]]
name = "crate"
min = {p3(5.0, 0.0, 1.0)}
max = {p3(6.0, 1.5, 4.0)}
[[box]]
name = "lintel"
min = {p3(8.0, 2.2, 0.0)}
max = {p3(9.0, 2.6, 10.0)}
[[lamp]]
name = "lamp"
position = {p3(3.0, 3.0, 3.0)}
direction = [0.0, -1.0, 0.0]
outer_angle = 50.0
inner_angle = 30.0
range = 6.0
intensity = 6.0
[[guard]]
name = "g"
patrol = [{p(4.0, 7.0)}, {p(12.0, 7.0)}, {p(12.0, 2.0)}]
mode = "loop"
""" + extra


@pytest.fixture(scope="module")
def arenas(tmp_path_factory):
    d = tmp_path_factory.mktemp("moved")
    return (load_arena(load_level_text(level_text(0.0, 0.0), d / "a.toml")),
            load_arena(load_level_text(level_text(*SHIFT), d / "b.toml")))


# Walk east into the crate, north into the wall, west along it, south into the corner.
INPUTS = np.array([[1.0, 0.0, 0, 0]] * 90 + [[0.0, -1.0, 1, 0]] * 50 + [[-1.0, 0.0, 0, 1]] * 60
                  + [[0.6, 0.8, 1, 0]] * 120, float)


def _run(arena):
    b = new_batch(arena, [5, 9])
    track = []
    for row in INPUTS:
        b = step_batch(b, np.repeat(row[None], 2, axis=0))
        track.append((b.player_pos.copy(), b.guard_pos.copy(), b.guard_meter.copy(), b.status.copy()))
    return b, track


@pytest.mark.parametrize("backend", ["reference", "compiled"])
def test_a_moved_level_steps_as_the_same_level(arenas, backend, monkeypatch):
    monkeypatch.setattr(update, "STEP", backend)
    (_, at_origin), (_, moved) = _run(arenas[0]), _run(arenas[1])
    for (p0, g0, m0, s0), (p1, g1, m1, s1) in zip(at_origin, moved):
        np.testing.assert_allclose(p1 - SHIFT, p0, atol=1e-9)
        np.testing.assert_allclose(g1 - SHIFT, g0, atol=1e-9)
        np.testing.assert_allclose(m1, m0, atol=1e-9)
        np.testing.assert_array_equal(s1, s0)
    assert at_origin[-1][2].max() > 0.0          # the guard's meter moved: the test saw light


@pytest.mark.parametrize("backend", ["reference", "compiled"])
@pytest.mark.parametrize("move, axis, side", [((-1.0, 0.0), 0, 0), ((1.0, 0.0), 0, 1),
                                               ((0.0, -1.0), 1, 0), ((0.0, 1.0), 1, 1)])
def test_the_player_stops_one_radius_from_each_edge_of_a_moved_world(tmp_path, backend, monkeypatch,
                                                                      move, axis, side):
    monkeypatch.setattr(update, "STEP", backend)
    # A guard that never raises the alarm, so the walk always reaches the edge.
    arena = load_arena(load_level_text(level_text(*SHIFT, "[tuning]\nfill_rate = 0.001\n"),
                                       tmp_path / "c.toml"))
    lv = arena.level
    r = arena.tuning.player_radius
    b = new_batch(arena, [0])
    # From the middle of the open west strip (x 2, z 5 before the move), sprinting.
    b.player_pos[:] = np.array([2.0, 5.0]) + SHIFT
    row = np.array([[move[0], move[1], 1.0, 0.0]])
    for _ in range(60 * 8):
        b = step_batch(b, row)
    edge = (lv.world_min, lv.world_max)[side][axis]
    want = edge + r if side == 0 else edge - r
    assert b.status[0] == batch_mod.PLAYING
    assert b.player_pos[0, axis] == pytest.approx(want, abs=1e-9)
    other = 1 - axis
    assert b.player_pos[0, other] == pytest.approx((np.array([2.0, 5.0]) + SHIFT)[other], abs=1e-9)


@pytest.mark.parametrize("backend", ["reference", "compiled"])
def test_a_moved_level_observes_the_same_patch_and_guard_rows(arenas, backend, monkeypatch):
    monkeypatch.setattr(update, "STEP", backend)
    obs = []
    for arena in arenas:
        b = new_batch(arena, [3])
        for _ in range(30):
            b = step_batch(b, np.array([[1.0, 0.2, 0.0, 0.0]]))
        obs.append(observer_of(arena, 9, 1.0).observe(b))
    o0, o1 = obs
    np.testing.assert_allclose(o1["player"][:, :2] - SHIFT, o0["player"][:, :2], atol=1e-5)
    np.testing.assert_allclose(o1["guards"], o0["guards"], atol=1e-5)
    np.testing.assert_array_equal(o1["patch"][:, 0], o0["patch"][:, 0])
    np.testing.assert_allclose(o1["patch"][:, 1], o0["patch"][:, 1], rtol=1e-5, atol=1e-6)
    assert o0["patch"][:, 0].any() and o0["patch"][:, 1].max() > 0.1


def test_coverage_and_light_grids_of_a_moved_level_are_the_same(arenas):
    xz = np.array([[0.1, 0.1], [15.9, 9.9], [8.0, 5.0], [8.1, 5.2], [-3.0, 4.0], [20.0, 40.0]])
    covs = []
    for arena, off in zip(arenas, (np.zeros(2), SHIFT)):
        c = Coverage(arena.level, cell=0.5)
        c.add(xz + off)
        covs.append(c.counts)
    np.testing.assert_array_equal(covs[1], covs[0])
    c = covs[0]
    assert c.shape == (20, 32) and c.sum() == 6
    # Outside points clamp into the edge cells: (-3, 4) -> column 0, (20, 40) -> the corner.
    assert c[0, 0] == 1 and c[19, 31] == 2 and c[10, 16] == 2 and c[8, 0] == 1
    f0, f1 = (LightField(a, cell=0.5) for a in arenas)
    np.testing.assert_allclose(f1.points[:, [0, 2]] - SHIFT[None, :], f0.points[:, [0, 2]],
                               atol=1e-12)
    np.testing.assert_array_equal(f0.points[0], [0.25, LightField.HEIGHT, 0.25])
    assert f0.shape == (20, 32)


def test_the_map_of_a_moved_level_has_the_same_pixels(tmp_path):
    import pygame

    from umbra.game.view.levelmap import PANEL_W, map_size, render_map, world_to_px

    # The map's metre grid is drawn at whole metres (every fifth brighter), so the map's
    # move is a multiple of 5 m; the light overlay's samples then round alike but for
    # the last bit of alpha.
    move = np.array([-40.0, 20.0])
    levels = [load_level_text(level_text(*off), tmp_path / f"{k}.toml")
              for k, off in enumerate((np.zeros(2), move))]
    imgs = [pygame.surfarray.array3d(render_map(lv, 24.0)).astype(int) for lv in levels]
    assert imgs[0].shape[:2] == map_size(levels[0], 24.0)
    np.testing.assert_array_equal(world_to_px(levels[1], 24.0, move + [5.0, 1.0]),
                                  world_to_px(levels[0], 24.0, [5.0, 1.0]))
    w = imgs[0].shape[0] - PANEL_W
    d = np.abs(imgs[0][:w] - imgs[1][:w]).max(axis=2)
    # At most one level of alpha anywhere but a few pixels of the 'seen' outline, drawn
    # where the irradiance is within rounding of the threshold.
    assert (d > 1).sum() <= 8 and (d > 0).mean() < 0.01, (int((d > 1).sum()), float((d > 0).mean()))

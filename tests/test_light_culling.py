"""The culled light kernel (compiled.sight.light_culled) gives the unculled one's bits.

Culling skips the static lamps a floor cell does not list (compiled.tables.LampCells)
and the lamps of guards beyond their placing distance, which it leaves unplaced (NaN)
for compiled.sight.place_rest. Every output it writes is compared byte for byte with
compiled.sight.light from random states and from players on a fine grid around lamps
(the edges of the cones and ranges), on levels with many lamps, few, a mesh, and a
level with no lamps; and whole steps with every lamp out, where guards far from the
player notice lamps through the lamps place_rest places.
"""

from __future__ import annotations

import dataclasses
import functools
import sys
from pathlib import Path

import numpy as np
import pytest

from test_step_backends import assert_same, random_states

from umbra.game.level import load_level, load_level_text
from umbra.game.world.arena import Arena
from umbra.game.world.compiled import sight
from umbra.game.world.compiled import step as compiled
from umbra.game.world.compiled.tables import LampCells, kernels_of, sector_bounds
from umbra.game.world.state import DT
from umbra.game.world.update import new_batch, step_batch
from umbra.paths import resolve_level

ROOT = Path(__file__).resolve().parents[1]


@functools.lru_cache(maxsize=None)
def arena(name: str) -> Arena:
    if name == "switches30":
        sys.path.insert(0, str(ROOT / "bench"))
        from make_stress_level import generate

        return Arena.from_level(load_level_text(generate(switches=30),
                                                ROOT / "levels" / "switches30.toml"))
    return Arena.from_level(load_level(resolve_level(name)))


def both_lights(batch, rows):
    """The move stage of ``batch``, then both light kernels on its output: the outputs
    (sweep, yaw, apex, axis, points, e, pend) and the returned flag of each."""
    A = batch.arena
    K = kernels_of(A)
    B, G = batch.guard_heading.shape
    playing = np.ones(B, bool)
    moved = compiled.move(batch, rows, DT, playing)
    args = (playing, batch.time + DT, moved.guard_state, batch.guard_sweep, moved.guard_pos,
            moved.guard_heading, moved.player_pos, moved.player_stance, K.constants(DT),
            K.guards, K.lamps, K.cones, K.boxes, K.solids, K.body_lo, K.body_hi)
    L = K.n_lamps + G

    def outs():
        return (np.empty((B, G)), np.empty((B, G)), np.empty((B, G, 3)), np.empty((B, G, 3)),
                np.empty((B, 3, 3)), np.empty((B, L, 3)), np.zeros((B, L, 3), bool))
    full, cut = outs(), outs()
    f = sight.light(*args, *full)
    c = sight.light_culled(*args, K.culling, *cut)
    return moved, full, f, cut, c


def assert_culled_is_unculled(batch, rows, where):
    """Both kernels' outputs equal (apex and axis where placed, and after place_rest
    everywhere); returns the fraction of guards' lamps left unplaced."""
    moved, full, f, cut, c = both_lights(batch, rows)
    assert f == c, where
    names = ("sweep", "yaw", "apex", "axis", "points", "e", "pend")
    for k in (0, 1, 4, 5, 6):
        assert full[k].tobytes() == cut[k].tobytes(), (where, names[k])
    unplaced = np.isnan(cut[2][..., 0])
    assert (np.isnan(cut[2]) == unplaced[..., None]).all() and \
        (np.isnan(cut[3]) == unplaced[..., None]).all(), where
    for k in (2, 3):
        assert full[k][~unplaced].tobytes() == cut[k][~unplaced].tobytes(), (where, names[k])
    # A guard the player could be sensed by (compiled.sight.look reads its lamp's cone)
    # has its lamp placed.
    K = kernels_of(batch.arena)
    floor_d = np.sqrt(((moved.guard_pos - moved.player_pos[:, None]) ** 2).sum(-1))
    assert not (unplaced & (floor_d <= K.constants(DT)["sense"][0])).any(), where
    sight.place_rest(np.ones(len(batch), bool), moved.guard_pos, moved.guard_heading, cut[1],
                     K.constants(DT), K.guards, K.solids, cut[2], cut[3])
    for k in (2, 3):
        assert full[k].tobytes() == cut[k].tobytes(), (where, names[k], "after place_rest")
    return float(unplaced.mean()) if unplaced.size else 0.0


def random_rows(B: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.concatenate([rng.uniform(-1.2, 1.2, (B, 2)), rng.random((B, 2)) < 0.4], axis=1)


@pytest.mark.parametrize("name", ["switches30", "warehouse", "courtyard", "tutorial", "stress"])
def test_the_culled_lights_are_the_unculled_from_random_states(name):
    A = arena(name)
    B = 4000 // max(A.n_guards, 1)
    batch = random_states(A, B, seed=11)
    unplaced = assert_culled_is_unculled(batch, random_rows(B, 12), name)
    if name in ("switches30", "stress"):   # big levels: most guards are far from the player
        assert unplaced > 0.4


@pytest.mark.parametrize("name", ["switches30", "warehouse"])
def test_the_culled_lights_are_the_unculled_on_a_fine_grid_around_the_lamps(name):
    # Players every 4 cm over squares around two lamps (standing and sneaking): the
    # edges of the cones and of the floor reach fall between the grid points.
    A = arena(name)
    lamps = [l.light.position for l in A.level.lamps][:2]
    s = np.arange(-4.5, 4.5, 0.04)
    xs, zs = np.meshgrid(s, s)
    pts = np.concatenate([np.column_stack([q[0] + xs.ravel(), q[2] + zs.ravel()])
                          for q in lamps])
    lo = np.asarray(A.level.world_min) + 0.31
    hi = np.asarray(A.level.world_max) - 0.31
    pts = pts[((pts > lo) & (pts < hi)).all(axis=1)]
    batch = dataclasses.replace(new_batch(A, range(1)).take(np.zeros(len(pts), int)),
                                player_pos=pts.copy())
    rows = np.zeros((len(pts), 4))
    rows[1::2, 3] = 1.0                    # every other world sneaks
    assert_culled_is_unculled(batch, rows, name)
    # ... and the lamps do light some of those players, and leave others dark.
    moved, full, *_ = both_lights(batch, rows)
    lit = (full[5][:, :len(A.level.lamps)] > 0).any(axis=(1, 2))
    assert lit.any() and not lit.all()


BARE = """
[level]
name = "bare"
ambient = 0.1
[world]
min = [0.0, 0.0]
max = [10.0, 10.0]
[player]
start = [2.0, 2.0]
[exit]
min = [8.5, 8.5]
max = [9.5, 9.5]
[[box]]
name = "crate"
min = [4.0, 0.0, 4.0]
max = [5.0, 1.0, 5.0]
"""


def test_a_level_without_lamps_or_guards_lights_alike():
    A = Arena.from_level(load_level_text(BARE, ROOT / "levels" / "bare.toml"))
    assert not A.level.lamps and not A.n_guards
    batch = new_batch(A, range(8))
    assert_culled_is_unculled(batch, random_rows(8, 3), "bare")


def test_the_lamp_cells_list_few_lamps_and_only_where_their_cones_reach():
    A = arena("switches30")
    K = kernels_of(A)
    cells = K.lamp_cells
    # Lamps 6.4 m apart, cones 30 degrees from 2.9 m: a cell lists one or two.
    assert cells.count.max() <= 4 and cells.count.mean() < 1.5
    # A lamp pointing straight down: its lit region's floor bounds are its range times
    # sin(outer) around it, the bottom its range below.
    lo, hi = sector_bounds([[0.0, 3.0, 0.0]], [[0.0, -1.0, 0.0]], [np.radians(30.0)], [5.0])
    assert np.allclose(hi[0], [2.5, 3.0, 2.5], atol=2e-3)
    assert np.allclose(lo[0], [-2.5, -2.0, -2.5], atol=2e-3)
    # Pointing up, it lights nothing below its apex: no cell lists it.
    level = A.level
    up = dataclasses.replace(level.lamps[0].light, direction=(0.0, 1.0, 0.0))
    lc = LampCells(level, A.tuning, [up], np.array([0.0, 0.85, 1.6]))
    assert lc.count.sum() == 0


def test_guards_far_from_the_player_notice_dark_lamps_alike_in_both_forms():
    # Every switchable lamp out on the 30-switch level: calm guards notice them, most
    # of them beyond their placing distance from the player (their lamps unplaced by
    # the light stage, placed for the lamp rules), in both forms.
    A = arena("switches30")
    K = kernels_of(A)
    B = 3
    start = new_batch(A, range(B))
    on = start.lamps_on.copy()
    on[:, A.level.switch_lamps] = False
    a = b = dataclasses.replace(start, lamps_on=on)
    claimed_far = 0
    for t in range(4):
        a = step_batch(a, np.zeros((B, 5)), form="reference")
        b = step_batch(b, np.zeros((B, 5)))
        assert_same(a, b, f"step {t}")
        d2 = ((b.guard_pos - b.player_pos[:, None]) ** 2).sum(-1)
        claimed_far += int(((b.guard_lamp >= 0) & (d2 > K.culling[1][None])).sum())
    assert claimed_far > 0


def test_the_lamps_step_batch_lights_returns_are_all_placed_and_the_unculled_ones(monkeypatch):
    """The observation reuses the guards' lamps the step placed: with the culled light,
    ``step_batch_lights`` still returns every stepped world's lamps placed, the bits the
    unculled light stage places (``step_batch`` itself may leave far ones NaN)."""
    A = arena("stress")
    batch = random_states(A, 32, seed=5)
    rows = random_rows(32, 6)
    _, (stepped, apex, axis) = compiled.step_batch_lights(batch, rows)
    assert stepped.any() and np.isfinite(apex[stepped]).all() and np.isfinite(axis[stepped]).all()
    monkeypatch.setattr(kernels_of(A), "cull", False)
    _, (stepped0, apex0, axis0) = compiled.step_batch_lights(batch, rows)
    assert (stepped0 == stepped).all()
    assert apex0[stepped].tobytes() == apex[stepped].tobytes()
    assert axis0[stepped].tobytes() == axis[stepped].tobytes()

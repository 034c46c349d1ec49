"""The editor's coverage overlay agrees with the game: a player placed with the idle
policy on a cell the overlay calls safe is never perceived (so never caught) during
the cycle; on the cells it calls most watched the same player is seen and caught."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from umbra.game.level import load_level
from umbra.game.sim import run_episode
from umbra.game.view.editor.coverage import CoverageWorker, compute, guard_track, overlay_cell
from umbra.game.world import new_batch, step_batch
from umbra.game.world.state import STATUSES
from umbra.paths import level_dir


@pytest.fixture(scope="module")
def tutorial():
    return load_level(level_dir() / "tutorial.toml")


@pytest.fixture(scope="module")
def coverage(tutorial):
    return compute(tutorial)          # the editor's own settings: 0.5 m cells, every 6th step


def _idle_at(level, xz, seconds):
    moved = dataclasses.replace(level, player_start=np.array(xz, float))
    return run_episode(moved, "idle", seed=0, max_seconds=seconds)


def test_the_cycle_is_one_walk_of_the_guards_route(tutorial, coverage):
    g = tutorial.guards[0]
    walk = 2 * np.linalg.norm(g.patrol[1] - g.patrol[0]) / g.speed      # pingpong
    assert walk <= coverage.cycle <= walk + 1.5                          # plus turning on the spot
    assert coverage.samples == round(coverage.cycle * 60) // 6


def test_no_guard_ever_perceives_a_still_player_on_any_cell_called_safe(tutorial, coverage):
    # Every safe cell at once: one batched world per cell, the player moved there, stepped
    # by the game through the cycle with no input (the idle policy's).
    safe = coverage.centres()[coverage.share["walk"] == 0]
    assert len(safe) > 100
    b = new_batch(tutorial, range(len(safe)))
    b = dataclasses.replace(b, player_pos=np.array(safe, float))
    top = np.zeros(len(safe))
    for _ in range(round(coverage.cycle * 60)):
        b = step_batch(b, None)
        top = np.maximum(top, b.guard_meter.max(axis=1))
    assert np.all(top == 0.0), safe[top > 0]
    assert not np.any(b.status == STATUSES.index("caught"))   # (those in the exit escaped)


def test_cells_called_safe_are_where_the_idle_policy_is_never_caught(tutorial, coverage):
    from scipy.ndimage import binary_dilation

    walk = coverage.share["walk"]
    centres = coverage.centres()
    edge = (walk == 0) & binary_dilation(np.nan_to_num(walk) > 0, np.ones((3, 3)))
    inner = (walk == 0) & ~edge
    picks = list(centres[edge][::max(1, edge.sum() // 3)][:3]) + list(centres[inner][::50][:2])
    for xz in picks:
        res = _idle_at(tutorial, xz, coverage.cycle)
        assert res.status != "caught" and res.seen_steps == 0, (xz, res)


def test_the_most_watched_cells_are_where_the_idle_policy_is_seen_and_caught(tutorial, coverage):
    walk = np.nan_to_num(coverage.share["walk"], nan=-1.0)
    order = np.argsort(walk, axis=None)[::-1][:3]
    centres = coverage.centres().reshape(-1, 2)
    for k in order:
        assert walk.reshape(-1)[k] > 0.4
        res = _idle_at(tutorial, centres[k], 3 * coverage.cycle)
        assert res.seen_steps > 0 and res.status == "caught", (centres[k], res)


def test_glimpses_between_samples_next_to_seen_cells_are_counted(tutorial, coverage):
    exact = compute(tutorial, every=1)
    w, e = coverage.share["walk"], exact.share["walk"]
    assert np.array_equal(w == 0, e == 0)              # the same safe cells as every step
    assert np.nanmax(np.abs(w - e)) < 0.1


def test_each_stance_has_its_own_share_and_none_where_the_player_cannot_stand(coverage):
    w, s = coverage.share["walk"], coverage.share["sneak"]
    assert np.array_equal(np.isnan(w), np.isnan(s)) and np.isnan(w).any()
    assert np.nanmin(w) == 0.0 and np.nanmax(w) <= 1.0 and np.nanmax(s) <= 1.0


def test_cells_inside_boxes_have_no_share_and_the_walk_grid_matches(tutorial, coverage):
    assert np.isnan(coverage.at((3.75, 4.75)))          # inside crate-a
    assert not coverage.walk[9, 7] and coverage.walk[4, 2]
    assert coverage.grid_free.shape == (40, 64) and not coverage.grid_free[19, 15]


def test_a_level_without_guards_is_safe_everywhere(tutorial):
    empty = dataclasses.replace(tutorial, guards=())
    cov = compute(empty, cell=2.0, every=30)
    assert np.nanmax(cov.share["walk"]) == 0.0


def test_the_worker_returns_the_latest_submission(tutorial):
    w = CoverageWorker(cell=2.0, every=30)
    try:
        w.submit(1, tutorial)
        w.submit(2, dataclasses.replace(tutorial, guards=()))
        assert w.wait(60)
        rev, cov = w.result
        assert rev == 2 and np.nanmax(cov.share["walk"]) == 0.0 and w.error is None
    finally:
        w.close()


def test_the_guard_track_is_the_games_patrol(tutorial):
    times, pos, head, sweep = guard_track(tutorial, every=60)
    assert np.allclose(np.diff(times), 1.0)
    assert np.allclose(pos[:, 0, 1], 6.1) and np.all((pos[:, 0, 0] >= 9.2 - 1e-9) & (pos[:, 0, 0] <= 13.0 + 1e-9))
    assert np.all(sweep == 1.0)


def test_big_floors_get_coarser_overlay_cells(tutorial):
    assert overlay_cell(tutorial) == 0.5                              # 16 m x 10 m
    big = dataclasses.replace(tutorial, world_max=np.array([60.0, 40.0]))
    assert overlay_cell(big) == 1.25 and (60 / 1.25) * (40 / 1.25) <= 2000

"""Seeded twin rollouts: the same seed and inputs give bit-identical worlds."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.game.level import load_level
from umbra.game.world import new_world, rollout, step
from umbra.paths import resolve_level


def random_inputs(seed: int, n: int) -> np.ndarray:
    """Piecewise-constant random inputs (a held key changes every ~half second)."""
    rng = np.random.default_rng(seed)
    segs = rng.integers(15, 45, size=n)
    rows = []
    while len(rows) < n:
        move = rng.uniform(-1, 1, 2)
        sprint, sneak = rng.random() < 0.3, rng.random() < 0.3
        rows += [[move[0], move[1], sprint, sneak]] * int(segs[len(rows) % len(segs)])
    return np.array(rows[:n], float)


def fingerprint(w) -> tuple:
    arrays = (w.player_pos, w.player_vel, w.point_exposure, w.guard_pos, w.guard_heading,
              w.guard_progress, w.guard_state, w.guard_meter, w.guard_target, w.guard_timer,
              w.guard_pause, w.guard_yaw)
    return (w.frame, w.time, w.status, w.exposure, tuple(a.tobytes() for a in arrays),
            tuple(p.tobytes() for p in w.guard_paths), str(w.rng_state))


@pytest.mark.parametrize("seed", [0, 7])
def test_twin_rollouts_identical(seed):
    level = load_level(resolve_level("warehouse"))
    inputs = random_inputs(seed, 1500)
    a = rollout(new_world(level, seed=seed), inputs)
    # The twin gets a freshly loaded level (nothing shared but the file).
    b = rollout(new_world(load_level(resolve_level("warehouse")), seed=seed), inputs)
    assert len(a) == len(b)
    for wa, wb in zip(a, b):
        assert fingerprint(wa) == fingerprint(wb)


def test_step_is_pure():
    level = load_level(resolve_level("warehouse"))
    w = new_world(level, seed=1)
    before = fingerprint(w)
    w2 = step(w, [1.0, 0.5, 1.0, 0.0])
    assert fingerprint(w) == before
    assert fingerprint(step(w, [1.0, 0.5, 1.0, 0.0])) == fingerprint(w2)


def test_guard_search_uses_the_seed(tmp_path):
    # Two seeds diverge only through where searching guards wander; same seed never does.
    from test_game_support import box_toml, guard_toml, toml_level

    lv = toml_level(tmp_path, guard_toml([(3.0, 2.0), (3.0, 8.0)], speed=1.0)
                    + box_toml("wall", (5.0, 0, 0), (5.4, 2.5, 7.0)),
                    start=(7.0, 3.0), tuning="search_time = 20.0\n")
    inputs = [[0, 1, 1, 0]] * 5 + [[1, 0, 0, 1]] * 300 + [[0, 0, 0, 0]] * 900
    runs = {s: rollout(new_world(lv, seed=s), inputs)[-1] for s in (1, 2)}
    again = rollout(new_world(lv, seed=1), inputs)[-1]
    assert fingerprint(again) == fingerprint(runs[1])
    assert not np.array_equal(runs[1].guard_pos, runs[2].guard_pos)

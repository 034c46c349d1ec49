"""The batched world: B worlds in one step are bit-identical to B single-world steps,
and to the per-world reference step; the occlusion broad phase changes no answer."""

from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np
import pytest
from test_game_determinism import fingerprint, random_inputs

from umbra.engine.broadphase import BoxGrid
from umbra.engine.occlusion import Occluders, boxes_block
from umbra.game.agents import planner
from umbra.game.agents.scripted import POLICIES
from umbra.game.level import load_level
from umbra.game.sim.batched import run_batch
from umbra.game.sim.episodes import run_episode
from umbra.game.world import new_world, step
from umbra.game.world.arena import Arena
from umbra.game.world.batch import WorldBatch
from umbra.game.world.update import new_batch, reset_where, step_batch
from umbra.game.world.reference import new_world_reference, step_reference
from umbra.paths import resolve_level

LEVELS = ("tutorial", "warehouse", "courtyard", "stress")


@functools.lru_cache(maxsize=None)
def arena(name: str) -> Arena:
    return Arena.from_level(load_level(resolve_level(name)))


@pytest.mark.parametrize("name", LEVELS)
def test_batched_episodes_equal_single_episodes(name, monkeypatch):
    # Every scripted policy in one batch (two random walks), 600 ticks; each episode
    # must equal the same episode played alone (which is itself the B = 1 step). The
    # planner's search is capped so that planning stays cheap; what it plays back is
    # still the planner's own input sequence.
    monkeypatch.setattr(planner, "plan_escape",
                        functools.partial(planner.plan_escape, max_expansions=30))
    A = arena(name)
    policies = list(POLICIES) + ["random"]
    seeds = list(range(len(policies)))
    together = run_batch(A, policies, seeds, max_seconds=10.0, record_inputs=True)
    alone = [run_episode(A, p, s, max_seconds=10.0, record_inputs=True)
             for p, s in zip(policies, seeds)]
    assert together == alone
    for a, b in zip(together, alone):
        np.testing.assert_array_equal(a.inputs, b.inputs)
    # The batch really mixed worlds at different moments: some ended early.
    assert len({r.steps for r in together}) > 1


@pytest.mark.parametrize("name", LEVELS)
def test_batched_step_is_the_reference_step_bit_for_bit(name):
    # Random held inputs, three worlds together, against the reference step (Spotlight
    # objects, detection.point_exposure/perceive) with brute-force occlusion.
    A = arena(name)
    ref_arena = Arena(**{**A.__dict__, "occluders": Occluders(
        A.occluders.box_min, A.occluders.box_max,
        meshes=() if A.occluders.mesh is None else (A.occluders.mesh,), broadphase="none")})
    seeds = (0, 5, 9)
    ticks = 150 if name == "stress" else 240
    inputs = np.stack([random_inputs(s, ticks) for s in seeds], axis=1)   # (T, B, 4)
    batch = new_batch(A, seeds)
    refs = [new_world_reference(ref_arena, s) for s in seeds]
    for t in range(ticks):
        for i, w in enumerate(batch.worlds()):
            assert fingerprint(w) == fingerprint(refs[i]), (name, t, i)
        batch = step_batch(batch, inputs[t])
        refs = [step_reference(w, inputs[t, i]) for i, w in enumerate(refs)]


def test_single_world_step_is_the_batch_of_one():
    A = arena("warehouse")
    inputs = random_inputs(3, 200)
    w = new_world(A, seed=3)
    b = new_batch(A, [3])
    for row in inputs:
        w = step(w, row)
        b = step_batch(b, row[None])
        assert fingerprint(w) == fingerprint(b.world(0))
    # A world edited with dataclasses.replace (no batch behind it) steps the same.
    from dataclasses import replace

    w2 = replace(w, player_pos=w.player_pos.copy())
    assert fingerprint(step(w2, [0.5, 0, 0, 0])) == fingerprint(step(w, [0.5, 0, 0, 0]))


def test_finished_and_inactive_worlds_do_not_move():
    A = arena("warehouse")
    b = new_batch(A, [0, 1])
    b2 = step_batch(b, np.ones((2, 4)) * [1, 0, 0, 0], active=[True, False])
    assert b2.frame.tolist() == [1, 0]
    assert np.array_equal(b2.player_pos[1], b.player_pos[1])
    assert not np.array_equal(b2.player_pos[0], b.player_pos[0])


def test_reset_where_gives_fresh_worlds_of_the_new_seeds():
    A = arena("tutorial")
    b = new_batch(A, [0, 1, 2])
    for _ in range(30):
        b = step_batch(b, np.tile([1.0, 0.0, 0.0, 0.0], (3, 1)))
    r = reset_where(b, [False, True, False], [7])
    assert r.frame.tolist() == [30, 0, 30]
    assert fingerprint(r.world(1)) == fingerprint(new_world(A, seed=7))
    assert fingerprint(r.world(0)) == fingerprint(b.world(0))


def _fields_equal(x: WorldBatch, y: WorldBatch) -> None:
    for name, v in x.__dict__.items():
        w = getattr(y, name)
        if name == "rng_state":
            assert v == w
        elif name != "arena":
            assert v.dtype == w.dtype and v.shape == w.shape and v.tobytes() == w.tobytes(), name


@pytest.mark.parametrize("name", ["warehouse", "gallery"])
def test_reset_rows_equal_worlds_built_per_seed(name, monkeypatch):
    # Rows written from one fresh world per arena (start_rows) give the bits of fresh
    # worlds built per seed (the fallback), guards' paths (K > 1) and lamps included.
    from umbra.game.world import update

    A = arena(name)
    b = new_batch(A, list(range(6)))
    rng = np.random.default_rng(5)
    for _ in range(240):
        a = rng.uniform(-1, 1, (6, 2)) / np.sqrt(2)
        b = step_batch(b, np.column_stack([a, rng.random(6) < 0.3, np.zeros(6),
                                           rng.random(6) < 0.2]))
    G = b.path_len.shape[1]   # guards on their way somewhere: paths of up to 4 points
    b = replace(b, path_pts=rng.uniform(0, 5, (6, G, 4, 2)), path_len=rng.integers(1, 5, (6, G)))
    mask, seeds = np.array([True, False, True, False, False, True]), [11, 2**63 - 1, 0]
    fast = reset_where(b, mask, seeds)
    assert update.start_rows(A)
    monkeypatch.setattr(update, "start_rows", lambda arena: {})
    built = reset_where(b, mask, seeds)
    _fields_equal(fast, built)
    assert fast.seed.tolist() == [11, 1, 2**63 - 1, 3, 4, 0]
    assert fingerprint(fast.world(2)) == fingerprint(new_world(A, seed=2**63 - 1))
    with pytest.raises(ValueError, match="3 worlds to reset but 2 seeds"):
        reset_where(b, mask, [1, 2])


def test_reset_rows_written_in_place_equal_copies_and_leave_the_step_source_alone():
    """``made_from``: the arrays a step just made are written in place; the result is
    the same as with copies, and the batch stepped from is untouched."""
    A = arena("warehouse")
    before = new_batch(A, list(range(4)))
    rng = np.random.default_rng(1)
    for _ in range(60):
        before = step_batch(before, np.column_stack([rng.uniform(-1, 1, (4, 2)),
                                                     rng.random(4) < 0.5, np.zeros(4)]))
    kept = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in before.__dict__.items()}
    mask, seeds = np.array([False, True, False, True]), [9, 10]
    after = step_batch(before, np.zeros((4, 4)), active=~mask)
    copied = reset_where(after, mask, seeds)
    in_place = reset_where(after, mask, seeds, made_from=before)
    _fields_equal(copied, in_place)
    for name, v in kept.items():   # the source batch is as it was
        w = getattr(before, name)
        assert (np.array_equal(v, w) if isinstance(v, np.ndarray) else v == w or v is w), name
    assert in_place.frame.tolist()[1::2] == [0, 0]


def test_stack_concat_take_round_trip():
    A = arena("warehouse")
    ws = [new_world(A, seed=s) for s in (4, 5, 6)]
    b = WorldBatch.stack(ws)
    c = WorldBatch.concat([b.take([0]), b.take(slice(1, 3))])
    assert [fingerprint(w) for w in c.worlds()] == [fingerprint(w) for w in ws]


def test_bad_inputs_are_value_errors():
    b = new_batch(arena("tutorial"), [0, 1])
    with pytest.raises(ValueError, match=r"shape \(2, 5\) or \(2, 4\)"):
        step_batch(b, np.zeros((3, 4)))
    with pytest.raises(ValueError, match="finite"):
        step_batch(b, np.full((2, 4), np.nan))
    with pytest.raises(ValueError, match="seed"):
        new_batch(arena("tutorial"), [-1])


@pytest.mark.parametrize("form", ["compiled", "reference"])
@pytest.mark.parametrize("dt", [0.0, -0.0, -1 / 60, np.inf, np.nan])
def test_a_step_of_no_time_or_a_bad_one_is_refused(form, dt):
    """A step of dt 0 (either zero), negative or not finite is a one-line ValueError in
    both forms (a mutation run found `dt > 0` could become `dt >= 0` unnoticed)."""
    b = new_batch(arena("tutorial"), [0])
    with pytest.raises(ValueError, match=r"dt must be finite and > 0, got "):
        step_batch(b, None, dt, form=form)


# -- broad phase ----------------------------------------------------------------------
def _random_boxes(rng, n, extent=40.0):
    lo = rng.uniform(0, extent, (n, 3)) * [1, 0.1, 1]
    size = rng.uniform(0.1, 3.0, (n, 3))
    size[rng.random(n) < 0.05] *= 8          # a few long walls across many cells
    return lo, lo + size


@pytest.mark.parametrize("n_boxes", [5, 60, 400])
def test_grid_pairs_are_the_brute_force_pairs(n_boxes):
    rng = np.random.default_rng(n_boxes)
    bmin, bmax = _random_boxes(rng, n_boxes)
    grid = BoxGrid(bmin, bmax)
    a = rng.uniform(-2, 42, (500, 3)) * [1, 0.1, 1]
    b = a + rng.normal(0, 6, (500, 3)) * [1, 0.1, 1]
    b[:10] = a[:10]                          # degenerate segments
    b[10:20, 0] = a[10:20, 0]                # axis-parallel
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    si, bi = grid.pairs(lo, hi)
    want = np.all(lo[:, None] < bmax[None], 2) & np.all(hi[:, None] > bmin[None], 2)
    got = np.zeros_like(want)
    got[si, bi] = True
    assert np.array_equal(got, want)
    assert len(si) == want.sum()             # each pair once
    np.testing.assert_array_equal(grid.blocked(a, b), boxes_block(a, b, bmin, bmax))
    dense = Occluders(bmin, bmax, broadphase="none").segment_visible(a, b)
    assert np.array_equal(Occluders(bmin, bmax).segment_visible(a, b), dense)
    assert 0 < dense.sum() < len(a)          # the case is not trivial


def test_bad_broadphase_name():
    with pytest.raises(ValueError, match="broadphase"):
        Occluders(np.zeros((1, 3)), np.ones((1, 3)), broadphase="bvh")

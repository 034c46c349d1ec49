"""The single env's fused step (umbra.game.rl.fused) against the batched step it stands for:
the same states, observations, rewards and end flags, bit for bit, over random actions."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("gymnasium")
from test_game_support import SWITCH_LAMP, guard_toml, lockstep, toml_level  # noqa: E402

from umbra.game.rl import fused  # noqa: E402
from umbra.game.world.compiled import threads  # noqa: E402
from umbra.game.rl.env import UmbraEnv  # noqa: E402


@pytest.fixture
def counted(monkeypatch):
    """How many steps the fused path finished and how many it left to the batched step."""
    count = {"fused": 0, "batched": 0}
    step = fused.FusedStep.step

    def wrapped(self, b, rows):
        out = step(self, b, rows)
        count["batched" if out is None else "fused"] += 1
        return out

    monkeypatch.setattr(fused.FusedStep, "step", wrapped)
    return count


@pytest.fixture
def path_ends(monkeypatch):
    """How many times the fused step handled guards at the end of their path itself."""
    count = {"calls": 0}
    handle = fused.path_ends

    def wrapped(*args):
        count["calls"] += 1
        return handle(*args)

    monkeypatch.setattr(fused, "path_ends", wrapped)
    return count


def _envs(monkeypatch, level, mode="lean"):
    monkeypatch.setenv("UMBRA_GYM", "plain")
    plain = UmbraEnv(level=level)
    monkeypatch.setenv("UMBRA_GYM", mode)
    lean = UmbraEnv(level=level)
    assert plain._fused is None and lean._fused is not None
    return plain, lean


def _same_batches(a, b, t):
    for name, v in a.__dict__.items():
        w = b.__dict__[name]
        if name == "arena":
            assert v is w
        elif name == "rng_state":
            assert v == w, (name, t)
        else:
            assert v.dtype == w.dtype and v.shape == w.shape and np.array_equal(v, w), (name, t)


def _play(monkeypatch, level, steps, seed, near_switch=False, mode="lean"):
    plain, lean = _envs(monkeypatch, level, mode)
    rng = np.random.default_rng(seed)
    ep = 0
    plain.reset(seed=seed)
    lean.reset(seed=seed)
    for t in range(steps):
        move = rng.uniform(-1, 1, 2) * (0.2 if near_switch else 1.0)
        a = {"move": move.astype(np.float32), "stance": int(rng.integers(3)),
             "use": int(rng.random() < (0.3 if near_switch else 0.5))}
        p, q = plain.step(a), lean.step(a)
        assert p[1:4] == q[1:4], t
        assert p[0].keys() == q[0].keys()
        for k in p[0]:
            assert p[0][k].dtype == q[0][k].dtype and np.array_equal(p[0][k], q[0][k]), (k, t)
        _same_batches(plain.batch, lean.batch, t)
        if p[2] or p[3]:
            ep += 1
            po, _ = plain.reset(seed=seed + ep)
            qo, _ = lean.reset(seed=seed + ep)
            assert all(np.array_equal(po[k], qo[k]) for k in po)
            _same_batches(plain.batch, lean.batch, t)   # lean resets write a template's rows


def test_fused_step_equals_the_batched_step_on_warehouse(monkeypatch, counted, path_ends):
    _play(monkeypatch, "warehouse", 300, 0)
    # Most steps fused, guards' path ends among them (their draws and paths handled
    # between the kernels); new paths after random sprints may fall back.
    assert counted["fused"] > 200 and path_ends["calls"] > 0


def test_fused_step_leaving_at_path_ends_equals_the_batched_step(monkeypatch, counted,
                                                                 path_ends):
    """UMBRA_GYM=leave, the fused step before path ends were handled in it: those worlds
    fall back to the batched step, with the same bits."""
    _play(monkeypatch, "warehouse", 300, 0, mode="leave")
    assert counted["fused"] > 200 and counted["batched"] > 0 and path_ends["calls"] == 0


def test_fused_step_equals_the_batched_step_on_courtyard_with_meshes(monkeypatch, counted):
    _play(monkeypatch, "courtyard", 200, 1)
    assert counted["fused"] > 0


def test_fused_step_equals_the_batched_step_working_a_switch(monkeypatch, counted, tmp_path):
    """The player starts at the switch of a lamp that starts out and works it at random:
    steps with the lamp out are fused (its light left out), steps working the switch fall
    back, and so do steps with a lamp out that a guard may come to relight."""
    lamp = SWITCH_LAMP.replace("switch =", "on = false\nswitch =") + """
[[lamp]]
name = "lit"
position = [6.0, 2.9, 7.0]
direction = [0.0, -1.0, 0.0]
outer_angle = 40.0
range = 6.0
intensity = 8.0
switch = [4.6, 5.6]
"""
    level = toml_level(tmp_path, lamp + guard_toml([(8.0, 3.0), (12.0, 3.0)], speed=1.0),
                       start=(4.3, 5.3))
    dark = []
    step = fused.FusedStep.step

    def watch(self, b, rows):
        out = step(self, b, rows)
        if out is not None and not b.lamps_on.all():
            dark.append(b.frame[0])
        return out

    monkeypatch.setattr(fused.FusedStep, "step", watch)
    _play(monkeypatch, str(level.path), 300, 2, near_switch=True)
    assert counted["fused"] > 100 and counted["batched"] > 0 and dark


@pytest.mark.parametrize("level", ["warehouse", "courtyard"])
def test_lean_vector_env_equals_the_plain_one(monkeypatch, level):
    """The vector env's lean path (the guards' lamps the step placed reused by the
    observation, autoreset rows written in place) against UMBRA_GYM=plain: the same
    observations, rewards, end flags and worlds through episode ends and autoresets."""
    from umbra.game.rl.vector import UmbraVectorEnv

    monkeypatch.setenv("UMBRA_GYM", "plain")
    plain = UmbraVectorEnv(12, level=level, max_seconds=1.0)
    monkeypatch.setenv("UMBRA_GYM", "lean")
    lean = UmbraVectorEnv(12, level=level, max_seconds=1.0)
    for env in (plain, lean):
        env.reset(seed=5)
    ends = lockstep(plain, lean, 12, 150, np.random.default_rng(3),
                    each=lambda t, p, q: _same_batches(plain.batch, lean.batch, t))
    assert ends >= 12   # every world ended at least once (1 s episodes)


def test_arrays_still_held_are_never_written_again(monkeypatch):
    """The fused step writes a set of output arrays again only once nothing holds them:
    observations and batches kept by the caller stay as they were returned."""
    _, lean = _envs(monkeypatch, "warehouse")
    lean.reset(seed=0)
    rng = np.random.default_rng(4)
    kept = []
    for t in range(40):
        a = {"move": rng.uniform(-1, 1, 2).astype(np.float32), "stance": 0, "use": 0}
        obs, *_ = lean.step(a)
        kept.append(({k: v.copy() for k, v in obs.items()}, obs, lean.batch,
                     lean.batch.player_pos.copy()))
    for copy, obs, batch, pos in kept:
        assert all(np.array_equal(copy[k], obs[k]) for k in obs)
        assert np.array_equal(batch.player_pos, pos)
    assert len({id(o["patch"].base) for _, o, _, _ in kept}) == len(kept)


@pytest.mark.parametrize("n_threads,mode", [(1, "lean"), (3, "lean"), (1, "leave")])
def test_fused_vector_env_equals_the_batched_one(monkeypatch, path_ends, n_threads, mode):
    """The vector env's fused step (lean: every world through the compiled stages, the
    guards' path ends handled between its kernels, the worlds that need Python later
    stepped again by the batched step, autoresets written in) against
    UMBRA_GYM=batched (the batched step of every world): the same observations,
    rewards, end flags and worlds, with path ends handled, worlds left to the batched
    step and reset; in one thread, or with the batch cut into three runs stepped by
    three threads; and the step that leaves worlds at their path ends (leave)."""
    from umbra.game.rl.vector import UmbraVectorEnv

    monkeypatch.setenv("UMBRA_THREADS", str(n_threads))
    monkeypatch.setattr(threads, "MIN_PART", 16)
    in_parts = []
    run_parts = fused.run_parts

    def count_parts(kernel, calls):
        in_parts.append(len(calls))
        return run_parts(kernel, calls)

    monkeypatch.setattr(fused, "run_parts", count_parts)
    left = []
    step = fused.FusedStep.step_some

    def watch(self, b, rows, playing):
        out = step(self, b, rows, playing)
        left.append(-1 if out is None else len(out[5]))
        return out

    monkeypatch.setattr(fused.FusedStep, "step_some", watch)
    monkeypatch.setenv("UMBRA_GYM", "batched")
    slow = UmbraVectorEnv(48, level="warehouse", max_seconds=1.5)
    monkeypatch.setenv("UMBRA_GYM", mode)
    lean = UmbraVectorEnv(48, level="warehouse", max_seconds=1.5)
    assert slow._fused is None and lean._fused is not None
    for env in (slow, lean):
        env.reset(seed=11)
    ends = lockstep(slow, lean, 48, 200, np.random.default_rng(6),
                    each=lambda t, p, q: _same_batches(slow.batch, lean.batch, t))
    assert ends >= 48 and len(left) == 200
    if mode == "lean":   # warehouse has no mesh: path ends were the worlds' reason to leave
        assert path_ends["calls"] >= 10
    else:
        assert sum(n > 0 for n in left) >= 10 and path_ends["calls"] == 0
    # threads: advance, walk_ and after_walk of every fused step in three runs of 16
    assert in_parts == ([] if n_threads == 1 else [3] * (3 * sum(n >= 0 for n in left)))


def test_sampled_rows_equal_checked_rows_and_leave_bad_values_to_it():
    """The vector env's compiled action rows: the same numbers as checked_rows for a
    sample's types; a bad value or another type gives None (checked_rows reports it)."""
    from umbra.game.rl.observe import checked_rows
    from umbra.game.rl.vector import sampled_rows

    rng = np.random.default_rng(9)
    for ft, it in ((np.float32, np.int64), (np.float64, np.int32)):
        a = {"move": rng.uniform(-1.5, 1.5, (16, 2)).astype(ft),
             "stance": rng.integers(0, 3, 16).astype(it), "use": rng.integers(0, 2, 16).astype(it)}
        got, want = sampled_rows(a, 16), checked_rows(a, 16)
        assert got is not None and got.dtype == want.dtype and np.array_equal(got, want)
    bad = [("move", (3, 1), np.nan), ("stance", 5, 3), ("use", 2, 2), ("stance", 0, -1)]
    for key, where, value in bad:
        b = {k: v.copy() for k, v in a.items()}
        b[key][where] = value
        assert sampled_rows(b, 16) is None
        with pytest.raises(ValueError, match=f"'{key}'"):
            checked_rows(b, 16)
    assert sampled_rows({**a, "stance": a["stance"].astype(float)}, 16) is None
    assert sampled_rows({"move": a["move"], "stance": a["stance"]}, 16) is None


def _searching(env) -> None:
    """Every world's first guard of ``env`` (reset) starts a search where it stands: at
    its first path end it draws a spot to wander to (then a pause, another spot...)."""
    from umbra.game.world.batch import WorldBatch
    from umbra.game.world.guards import SUSPICIOUS

    f = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in env.batch.__dict__.items()}
    f["guard_state"][:, 0] = SUSPICIOUS
    f["guard_target"][:, 0] = f["guard_pos"][:, 0]
    f["guard_pause"][:, 0] = f["guard_timer"][:, 0] = 0.0
    f["path_len"][:, 0] = 0
    env.batch = WorldBatch.of(**f)


def test_worlds_left_after_their_path_ends_are_stepped_again_from_the_start(monkeypatch):
    """A world whose guards' path ends the fused step handled (drawing from its
    generator, new paths) and that then leaves it (a mesh, a new path) is stepped again
    by the batched step from the batch before, while the others keep what was handled:
    every other world with a path end is sent back here, with guards searching (random
    draws), against UMBRA_GYM=batched."""
    from umbra.game.rl.vector import UmbraVectorEnv
    from umbra.game.world.state import DRAWS

    handled, draws = [], [0]
    handle = fused.FusedStep._path_ends

    def record(self, b, before, gpos, pause):
        handled.append(np.flatnonzero(self._work(len(b))[1][0].any(axis=1)))
        start = DRAWS[0]
        out = handle(self, b, before, gpos, pause)
        draws[0] += DRAWS[0] - start
        return out

    step = fused.FusedStep.step_some
    sent = []

    def send_back(self, b, rows, playing):
        handled.clear()
        out = step(self, b, rows, playing)
        if out is None or not handled:
            return out
        sent.append(len(handled[0]))
        return out[:5] + (np.union1d(out[5], handled[0][::2]),)

    monkeypatch.setattr(fused.FusedStep, "_path_ends", record)
    monkeypatch.setattr(fused.FusedStep, "step_some", send_back)
    monkeypatch.setenv("UMBRA_GYM", "batched")
    slow = UmbraVectorEnv(32, level="warehouse", max_seconds=20.0)
    monkeypatch.setenv("UMBRA_GYM", "lean")
    lean = UmbraVectorEnv(32, level="warehouse", max_seconds=20.0)
    for env in (slow, lean):
        env.reset(seed=3)
        _searching(env)
    lockstep(slow, lean, 32, 150, np.random.default_rng(8),
             each=lambda t, p, q: _same_batches(slow.batch, lean.batch, t))
    assert len(sent) >= 5 and max(sent) >= 2 and draws[0] >= 20

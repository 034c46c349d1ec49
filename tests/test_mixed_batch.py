"""A batch of worlds on different generated levels steps as each world alone, bit for bit."""

import numpy as np
import pytest

from test_game_support import lockstep
from umbra.game.rl.levels import generated_arena
from umbra.game.world.batch import PLAYING, WorldBatch
from umbra.game.world.compiled import step as compiled
from umbra.game.world.compiled import threads
from umbra.game.world.compiled.stack import LevelStack, Mix
from umbra.game.world.state import DT
from umbra.game.world.update import new_batch, new_mixed_batch, reset_mixed, step_batch

LEVEL_SEEDS = (1, 2, 3, 4)


@pytest.fixture(scope="module")
def arenas():
    return [generated_arena("easy", s) for s in LEVEL_SEEDS]


@pytest.fixture(scope="module")
def stack(arenas):
    st = LevelStack(arenas[0], len(arenas) + 1)
    for k, a in enumerate(arenas):
        st.put(k, a)
    return st


@pytest.fixture(params=[1, 3], ids=["one thread", "three threads"])
def in_threads(request, monkeypatch, stack):
    """The mixed drivers in one call, or cut at run boundaries into up to three parts
    run in threads at the same time (``MIN_PART`` 1 so that these small batches are
    cut); yields the list of the part counts of the threaded calls made."""
    monkeypatch.setattr(stack, "threads", request.param)
    monkeypatch.setattr(threads, "MIN_PART", 1)
    made, run = [], threads.run_parts

    def counted(kernel, calls):
        if len(calls) > 1:
            made.append(len(calls))
        return run(kernel, calls)

    monkeypatch.setattr(threads, "run_parts", counted)
    yield made
    assert (made == []) == (request.param == 1)


def differing(mixed: WorldBatch, alone: list) -> list:
    """(world, field) pairs where world i of ``mixed`` differs from ``alone[i]`` (B = 1)."""
    bad = []
    for i, a in enumerate(alone):
        for name, v in a.__dict__.items():
            if name == "arena":
                continue
            w = getattr(mixed, name)
            if name == "rng_state":
                same = w[i] == v[0]
            elif name == "path_pts":   # padded to each batch's own width: the used points
                n = a.path_len[0]
                same = all(np.array_equal(w[i, g, :n[g]], v[0, g, :n[g]]) for g in range(len(n)))
            else:
                same = w[i].dtype == v[0].dtype and w[i].tobytes() == v[0].tobytes()
            if not same:
                bad.append((i, name))
    return bad


def actions(rng, B):
    a = rng.uniform(-1.0, 1.0, (B, 5))
    a[:, 2:] = rng.random((B, 3)) < np.array([0.3, 0.2, 0.0])
    return a


def test_fresh_mixed_batch_equals_each_world_made_alone(arenas, stack):
    slots, seeds = [0, 0, 1, 2, 3, 1], [5, 6, 7, 8, 9, 10]
    mixed = new_mixed_batch(stack, slots, seeds)
    assert isinstance(mixed.arena, Mix)
    assert differing(mixed, [new_batch(arenas[s], [d]) for s, d in zip(slots, seeds)]) == []
    assert mixed.world(2).arena is arenas[1]


def test_mixed_batch_steps_and_resets_as_each_world_alone(arenas, stack, in_threads):
    """Random actions over 800 steps with finished worlds reset onto other levels: every
    world equals the same world stepped alone on its level after every step, and the
    run had guards searching (the path events); a world is reset when it ends and after
    300 steps, as a time limit would."""
    rng = np.random.default_rng(1)
    slots, seeds = [0, 1, 1, 2, 3, 3, 0, 2], list(range(20, 28))
    mixed = new_mixed_batch(stack, slots, seeds)
    alone = [new_batch(arenas[s], [d]) for s, d in zip(slots, seeds)]
    searched = resets = 0
    for t in range(800):
        act = actions(rng, len(alone))
        mixed = step_batch(mixed, act)
        alone = [step_batch(a, act[i:i + 1]) for i, a in enumerate(alone)]
        assert differing(mixed, alone) == [], f"step {t}"
        searched += int((mixed.guard_state != 0).sum())
        over = (mixed.status != PLAYING) | ((t + 37 * np.arange(len(alone))) % 300 == 299)
        done = np.flatnonzero(over)
        if len(done):
            resets += len(done)
            new_slots = rng.integers(0, len(arenas), len(done))
            new_seeds = [int(v) for v in rng.integers(0, 1000, len(done))]
            mixed = reset_mixed(mixed, over, new_slots, new_seeds)
            for i, s, d in zip(done, new_slots, new_seeds):
                alone[i] = new_batch(arenas[s], [d])
            assert differing(mixed, alone) == []
    assert searched > 0 and resets > 0


def test_each_stage_of_a_mixed_batch_equals_the_world_alone(arenas, stack):
    rng = np.random.default_rng(5)
    slots = [3, 0, 2, 1]
    mixed = new_mixed_batch(stack, slots, [1, 2, 3, 4])
    alone = [new_batch(arenas[s], [d]) for s, d in zip(slots, [1, 2, 3, 4])]
    for _ in range(30):
        act = actions(rng, 4)
        mixed = step_batch(mixed, act)
        alone = [step_batch(a, act[i:i + 1]) for i, a in enumerate(alone)]
    act = actions(rng, 4)
    playing, time = np.ones(4, bool), mixed.time + DT
    mv = compiled.move(mixed, act, DT, playing)
    lt = compiled.lights(mixed, mv, time, DT, playing)
    sn = compiled.perceive(mixed, mv, lt, DT, playing)
    for i, a in enumerate(alone):
        one = np.ones(1, bool)
        m1 = compiled.move(a, act[i:i + 1], DT, one)
        l1 = compiled.lights(a, m1, a.time + DT, DT, one)
        s1 = compiled.perceive(a, m1, l1, DT, one)
        for got, want in ((mv, m1), (lt, l1), (sn, s1)):
            for name, v in want.__dict__.items():
                if isinstance(v, np.ndarray):
                    assert getattr(got, name)[i].tobytes() == v[0].tobytes(), name


def test_a_level_stack_rejects_a_level_with_other_counts(arenas):
    other = generated_arena("normal", 1)
    st = LevelStack(arenas[0], 2)
    with pytest.raises(ValueError, match="guards"):
        st.put(1, other)


def test_a_mixed_batch_is_not_concatenated(stack):
    mixed = new_mixed_batch(stack, [0, 1], [1, 2])
    with pytest.raises(ValueError, match="mixed"):
        WorldBatch.concat([mixed, mixed])
    part = mixed.take(np.array([1]))
    assert part.arena.lv.tolist() == [1]


def test_mixed_observations_and_rewards_equal_each_worlds_own_observer(arenas, stack,
                                                                      in_threads):
    from umbra.game.rl.observe import MixedObserver, Reward, observer_of
    from umbra.game.world.compiled.step import step_batch_lights

    slots, seeds = [0, 2, 2, 1, 3], [1, 2, 3, 4, 5]
    mixed = new_mixed_batch(stack, slots, seeds)
    alone = [new_batch(arenas[s], [d]) for s, d in zip(slots, seeds)]
    mo = MixedObserver(stack)
    got = mo.observe(mixed)
    for i, a in enumerate(alone):
        want = observer_of(arenas[slots[i]]).observe(a)
        assert all(got[k][i].tobytes() == want[k][0].tobytes() for k in want)
    rng = np.random.default_rng(0)
    for t in range(40):
        act = actions(rng, len(alone))
        after, lamps = step_batch_lights(mixed, act)
        res = mo.step(mixed, after, Reward(), DT, np.ones(len(alone), bool), 30, lamps)
        for i, a in enumerate(alone):
            a2, lamps1 = step_batch_lights(a, act[i:i + 1])
            want = observer_of(arenas[slots[i]]).step(a, a2, Reward(), DT, np.ones(1, bool),
                                                      30, lamps1)
            for k in want[0]:
                assert res[0][k][i].tobytes() == want[0][k][0].tobytes(), (t, k)
            assert [res[j][i] for j in (1, 2, 3)] == [want[j][0] for j in (1, 2, 3)]
            alone[i] = a2
        mixed = after
    assert res[3].all()   # truncated at 30 frames: the end rules ran per world


def test_a_level_stack_counts_its_writes_and_the_mixed_observer_follows_them(arenas):
    from umbra.game.rl.observe import MixedObserver, observer_of

    st = LevelStack(arenas[0], 3)
    mo = MixedObserver(st)
    assert st.versions.tolist() == [0, 0, 0]
    mixed = new_mixed_batch(st, [0, 1], [1, 2])
    mo.observe(mixed)
    st.put(1, arenas[2])   # slot 1 gets another level: the observer rebuilds it
    st.put(2, arenas[3])
    st.put(2, arenas[1])
    assert st.versions.tolist() == [0, 1, 2]
    mixed = new_mixed_batch(st, [1, 2, 0], [3, 4, 5])
    got = mo.observe(mixed)
    for i, (a, seed) in enumerate(((arenas[2], 3), (arenas[1], 4), (arenas[0], 5))):
        want = observer_of(a).observe(new_batch(a, [seed]))
        assert all(got[k][i].tobytes() == want[k][0].tobytes() for k in want)


def test_level_slots_reuse_kept_levels_and_evict_the_least_recently_used_free_one(arenas):
    from umbra.game.rl.procgen import LevelSlots

    built = []

    def arena_of(seed):
        built.append(seed)
        return arenas[seed % len(arenas)]

    slots = LevelSlots(LevelStack(arenas[0], 2), arena_of)
    a, b = slots.acquire(10), slots.acquire(11)
    assert (a, b) == (0, 1) and slots.acquire(10) == a and built == [10, 11]
    slots.release([a, a])                 # level 10 has no world left; 11 has one
    assert slots.acquire(12) == a         # 10 evicted, not 11 (in use)
    assert slots.stack.arenas[a] is arenas[12 % len(arenas)]
    with pytest.raises(RuntimeError):
        slots.acquire(13)                 # both slots played
    slots.release([b])
    assert slots.acquire(11) == b and built == [10, 11, 12]   # kept: not built again


def test_a_mixed_batch_refuses_the_reference_form(stack):
    mixed = new_mixed_batch(stack, [0, 1], [1, 2])
    with pytest.raises(ValueError, match="compiled form only"):
        step_batch(mixed, None, form="reference")


@pytest.mark.parametrize("n_threads", [1, 2])
def test_procgen_vector_env_with_a_new_level_every_reset_equals_single_envs(monkeypatch,
                                                                            n_threads):
    """Also with the mixed drivers in two threads (``MIN_PART`` 1: three worlds cut)."""
    gym = pytest.importorskip("gymnasium")
    import umbra.game.rl  # noqa: F401  (registers the environments)

    monkeypatch.setenv("UMBRA_THREADS", str(n_threads))
    monkeypatch.setattr(threads, "MIN_PART", 1)
    N, kw = 3, dict(difficulty="easy", num_levels=0, max_seconds=0.4)
    vec = gym.make_vec("Umbra-Procgen-v0", num_envs=N, vectorization_mode="vector_entry_point",
                       **kw)
    ref = gym.make_vec("Umbra-Procgen-v0", num_envs=N, vectorization_mode="sync", **kw)
    assert vec.unwrapped.levels.stack.threads == n_threads
    va, ia = vec.reset(seed=11)
    vb, ib = ref.reset(seed=11)
    levels = set(ia["level_seed"].tolist())

    def same_levels(t, a, b):
        np.testing.assert_array_equal(a[4]["level_seed"], b[4]["level_seed"])
        levels.update(a[4]["level_seed"].tolist())

    lockstep(vec, ref, N, 60, np.random.default_rng(2), use=False, each=same_levels)
    assert len(levels) >= 2 * N   # episodes of 24 steps: every world played new levels

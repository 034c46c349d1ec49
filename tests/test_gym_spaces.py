"""The environments' action spaces: FlatDict's one-call sample() against gymnasium's Dict."""

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium import spaces  # noqa: E402

import umbra.game.rl  # noqa: E402,F401
from umbra.game.rl.spaces import FlatDict, batched  # noqa: E402


def _space():
    f32 = np.float32
    return FlatDict({"move": spaces.Box(-1.0, 1.0, (2,), f32), "stance": spaces.Discrete(3),
                     "use": spaces.Discrete(2), "wide": spaces.Box(np.array([0, -5], f32),
                                                                    np.array([2, 5], f32))})


def _draws(space, n):
    out = [space.sample() for _ in range(n)]
    return {k: np.array([o[k] for o in out]) for k in out[0]}


def test_same_seed_gives_the_same_samples():
    a, b = _space(), _space()
    a.seed(7)
    b.seed(7)
    for _ in range(20):
        sa, sb = a.sample(), b.sample()
        assert all(np.array_equal(sa[k], sb[k]) for k in sa)
    a.seed(7)
    first = a.sample()
    b.seed(8)
    other = b.sample()
    assert not np.array_equal(first["move"], other["move"])


def test_samples_are_in_the_space_with_its_types():
    s = _space()
    s.seed(0)
    for _ in range(200):
        x = s.sample()
        assert s.contains(x)
        assert x["move"].dtype == np.float32 and x["move"].shape == (2,)
        assert isinstance(x["stance"], np.int64) and x["stance"] in (0, 1, 2)


def test_marginals_match_gymnasiums_distribution():
    """Means and the discrete values' frequencies within 5 sigma over 10k samples, for
    FlatDict and for gymnasium's own Dict of the same subspaces."""
    n = 10_000
    flat = _space()
    plain = spaces.Dict(dict(flat.spaces))
    for s in (flat, plain):
        s.seed(1)
        d = _draws(s, n)
        # Uniform on [lo, hi]: mean (lo + hi) / 2, sd (hi - lo) / sqrt(12).
        for k, lo, hi in (("move", [-1, -1], [1, 1]), ("wide", [0, -5], [2, 5])):
            lo, hi = np.array(lo, float), np.array(hi, float)
            sigma = (hi - lo) / np.sqrt(12) / np.sqrt(n)
            assert np.all(np.abs(d[k].mean(0) - (lo + hi) / 2) < 5 * sigma)
            assert np.all(d[k].min(0) >= lo) and np.all(d[k].max(0) <= hi)
        for k, m in (("stance", 3), ("use", 2)):
            freq = np.bincount(d[k], minlength=m) / n
            assert len(freq) == m
            sigma = np.sqrt((1 / m) * (1 - 1 / m) / n)
            assert np.all(np.abs(freq - 1 / m) < 5 * sigma), (k, freq)


def test_batched_space_samples_every_env_and_reproduces():
    b = batched(_space(), 5)
    assert isinstance(b, FlatDict)
    assert b["move"].shape == (5, 2) and isinstance(b["stance"], spaces.MultiDiscrete)
    b.seed(3)
    x = b.sample()
    b.seed(3)
    y = b.sample()
    assert b.contains(x) and all(np.array_equal(x[k], y[k]) for k in x)
    assert x["stance"].shape == (5,) and x["stance"].dtype == np.int64
    assert len({tuple(r) for r in x["move"].tolist()}) == 5


def test_unbounded_box_is_refused_by_name():
    with pytest.raises(ValueError, match="'free'"):
        FlatDict({"free": spaces.Box(-np.inf, np.inf, (2,), np.float32)})


def test_envs_spaces_are_flat_and_pass_check_env():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("Umbra-v0", level="tutorial")
    assert isinstance(env.action_space, FlatDict)
    check_env(env.unwrapped, skip_render_check=True)
    venv = gym.make_vec("Umbra-v0", num_envs=3, vectorization_mode="vector_entry_point",
                        level="tutorial")
    assert isinstance(venv.action_space, FlatDict)
    venv.reset(seed=0)
    venv.action_space.seed(0)
    for _ in range(5):
        a = venv.action_space.sample()
        assert venv.action_space.contains(a)
        venv.step(a)


def test_plain_mode_keeps_gymnasiums_dict(monkeypatch):
    monkeypatch.setenv("UMBRA_GYM", "plain")
    env = gym.make("Umbra-v0", level="tutorial")
    assert type(env.action_space) is spaces.Dict


def test_samples_drawn_in_blocks_equal_samples_drawn_one_at_a_time():
    """One environment's actions are drawn 64 to a generator call: the same values, types
    and order as one call each (block=1), and seed() drops the samples drawn ahead."""
    f32 = np.float32
    sub = {"move": spaces.Box(-1.0, 1.0, (2,), f32), "stance": spaces.Discrete(3),
           "use": spaces.Discrete(2), "wide": spaces.Box(np.array([0, -5], f32),
                                                          np.array([2, 5], f32))}
    a, b, c = FlatDict(sub), FlatDict(sub, block=1), FlatDict(sub, block=1)
    c._few = None   # one at a time through the arrays (a vector env's batched space's way)
    assert a.block == 64 and b.block == 1
    for s in (a, b, c):
        s.seed(5)
    for t in range(150):
        if t == 100:   # mid-block: all start again
            for s in (a, b, c):
                s.seed(9)
        x, y, z = a.sample(), b.sample(), c.sample()
        for k in x:
            for w in (y, z):
                assert np.array_equal(x[k], w[k]) and type(x[k]) is type(w[k])
                assert np.asarray(x[k]).dtype == np.asarray(w[k]).dtype
    assert np.shape(x["move"]) == (2,) and np.shape(x["stance"]) == ()

"""Padded per-slot tables (umbra.game.world.compiled.padded): each slot's table read back
by the compiled *_at functions has the level's own values, shapes and numba types."""

import numpy as np
import pytest
from numba import typeof

from umbra.game.rl.levels import generated_arena
from umbra.game.rl.observe import observer_of
from umbra.game.world.compiled import padded as pd
from umbra.game.world.compiled.tables import kernels_of

READERS = {"walls": pd.walls_at, "route": pd.route_at, "guards": pd.guards_at,
           "lamps": pd.lamps_at, "cones": pd.cones_at, "boxes": pd.grid_at,
           "solids": pd.grid_at, "culling": pd.culling_at}


def same(got, want) -> bool:
    if isinstance(want, tuple):
        return isinstance(got, tuple) and len(got) == len(want) and \
            all(same(g, w) for g, w in zip(got, want))
    if isinstance(want, np.ndarray):
        return got.shape == want.shape and got.dtype == want.dtype and \
            got.tobytes() == want.tobytes()
    return np.asarray(got).dtype.kind == np.asarray(want).dtype.kind and got == want


def writable(value):
    """``value`` with its arrays writable (numba types read-only arrays apart; the
    padded views are always writable)."""
    if isinstance(value, tuple):
        return tuple(writable(v) for v in value)
    if isinstance(value, np.ndarray) and not value.flags.writeable:
        return value.copy()
    return value


@pytest.fixture(scope="module")
def arenas():
    return [generated_arena("easy", s) for s in (1, 2, 3, 7)] + \
        [generated_arena("normal", 4)]   # a bigger level: the pools grow


@pytest.mark.parametrize("name", [*READERS, "statics"])
def test_each_slot_reads_back_its_levels_table_with_its_types(arenas, name):
    def table(a):
        return observer_of(a).static() if name == "statics" else getattr(kernels_of(a), name)

    read = pd.statics_at if name == "statics" else READERS[name]
    easy = arenas[:4]
    p = pd.Padded(table(easy[0]), 3)
    for k, a in enumerate(easy[1:]):
        p.put(k, table(a))
    for k, a in enumerate(easy[1:]):
        got, want = read(p.tables, k), writable(table(a))
        assert same(got, want)
        assert str(typeof(got)) == str(typeof(want))


def test_a_bigger_table_grows_the_pools_and_keeps_the_other_slots(arenas):
    small, big = kernels_of(arenas[0]).route, kernels_of(arenas[4]).route
    p = pd.Padded(small, 2)
    p.put(1, big)
    assert same(pd.route_at(p.tables, 0), small)
    assert same(pd.route_at(p.tables, 1), big)


def test_a_table_of_another_form_is_refused(arenas):
    p = pd.Padded(kernels_of(arenas[0]).lamps, 2)
    with pytest.raises(ValueError, match="table item"):
        p.put(0, kernels_of(arenas[0]).cones)
    with pytest.raises(IndexError):
        p.put(2, kernels_of(arenas[0]).lamps)


def test_shaped_is_reshape_as_a_view():
    from numba import njit

    @njit
    def views(pool, k, a, b, c):
        return pd.shaped(pool[k, :a * b * c], (a, b, c)), pd.shaped(pool[k, :a * b], (a, b))

    pool = np.arange(2 * 60, dtype=float).reshape(2, 60)
    for a, b, c in ((3, 4, 5), (0, 3, 2), (1, 1, 7)):
        three, two = views(pool, 1, a, b, c)
        assert three.shape == (a, b, c) and three.flags.c_contiguous
        assert np.array_equal(three, pool[1, :a * b * c].reshape(a, b, c))
        assert np.array_equal(two, pool[1, :a * b].reshape(a, b))
        if three.size:
            assert np.shares_memory(three, pool)

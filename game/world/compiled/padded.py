"""Per-level tables of many levels in padded arrays with a leading slot axis.

A :class:`~umbra.game.world.compiled.stack.LevelStack` keeps the tables whose shapes
vary by level (walls, routes, lamps, grids; tuples of arrays and scalars, some nested)
for every slot. :class:`Padded` holds one such table for ``capacity`` slots: each array
of the table becomes a ``(capacity, size)`` pool, slot k's values flat in row k up to its
own size, beside a ``(capacity, ndim)`` array of each slot's shape; each scalar a
``(capacity,)`` array. The compiled ``*_at`` functions here give slot k's table back as
the kernels take it: a tuple of C-contiguous views of the pools with the slot's own
shapes (``pool[k, :size].reshape(shape)``) and its scalars, the same types and values
as the level's own table, so the kernels run unchanged on them.

Why: a typed list of tables (the form before) copies a slot's item and counts a
reference on each of its arrays at every read; with a new level every reset each run of
a mixed batch is one world on its own level, so a step read some 100 arrays' headers and
reference counts for each of 256 worlds, scattered over 256 levels' memory: about 1 ms
a step measured in the running env (0.4 ms in a tight loop), against ~2 ns a view here.
"""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.core.imputils import impl_ret_borrowed
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array

from umbra.game.world.compiled.common import JIT


def _leaves(value, out: list) -> list:
    """``value``'s arrays and scalars in depth-first order, appended to ``out``."""
    for v in value:
        if isinstance(v, tuple):
            _leaves(v, out)
        else:
            out.append(v)
    return out


def _nest(value, flat) -> tuple:
    """``flat`` (an iterator of one entry per leaf) in ``value``'s nesting."""
    return tuple(_nest(v, flat) if isinstance(v, tuple) else next(flat) for v in value)


class Padded:
    """One table's values for ``capacity`` slots (module docstring).

    Parameters
    ----------
    item : tuple
        The table of every slot to start with (nested tuples of arrays and scalars;
        each array's dtype and number of dimensions are fixed from it).
    capacity : int
        Number of slots.

    Attributes
    ----------
    tables : tuple
        What the compiled ``*_at`` functions take: ``item``'s nesting with each array
        as ``(pool (capacity, size), shapes (capacity, ndim))`` and each scalar as a
        ``(capacity,)`` array.
    """

    def __init__(self, item: tuple, capacity: int):
        self.capacity = int(capacity)
        self._form = item   # the nesting (its values are not read again)
        # One entry per leaf: [pool, shapes] for an array, the (capacity,) values else.
        self._reps = [[np.zeros((self.capacity, max(1, v.size)), v.dtype),
                       np.zeros((self.capacity, v.ndim), np.int64)]
                      if isinstance(v, np.ndarray) else
                      np.zeros(self.capacity, np.asarray(v).dtype)
                      for v in _leaves(item, [])]
        self._tables()
        for rep, v in zip(self._reps, _leaves(item, [])):   # every slot holds ``item``
            if type(rep) is list:
                rep[0][:, :v.size] = v.reshape(-1)
                rep[1][:] = v.shape
            else:
                rep[:] = v

    def _tables(self) -> None:
        self.tables = _nest(self._form, iter(tuple(r) if isinstance(r, list) else r
                                             for r in self._reps))

    def put(self, slot: int, item: tuple) -> None:
        """Write ``item`` into ``slot`` (``tables`` may then hold new, bigger pools)."""
        if not 0 <= slot < self.capacity:
            raise IndexError(f"slot {slot} out of 0..{self.capacity - 1}")
        flat = _leaves(item, [])
        if len(flat) != len(self._reps):
            raise ValueError(f"table item: {len(flat)} leaves, the stack's form has "
                             f"{len(self._reps)}")
        grown = False
        for i, (rep, v) in enumerate(zip(self._reps, flat)):
            if type(rep) is not list:
                rep[slot] = v
                continue
            pool, shapes = rep
            if type(v) is not np.ndarray or v.dtype != pool.dtype or v.ndim != shapes.shape[1]:
                raise ValueError(f"table item {i}: not a {pool.dtype} {shapes.shape[1]}-d "
                                 f"array as the stack's")
            n = v.size
            if n > pool.shape[1]:   # grow (rare: a bigger level than any before)
                bigger = np.zeros((self.capacity, max(n, 2 * pool.shape[1])), pool.dtype)
                bigger[:, :pool.shape[1]] = pool
                rep[0] = pool = bigger
                grown = True
            pool[slot, :n] = v.reshape(-1)
            shapes[slot] = v.shape
        if grown:
            self._tables()


# -- slot k's table, compiled (inlined where the drivers call them) ---------------------
@intrinsic
def shaped(typingctx, a, shape):
    """A C-contiguous view with ``shape`` (a tuple of ints whose product is ``len(a)``)
    of the 1-d C-contiguous array ``a``: ``a.reshape(shape)`` without its checks and
    general case (numba's reshape costs ~35 ns, a run reads some 30 such views; this
    ~1.5 ns). The caller guarantees the product (:func:`a2`, :func:`a3`)."""
    if not (isinstance(a, types.Array) and a.ndim == 1 and a.layout == "C"
            and isinstance(shape, types.UniTuple) and isinstance(shape.dtype, types.Integer)):
        return None
    nd = shape.count
    out_type = a.copy(ndim=nd, layout="C")

    def codegen(context, builder, sig, args):
        ary = make_array(sig.args[0])(context, builder, args[0])
        out = make_array(out_type)(context, builder)
        dims = [context.cast(builder, d, shape.dtype, types.intp)
                for d in cgutils.unpack_tuple(builder, args[1], nd)]
        strides, step = [], ary.itemsize
        for d in reversed(dims):   # C order: the last axis steps one item
            strides.insert(0, step)
            step = builder.mul(step, d)
        populate_array(out, data=ary.data, shape=cgutils.pack_array(builder, dims),
                       strides=cgutils.pack_array(builder, strides), itemsize=ary.itemsize,
                       meminfo=ary.meminfo, parent=ary.parent)
        # A view: it shares (and counts a reference on) the pool's memory.
        return impl_ret_borrowed(context, builder, out_type, out._getvalue())

    return out_type(a, shape), codegen


@njit(inline="always", **JIT)
def a1(p, k):
    """Slot ``k``'s 1-d array of the pool and shapes ``p``."""
    return p[0][k, :p[1][k, 0]]


@njit(inline="always", **JIT)
def a2(p, k):
    """Slot ``k``'s 2-d array of the pool and shapes ``p``."""
    s0, s1 = p[1][k, 0], p[1][k, 1]
    return shaped(p[0][k, :s0 * s1], (s0, s1))


@njit(inline="always", **JIT)
def a3(p, k):
    """Slot ``k``'s 3-d array of the pool and shapes ``p``."""
    s0, s1, s2 = p[1][k, 0], p[1][k, 1], p[1][k, 2]
    return shaped(p[0][k, :s0 * s1 * s2], (s0, s1, s2))


@njit(inline="always", **JIT)
def grid_at(t, k):
    """A box grid (:func:`umbra.game.world.compiled.tables.grid_tuple`): boxes, solids."""
    return (a2(t[0], k), a2(t[1], k), t[2][k], a1(t[3], k), t[4][k], a1(t[5], k), a1(t[6], k),
            a1(t[7], k), a1(t[8], k))


@njit(inline="always", **JIT)
def walls_at(t, k):
    """The walls (:class:`umbra.game.world.compiled.tables.Walls` and the mesh walls)."""
    m = t[9]
    return (a2(t[0], k), a2(t[1], k), t[2][k], a1(t[3], k), t[4][k], a1(t[5], k), a2(t[6], k),
            a2(t[7], k), a2(t[8], k),
            (a3(m[0], k), a3(m[1], k), a2(m[2], k), a2(m[3], k), a3(m[4], k), a2(m[5], k),
             a2(m[6], k)))


@njit(inline="always", **JIT)
def route_at(t, k):
    """The patrol routes' tables (``Routes.kernel_tables``)."""
    return (a3(t[0], k), a2(t[1], k), a2(t[2], k), a2(t[3], k), a3(t[4], k), a2(t[5], k),
            a1(t[6], k), a1(t[7], k), a1(t[8], k))


@njit(inline="always", **JIT)
def guards_at(t, k):
    """The guards' tables (``guard_tables``: ten arrays of one row per guard)."""
    return (a1(t[0], k), a1(t[1], k), a1(t[2], k), a1(t[3], k), a1(t[4], k), a1(t[5], k),
            a1(t[6], k), a1(t[7], k), a1(t[8], k), a1(t[9], k))


@njit(inline="always", **JIT)
def lamps_at(t, k):
    """The static lamps' positions, frames and ranges."""
    return (a2(t[0], k), a3(t[1], k), a1(t[2], k))


@njit(inline="always", **JIT)
def cones_at(t, k):
    """The lights' cone tables (``cone_tables``)."""
    return (a1(t[0], k), a1(t[1], k), a1(t[2], k), a1(t[3], k), a1(t[4], k))


@njit(inline="always", **JIT)
def culling_at(t, k):
    """The light culling's tables (``LampCells.as_tuple()``, the guards' placing
    distances)."""
    c = t[0]
    return ((a1(c[0], k), c[1][k], a1(c[2], k), a1(c[3], k), a1(c[4], k), a1(c[5], k)),
            a1(t[1], k))


@njit(inline="always", **JIT)
def statics_at(t, k):
    """An :class:`umbra.game.rl.observe.Observer`'s 18 static arguments of
    ``observe_all`` (``Observer.static()``)."""
    return (t[0][k], a1(t[1], k), t[2][k], a1(t[3], k), t[4][k], t[5][k], a2(t[6], k),
            a2(t[7], k), a1(t[8], k), guards_at(t[9], k), cones_at(t[10], k),
            grid_at(t[11], k), t[12][k], a1(t[13], k), a2(t[14], k), a1(t[15], k),
            a1(t[16], k), a3(t[17], k))

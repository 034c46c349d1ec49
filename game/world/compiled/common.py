"""Scalar building blocks of the compiled step's kernels (numba): numpy's rules, slab tests.

The kernels of :mod:`umbra.game.world.compiled.move` and
:mod:`umbra.game.world.compiled.sight` repeat, per (world, guard, point), the reference
step's floating-point operations (:mod:`umbra.game.world.reference`) in the same order,
so the two forms give the same bits (the tests step every shipped level both ways, and
from random states). Three rules keep that true:

* no ``fastmath`` (no reassociation, no fused multiply-add);
* numpy's tie rules, not Python's: ``np.maximum(a, b)`` returns ``b`` when ``a == b``
  (it matters for signed zeros) and ``np.clip`` with scalar bounds returns ``x`` at a
  bound: :func:`max_`, :func:`min_`, :func:`clip_`;
* ``arctan2`` is not called in a kernel: numpy's differs from the C library's in the
  last bit for ~7 % of arguments, so the glue (:mod:`umbra.game.world.compiled.step`) calls
  numpy's between two kernels on the same differences the reference takes it of.

Constants the kernels compare against are defined here, not imported: numba freezes a
global into the compiled (and disk-cached) code, and its cache only notices edits to the
kernel's own file. ``tests/test_step_backends.py`` checks they equal the game's; values
that may change (tuning, :data:`umbra.game.world.player.MAX_SUBSTEPS`) travel in the
:data:`CONSTANTS` record instead. For the same reason
:mod:`umbra.game.world.compiled.cache` clears every cached kernel when any kernel file
changed (kernels in the other files would keep running the old code).
"""

from __future__ import annotations

import numpy as np
from numba import njit

def _probe():   # pragma: no cover (never called: it only asks numba where it would cache)
    pass


def can_cache() -> bool:
    """Whether numba finds a folder it may cache kernels in: beside these sources, else its
    user-wide cache folder (a read-only install), or ``NUMBA_CACHE_DIR``. Where it finds
    none, ``cache=True`` would make numba raise on import; the kernels then compile for
    this process only."""
    try:
        njit(cache=True)(_probe)
    except RuntimeError:
        return False
    return True


JIT = dict(cache=can_cache(), nogil=True)
INF = np.inf

# umbra.game.world.guards' states and umbra.game.world.player's stances (checked by a test).
PATROL, SUSPICIOUS, ALERT, RETURNING = 0, 1, 2, 3
STANCE_WALK, STANCE_SNEAK, STANCE_SPRINT = 0, 1, 2

# Scalar constants of one arena and step, in one record (one argument, read by name).
CONSTANTS = np.dtype([
    ("dt", "f8"), ("radius", "f8"), ("walk_speed", "f8"), ("sneak_speed", "f8"),
    ("sprint_speed", "f8"), ("turn_dt", "f8"), ("turn_stop", "f8"),
    ("investigate_speed", "f8"), ("ramp_lo", "f8"), ("ramp_hi", "f8"),
    ("hand_reach", "f8"), ("eye_h", "f8"), ("clearance", "f8"), ("ambient", "f8"),
    ("sense", "f8"), ("view_distance", "f8"), ("close_radius", "f8"),
    ("see_threshold", "f8"), ("falloff_distance", "f8"), ("fill_rate", "f8"),
    ("suspicious_gain", "f8"), ("decay_rate", "f8"), ("alert_at", "f8"),
    ("suspicious_at", "f8"), ("noise_radius", "f8"), ("suspicious_pause", "f8"),
    ("search_time", "f8"), ("max_substeps", "i8"), ("any_hard", "b1"),
    ("has_mesh", "b1"),
])


# -- numpy's scalar rules ----------------------------------------------------------------
@njit(**JIT)
def max_(a, b):
    """``np.maximum(a, b)`` for non-NaN scalars (``b`` on a tie)."""
    return a if a > b else b


@njit(**JIT)
def min_(a, b):
    """``np.minimum(a, b)`` for non-NaN scalars (``b`` on a tie)."""
    return a if a < b else b


@njit(**JIT)
def clip_(x, lo, hi):
    """``np.clip(x, lo, hi)`` with scalar bounds (``x`` itself at a bound)."""
    return lo if x < lo else (hi if x > hi else x)


@njit(**JIT)
def mod_(x, y):
    """Python's ``x % y`` for ``y > 0``, skipping the call where ``0 < x < y`` (then
    ``x % y`` is ``x`` itself, exactly; +-0.0, NaN and the rest take the call): most
    angles and route positions are already in range, and the modulo was a quarter of
    the guards' walk (:func:`umbra.game.world.compiled.move.advance`)."""
    return x if (x > 0.0 and x < y) else x % y


@njit(**JIT)
def wrap_(a):
    """:func:`umbra.game.world.guards.wrap_angle` (the same bits, +pi moved to -pi)."""
    w = mod_(a + np.pi, 2 * np.pi) - np.pi
    return w - 2 * np.pi if w >= np.pi else w


@njit(**JIT)
def turn_(h, desired, max_step):
    """:func:`umbra.game.world.guards.turn_towards`: new heading and remaining error."""
    err = wrap_(desired - h)
    turn = clip_(err, -max_step, max_step)
    return wrap_(h + turn), abs(err - turn)


# -- segments against boxes --------------------------------------------------------------
@njit(**JIT)
def slab_axis_(o, d, lo, hi):
    if d != 0:
        u1 = (lo - o) / d
        u2 = (hi - o) / d
        return min_(u1, u2), max_(u1, u2)
    if lo < o and o < hi:
        return -INF, INF
    return INF, -INF


@njit(**JIT)
def enter_(a0, a1, a2, b0, b1, b2, n0, n1, n2, x0, x1, x2):
    """:func:`umbra.engine.broadphase.slab_enter` of one segment a -> b and one box [n, x]:
    ``(u_near, u_far)``."""
    l0, h0 = slab_axis_(a0, b0 - a0, n0, x0)
    l1, h1 = slab_axis_(a1, b1 - a1, n1, x1)
    l2, h2 = slab_axis_(a2, b2 - a2, n2, x2)
    return max_(max_(max_(l0, l1), l2), 0.0), min_(min_(min_(h0, h1), h2), 1.0)


@njit(**JIT)
def overlaps_(lo0, lo1, lo2, hi0, hi1, hi2, n0, n1, n2, x0, x1, x2):
    """:func:`umbra.engine.broadphase.overlaps` (strict) of one segment's box and one box."""
    return (lo0 < x0 and hi0 > n0 and lo2 < x2 and hi2 > n2 and lo1 < x1 and hi1 > n1)


@njit(**JIT)
def grid_range_(v0, v1, origin, cell, n):
    i0 = min_(max_(np.floor((v0 - origin) / cell), 0.0), n - 1.0)
    i1 = min_(max_(np.floor((v1 - origin) / cell), 0.0), n - 1.0)
    return int(i0), int(i1)


@njit(**JIT)
def box_entry_(a0, a1, a2, b0, b1, b2, lo0, lo1, lo2, hi0, hi1, hi2, bmin, bmax, j):
    """Where segment a -> b (bounding box [lo, hi]) enters box j's open interior (inf:
    it does not): the broad-phase prefilter, then the slab test."""
    if overlaps_(lo0, lo1, lo2, hi0, hi1, hi2, bmin[j, 0], bmin[j, 1], bmin[j, 2],
                 bmax[j, 0], bmax[j, 1], bmax[j, 2]):
        un, uf = enter_(a0, a1, a2, b0, b1, b2, bmin[j, 0], bmin[j, 1], bmin[j, 2],
                        bmax[j, 0], bmax[j, 1], bmax[j, 2])
        if un < uf:
            return un
    return INF


@njit(**JIT)
def first_entry_(a0, a1, a2, b0, b1, b2, grid, want_first):
    """Smallest u at which segment a -> b enters one of ``grid``'s boxes (inf: none);
    with ``want_first`` False, the u of the first box found entered (a yes/no test).

    ``grid`` is (box_min, box_max, dense, origin, cell, shape, start, count, boxes) of an
    :class:`umbra.engine.broadphase.BoxGrid`: its candidate boxes, or all of them when dense.
    A box listed in several cells is tested more than once: min and any do not mind."""
    bmin, bmax, dense, origin, cell, shape, start, count, boxes = grid
    best = INF
    if len(bmin) == 0:
        return best
    lo0, lo1, lo2 = min_(a0, b0), min_(a1, b1), min_(a2, b2)
    hi0, hi1, hi2 = max_(a0, b0), max_(a1, b1), max_(a2, b2)
    if dense:
        for j in range(len(bmin)):
            best = min(best, box_entry_(a0, a1, a2, b0, b1, b2, lo0, lo1, lo2, hi0, hi1, hi2,
                                        bmin, bmax, j))
            if best < INF and not want_first:
                return best
        return best
    x0, x1 = grid_range_(lo0, hi0, origin[0], cell, shape[0])
    z0, z1 = grid_range_(lo2, hi2, origin[1], cell, shape[1])
    for cz in range(z0, z1 + 1):
        for cx in range(x0, x1 + 1):
            c = cz * shape[0] + cx
            for k in range(start[c], start[c] + count[c]):
                best = min(best, box_entry_(a0, a1, a2, b0, b1, b2, lo0, lo1, lo2, hi0, hi1,
                                            hi2, bmin, bmax, boxes[k]))
                if best < INF and not want_first:
                    return best
    return best


@njit(**JIT)
def blocked_(a0, a1, a2, b0, b1, b2, gpos, skip, boxes, body_lo, body_hi):
    """:func:`umbra.engine.occlusion.Occluders.segment_visible`, negated, without meshes: static boxes, then
    the bodies of one world (``gpos`` (G, 2)) other than guard ``skip``."""
    if first_entry_(a0, a1, a2, b0, b1, b2, boxes, False) < INF:
        return True
    lo0, lo1, lo2 = min_(a0, b0), min_(a1, b1), min_(a2, b2)
    hi0, hi1, hi2 = max_(a0, b0), max_(a1, b1), max_(a2, b2)
    for g in range(len(gpos)):
        if g == skip:
            continue
        n0, n1, n2 = gpos[g, 0] + body_lo[0], 0.0 + body_lo[1], gpos[g, 1] + body_lo[2]
        x0, x1, x2 = gpos[g, 0] + body_hi[0], 0.0 + body_hi[1], gpos[g, 1] + body_hi[2]
        if overlaps_(lo0, lo1, lo2, hi0, hi1, hi2, n0, n1, n2, x0, x1, x2):
            un, uf = enter_(a0, a1, a2, b0, b1, b2, n0, n1, n2, x0, x1, x2)
            if un < uf:
                return True
    return False



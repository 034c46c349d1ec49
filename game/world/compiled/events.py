"""The rare per-(world, guard) events of a batched step: new paths and random draws.

A guard reaching the end of its path, starting or giving up a search, draws from its
world's own generator and may search a path; :class:`Events` holds the batch's padded
path arrays copy-on-write and opens each world's generator only when it is needed, so
worlds that draw nothing stay untouched (and bit-identical to being stepped alone).
:func:`path_ends`, :func:`lamp_path_ends`, :func:`new_paths` and :func:`paths_back` are
those events in the compiled step (:mod:`umbra.game.world.compiled.step`), a loop over
the few (world, guard) pairs concerned, in index order; :mod:`umbra.game.world.reference`
writes the same rules for one world.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from umbra.game.world.batch import pad_paths
from umbra.game.world.guards import PATROL, REPATH_DIST, RETURNING, SUSPICIOUS
from umbra.game.world.state import DRAWS

if TYPE_CHECKING:
    from umbra.game.world.batch import WorldBatch


def arena_at(A, b: int):
    """World ``b``'s arena: ``A`` itself, or its level when ``A`` is a mixed batch's
    :class:`~umbra.game.world.compiled.stack.Mix` (which has ``at``)."""
    at = getattr(A, "at", None)
    return A if at is None else at(b)


class Events:
    """Copy-on-write paths and lazily opened generators for the rare per-guard events."""

    def __init__(self, batch: WorldBatch, path_pts, path_len):
        self.batch = batch
        self.path_pts, self.path_len = path_pts, path_len
        self._own = False
        self._gens: dict[int, np.random.Generator] = {}

    def _mine(self):
        if not self._own:
            self.path_pts, self.path_len = self.path_pts.copy(), self.path_len.copy()
            self._own = True

    def clear(self, mask):
        if mask.any():
            self._mine()
            self.path_len[mask] = 0

    def set_path(self, b, g, p):
        self._mine()
        n = 0 if p is None else len(p)
        K = self.path_pts.shape[2]
        if n > K:
            self.path_pts = pad_paths(self.path_pts, max(n, 2 * K))
        if n:
            self.path_pts[b, g, :n] = p
        self.path_len[b, g] = n

    def rng(self, b) -> np.random.Generator:
        g = self._gens.get(b)
        if g is None:
            DRAWS[0] += 1
            g = np.random.Generator(np.random.PCG64())
            g.bit_generator.state = self.batch.rng_state[b]
            self._gens[b] = g
        return g

    def states(self) -> tuple:
        if not self._gens:
            return self.batch.rng_state
        st = list(self.batch.rng_state)
        for b, g in self._gens.items():
            st[b] = g.bit_generator.state
        return tuple(st)


def path_ends(A, ev: Events, ended, state, pause, searching, target, pos, guard_lamp=None):
    """Guards at the end of their path with something to decide (``ended`` (B, G): a
    returning guard, or a searching one done pausing, as
    :func:`umbra.game.world.compiled.move.walk` finds them): a returning
    one patrols again; a searching one stands and looks, walks to its target or wanders
    around it. Guards with a lamp to relight (``guard_lamp`` >= 0) are left to
    :func:`lamp_path_ends`. Returns new (state, pause, searching)."""
    state, pause, searching = state.copy(), pause.copy(), searching.copy()
    back = ended & (state == RETURNING)
    state[back] = PATROL
    ev.clear(back)
    searcher = ended & (state == SUSPICIOUS)
    if guard_lamp is not None:
        searcher &= guard_lamp < 0   # guards going to relight a lamp: lamp_path_ends
    for b, g in zip(*np.nonzero(searcher)):
        if ev.path_len[b, g]:
            # Got to the spot: stand and look (turning to the target) for a moment.
            pause[b, g] = ev.rng(b).uniform(0.5, 1.5)
            ev.set_path(b, g, None)
        else:
            # Walk to the target, or once there wander to a random spot around it.
            at_target = np.linalg.norm(target[b, g] - pos[b, g]) <= 0.75
            searching[b, g] |= at_target
            Ab = arena_at(A, b)
            spot = (target[b, g] + ev.rng(b).uniform(-1, 1, 2) * Ab.tuning.search_radius
                    if at_target else target[b, g])
            p = Ab.paths.path(pos[b, g], spot)
            ev.set_path(b, g, p)
            if p is None or not len(p):
                pause[b, g] = 0.5  # nowhere to go: look again before the next try
                searching[b, g] = True
    return state, pause, searching


def lamp_path_ends(A, ev: Events, ended, state, pause, searching, timer, guard_lamp,
                   lamps_on, pos):
    """Guards going to relight a lamp at the end of their path (``ended`` (B, G)), by
    :func:`umbra.game.world.lamps.relight_path_end` in index order: stand at the switch,
    light the lamp (the guard then returns: the ``relit`` mask, whose paths back the
    caller finds), walk there, or look again in 0.5 s. Returns new (state, pause,
    searching, timer, guard_lamp, lamps_on) and ``relit`` (B, G)."""
    from umbra.game.world import lamps

    T = A.tuning
    state, pause, searching, timer = state.copy(), pause.copy(), searching.copy(), timer.copy()
    guard_lamp, lamps_on = guard_lamp.copy(), lamps_on.copy()
    relit = np.zeros(state.shape, bool)
    for b, g in zip(*np.nonzero(ended & (state == SUSPICIOUS) & (guard_lamp >= 0))):
        lamp = int(guard_lamp[b, g])
        kind, p = lamps.relight_path_end(A, lamp, pos[b, g], bool(ev.path_len[b, g]),
                                         bool(searching[b, g]))
        if kind == lamps.WAIT:
            pause[b, g], searching[b, g], timer[b, g] = T.relight_seconds, True, 0.0
            ev.set_path(b, g, None)
        elif kind == lamps.RELIGHT:
            lamps_on[b, lamp], guard_lamp[b, g] = True, lamps.NO_LAMP
            state[b, g], relit[b, g] = RETURNING, True
        elif kind == lamps.WALK:
            ev.set_path(b, g, p)
        else:
            ev.set_path(b, g, None)
            pause[b, g], searching[b, g] = 0.5, True
    return state, pause, searching, timer, guard_lamp, lamps_on, relit


def new_paths(A, ev: Events, repath, pos, target, wp):
    """A suspicious guard (``repath`` (B, G)) walking to an old target gets a path to the
    new one when the target moved off its path's end. Returns a new ``wp``."""
    wp = wp.copy()
    for b, g in zip(*np.nonzero(repath & _may_repath(ev, repath, pos, target, wp))):
        n = ev.path_len[b, g]
        end = ev.path_pts[b, g, n - 1] if n else pos[b, g]
        if np.linalg.norm(end - target[b, g]) > REPATH_DIST or wp[b, g] >= n:
            ev.set_path(b, g, arena_at(A, b).paths.path(pos[b, g], target[b, g]))
            wp[b, g] = 0
    return wp


def _may_repath(ev: Events, repath, pos, target, wp) -> np.ndarray:
    """(B, G): the guards of ``repath`` that :func:`new_paths`' own test may send on a
    new path, from one vectorised pass (most suspicious guards keep theirs): no waypoint
    left, or the path's end (or the guard, without a path) not clearly within
    ``REPATH_DIST`` of the target (squared distance, relative margin 1e-9 against the
    rounding of ``norm``: the exact test decides those near the threshold)."""
    n = ev.path_len
    last = np.take_along_axis(ev.path_pts, np.maximum(n - 1, 0)[..., None, None], axis=2)[:, :, 0]
    end = np.where((n > 0)[..., None], last, pos)
    d = end - target
    near = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] < REPATH_DIST ** 2 * (1.0 - 1e-9)
    return (wp >= n) | ~near


def paths_back(A, ev: Events, give_up, pos, prog, wp):
    """Guards (``give_up`` (B, G)) whose search timed out walk back to the nearest point
    of their route. Returns new (prog, wp). In a mixed batch each world's own level's
    route, from its own row (as the world alone computes it)."""
    mixed = getattr(A, "at", None) is not None
    if not mixed:
        near = A.routes.nearest_progress(pos)
        back, _ = A.routes.pose(near)
    prog, wp = prog.copy(), wp.copy()
    for b, g in zip(*np.nonzero(give_up)):
        Ab = arena_at(A, b)
        if mixed:
            near_b = Ab.routes.nearest_progress(pos[b:b + 1])
            back_b = Ab.routes.pose(near_b)[0][0, g]
            near_b = near_b[0, g]
        else:
            near_b, back_b = near[b, g], back[b, g]
        prog[b, g] = near_b
        p = Ab.paths.path(pos[b, g], back_b)
        ev.set_path(b, g, np.asarray([back_b]) if p is None or not len(p) else p)
        wp[b, g] = 0
    return prog, wp

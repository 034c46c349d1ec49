"""An environment's whole step in two compiled calls: :class:`FusedStep`.

:func:`umbra.game.world.compiled.step.step_batch` runs its kernels from Python, one call
per rule with its own allocations and checks, and the observation is one more call: at
one world that glue costs more than the kernels. :class:`FusedStep` runs the same
kernels in the same order on the same arrays in two calls, ``advance`` (the player and
the patrols move) and :func:`umbra.game.rl.jit_step.after_advance` (the guards walk
their paths, then everything else, the observation, reward and end flags included),
with numpy's ``arctan2`` between them as the batched step takes it
(:mod:`umbra.game.world.compiled.common` says why), and the arena's tables packed once.
Where a guard's path ends, ``after_advance`` stops after the walk; those guards are
handled as the batched step handles them
(:func:`umbra.game.world.compiled.events.path_ends`: their world's random draws and a
path request, in Python: a few guards a step over hundreds of worlds), and a third call,
:func:`umbra.game.rl.jit_step.after_walk`, does the rest (in threads, every run's
:func:`~umbra.game.rl.jit_step.walk_` first, then every run's ``after_walk``). A world
whose step needs Python later on (a guard gives up a search, it may need a new path, a
mesh may block a ray) leaves the kernel with its code: :meth:`FusedStep.step` (one env)
then returns None having changed nothing and the caller runs the batched step;
:meth:`FusedStep.step_some` (a vector env) returns the others' results and the list of
those left, which the caller steps with the batched step
(:class:`umbra.game.rl.rejoin.Rejoin`). A lamp a guard may come for (or one on its way)
sends every world to the batched step. So every state, observation and reward is the
batched step's, bit for bit (``tests/test_gym_fused.py``). ``path_ends=False`` keeps the
form before, where a guard's path end also sent its world to the batched step.

A vector env's batch of at least twice
:data:`umbra.game.world.compiled.threads.MIN_PART` worlds is cut into runs
(:func:`~umbra.game.world.compiled.threads.parts_of`, at most
:func:`~umbra.game.world.compiled.threads.threads` of them) whose kernel calls run in
threads at the same time: the kernels release the GIL and a world's stages touch only
its own rows, so the bits are those of one call.
"""

from __future__ import annotations

from sys import getrefcount

import numpy as np
from numba import typeof

from umbra.game.rl.jit_step import Pack, after_advance, after_walk, walk_
from umbra.game.world import lamps
from umbra.game.world.batch import PLAYING, WorldBatch
from umbra.game.world.compiled import lamps as lamp_kernels
from umbra.game.world.compiled.events import Events, path_ends
from umbra.game.world.compiled.move import advance, advance_range
from umbra.game.world.compiled.tables import kernels_of
from umbra.game.world.compiled.threads import parts_of, run_parts, threads
from umbra.game.world.guards import REPATH_DIST

E = np.empty
_NONE = np.zeros(0, np.int64)   # no world left


def _rule_args(s: slice, playing, rows, time, lamp_rules, before) -> tuple:
    """The arguments ``after_advance`` and ``after_walk`` share, cut to the worlds ``s``
    (every array of them has a row per world but the lamp rules' unused one-element
    ``switched``)."""
    darken, hear, switched, noise, heard = lamp_rules
    if len(switched) == len(playing):
        switched = switched[s]
    return (playing[s], rows[s], time[s], (darken, hear, switched, noise, heard[s]),
            tuple([x[s] for x in before]))


def _after_args(s: slice, playing, rows, time, lamp_rules, before, a_look, a_goal) -> tuple:
    """``after_advance``'s per-step arguments cut to the worlds ``s``."""
    return _rule_args(s, playing, rows, time, lamp_rules, before) + (a_look[s], a_goal[s])


def _walk_args(s: slice, playing, before, a_look, a_goal) -> tuple:
    """``walk_``'s per-step arguments cut to the worlds ``s``."""
    return playing[s], tuple([x[s] for x in before]), a_look[s], a_goal[s]


def _after_walk_args(s: slice, playing, rows, time, lamp_rules, before, state,
                     leave_ended) -> tuple:
    """``after_walk``'s per-step arguments cut to the worlds ``s``."""
    return _rule_args(s, playing, rows, time, lamp_rules, before) + (state[s], leave_ended)


def _cut(x, s: slice, B: int):
    """``x`` with every array of ``B`` rows (in nested tuples too) cut to rows ``s``."""
    if type(x) is tuple:
        return tuple(_cut(y, s, B) for y in x)
    if isinstance(x, np.ndarray) and x.ndim and x.shape[0] == B:
        return x[s]
    return x


class Direct:
    """A kernel called through its compiled entry point when the caller knows the
    arguments have the types of an earlier call (numba's dispatch types every argument
    on every call: ~0.1 us each, about 90 of them here).

    ``direct(known, *args)``: through numba's dispatcher unless ``known`` and an entry
    point is held; the first dispatched call with ``known`` looks up the compiled
    overload of exactly those argument types (``numba.typeof``) and keeps its entry point.
    """

    def __init__(self, kernel):
        self.kernel, self.entry = kernel, None

    def __call__(self, known: bool, *args):
        if known and self.entry is not None:
            return self.entry(*args)
        out = self.kernel(*args)
        if known:
            cres = self.kernel.overloads.get(tuple(typeof(a) for a in args))
            self.entry = None if cres is None else cres.entry_point
        return out


class FusedStep:
    """The fused step of B worlds of one arena, observed by ``observer``.

    Parameters
    ----------
    observer : umbra.game.rl.observe.Observer
    terms : ndarray
        The reward terms (:attr:`umbra.game.rl.observe.Reward.terms`).
    max_steps : int
        Frames until ``truncated``.
    dt : float
    path_ends : bool
        Guards at the end of their path are handled between the kernels (their random
        draws and path requests in Python,
        :func:`~umbra.game.world.compiled.events.path_ends`, as the batched step does), so
        their worlds stay in the fused step (default);
        False: those worlds leave it for the batched step (the form before, kept for
        ``bench/sim.py`` to compare).
    """

    def __init__(self, observer, terms: np.ndarray, max_steps: int, dt: float,
                 path_ends: bool = True):
        A = observer.arena
        K = kernels_of(A)
        self.arena, self.K, self.dt = A, K, float(dt)
        self.cs = K.constants(self.dt)
        self.lamp_tables = lamps.lamp_tables_of(A)
        self.tables = (K.guard_speed, self.cs, K.guards, K.lamps, K.cones, K.boxes, K.solids,
                       K.body_lo, K.body_hi, K.cos_view, K.visibility, K.exit_lo, K.exit_hi,
                       float(REPATH_DIST), bool(K.cull), K.culling)
        self.G, self.L, self.N = A.n_guards, K.n_lamps + A.n_guards, observer.patch
        self.n_lamps = len(A.level.lamps)
        self.static = observer.static()
        self.terms, self.max_steps = np.asarray(terms, float), int(max_steps)
        self._scratch: dict[int, tuple] = {}
        self._no_switch = np.zeros(1, bool)   # the lamp rules' unused (B,) argument
        self._advance, self._after = Direct(advance), Direct(after_advance)
        self._walk, self._after_walk = Direct(walk_), Direct(after_walk)
        self.path_ends = bool(path_ends)
        self._advance_range = Direct(advance_range)
        self._last, self._checked = None, (None, None)
        self._ring: dict[int, list] = {}
        self._quiet: dict[int, tuple] = {}
        self._turn = 0
        self.threads = threads()

    def _work(self, B: int) -> tuple:
        """The work arrays of B worlds (never part of a result: reused every step)."""
        w = self._scratch.get(B)
        if w is None:
            G, L = self.G, self.L
            d, a = E((2, B, G, 2)), E((2, B, G))   # look and goal vectors, their angles
            w = ((d[0], d[1], a[0], a[1], d[..., 1], d[..., 0], a),
                 (E((B, G), bool), E((B, L, 3)), E((B, L, 3), bool), E((B, G, 3), bool),
                  E((B, G, 3), bool), E((B, G), bool), E((B, G, 3), bool), E((B, G), bool),
                  E((B, G), bool), E((B, G), bool), E((B, G, 3)), E((B, G, 3)), E((B, 3, 3)),
                  E(B, bool), E(B, np.int8)),
                 self.static + (np.ones(B, bool), self.max_steps, self.terms, self.dt),
                 E((B, G), bool), np.ones(B, bool))
            self._scratch[B] = w
        return w

    def _lamps(self, b: WorldBatch, rows, playing):
        """(rows, lamps_on, abandoned, busy, switched, lamp rules) after the switches
        (:func:`umbra.game.world.compiled.lamps.use_switches`; a player working a switch
        stands), or None where a lamp rule needs the batched step (a dark lamp a guard
        may come for, a guard on its way to one)."""
        B = len(b)
        if not self.lamp_tables.has_switch:
            quiet = self._quiet.get(B)
            if quiet is None:   # nobody works a switch: the same arrays every step (never
                # written: a batch's arrays are not written in place once shown)
                quiet = self._quiet[B] = (np.zeros(B, bool),
                                          (False, False, self._no_switch, 0.0, self._heard(B)))
            return (rows, b.lamps_on, b.lamps_abandoned, b.player_busy) + quiet
        use = rows[:, lamps.USE_COLUMN] > 0.5
        on, ab, busy, sw, frozen, flags = lamp_kernels.use_switches(
            self.lamp_tables, self.arena.tuning, b.lamps_on, b.lamps_abandoned, b.guard_lamp,
            b.player_pos, use, b.player_use_held, b.player_busy, self.dt, playing)
        if flags[3] or flags[4]:
            return None
        if flags[0]:   # working a switch: the player stands (the stance is kept)
            rows = rows.copy()
            rows[frozen, :2] = 0.0
        return rows, on, ab, busy, sw, (bool(flags[2]), bool(flags[1]), sw & playing,
                                        float(self.arena.tuning.switch_noise), self._heard(B))

    def _heard(self, B: int) -> np.ndarray:
        """A (B, G) work array for the switch's noise."""
        return self._work(B)[3]

    def _known(self, b: WorldBatch) -> bool:
        """Whether ``b`` is the batch this step returned last, with paths and lamps of
        the kinds the kernels were first called with (every other array of it this step
        allocated): then the kernels' compiled entry points take the arguments as they
        are, without numba's dispatch (a tenth of the step at one world)."""
        if b is not self._last:
            return False
        p, on = b.path_pts, b.lamps_on
        if p is self._checked[0] and on is self._checked[1]:
            return True
        ok = (p.dtype == np.float64 and p.ndim == 4 and p.flags.c_contiguous
              and p.flags.writeable and on.dtype == np.bool_ and on.ndim == 2
              and on.flags.c_contiguous and on.flags.writeable)
        if ok:
            self._checked = (p, on)
        return ok

    def _new_outputs(self, B: int) -> tuple:
        G, N = self.G, self.N
        return ((E((B, 2)), E((B, 2)), E(B, np.int8), E(B, bool), E((B, G, 2)), E((B, G)),
                 E((B, G)), E((B, G))),
                (E((B, G)), E((B, G), np.int64), E((B, G)), E((B, G)), E((B, 3)), E(B),
                 E((B, G), bool), E((B, G), bool), E((B, G)), E((B, G, 2)), E((B, G), bool),
                 E((B, G), np.int8), E(B, np.int8), E((B, G), np.int64), E(B, np.int64), E(B),
                 E(B, bool)),
                (E((B, 4), np.float32), E((B, G, 6), np.float32), E((B, 2, N, N), np.float32),
                 E(B, np.int64), E((B, 1), np.float32), E((B, 2), np.float32),
                 E((B, self.n_lamps, 3), np.float32), E(B), E(B, bool), E(B, bool)))

    def _outputs(self, B: int) -> tuple:
        """The arrays one step writes (the next batch's, the observation's): a set of two
        steps ago when nothing else holds any of its arrays any more, else new ones.

        A step's arrays are the next batch's and observation's, so they must not change
        while anyone holds them; a set whose every array is referenced only by this
        ring (``sys.getrefcount`` as when the set was made) is held by no
        batch, no observation and no view of one, and is written again instead of
        allocating ~35 small arrays (a tenth of a step at one world)."""
        ring = self._ring.get(B)
        if ring is None:
            ring = self._ring[B] = [None, None]
        self._turn ^= 1
        got = ring[self._turn]
        if got is None or max(map(getrefcount, got[1])) > got[2]:
            sets = self._new_outputs(B)
            flat = tuple(a for part in sets for a in part)
            work, scratch, view, _, _ = self._work(B)
            # after_advance's arrays but the step's own inputs, in one argument (numba
            # unboxes a Pack's arrays when it is made, not at every call).
            ring_arrays = (sets[0] + work[:2], sets[1], sets[2])
            pack = Pack(self.tables, scratch, view, ring_arrays)
            # A pack per run of worlds for the threads (views of the same arrays: each
            # thread writes its own rows; the tables and the observer's static
            # arguments are shared, read only).
            parts = parts_of(B, self.threads)
            ns = len(self.static)
            packs = [pack] if len(parts) == 1 else [
                Pack(self.tables, _cut(scratch, s, B),
                     view[:ns] + (view[ns][s],) + view[ns + 1:], _cut(ring_arrays, s, B))
                for s in parts]
            del ring_arrays   # not held past this call: out of the count below
            # The count of an array only the ring holds (its set's tuple, the flat one,
            # the packs and their views), measured now that nothing else does.
            got = ring[self._turn] = (sets, flat, max(map(getrefcount, flat)), pack,
                                      (parts, packs))
        return got[0], got[3], got[4]

    def step(self, b: WorldBatch, rows: np.ndarray):
        """``(next batch, observations, reward, terminated, truncated)`` of the step of
        every world of ``b`` under ``rows`` (B, 5), or None (nothing changed) where the
        batched step must run: a world not playing, or an event above in any world."""
        if (b.status[0] != PLAYING) if len(b) == 1 else b.status.any():   # PLAYING is 0
            return None
        done = self.step_some(b, rows, self._work(len(b))[4])
        return None if done is None or len(done[5]) else done[:5]

    def step_some(self, b: WorldBatch, rows: np.ndarray, playing: np.ndarray):
        """The step of the worlds ``playing`` (B,) marks (every one of them playing),
        as far as the compiled stages take each:
        ``(next batch, observations, reward, terminated, truncated, left)``, where
        ``left`` (k,) lists the worlds that need the batched step (a path ends, ... as
        above): their rows, and the rows of worlds not ``playing``, are undefined, as is
        ``r`` (reward) there; the next batch's ``seed`` is ``b``'s own, and so are its
        ``path_pts`` and ``rng_state`` unless a guard's path ended (then new ones, with
        the rows of the worlds left undefined too). None (nothing written) where a lamp
        rule needs the batched step of every world (a dark lamp a guard may come for, a
        guard on its way to one)."""
        B = len(b)
        work = self._work(B)[0]
        lit = self._lamps(b, rows, playing)
        if lit is None:
            return None
        rows, on, abandoned, busy, switched, lamp_rules = lit
        K = self.K
        d_look, d_goal, a_look, a_goal, dy, dx, angles = work
        known = self._known(b)
        (moved, out, obs), pack, (parts, packs) = self._outputs(B)
        ppos, pvel, stance, noise, gpos, heading, prog, timer = moved
        args = (playing, rows, b.player_pos, b.guard_pos, b.guard_heading, b.guard_progress,
                b.guard_state, b.guard_timer, b.guard_searching, b.guard_pause, b.guard_target,
                b.path_pts, b.path_len, b.guard_wp, K.guard_speed, self.cs, K.lo, K.hi, K.walls,
                K.route, ppos, pvel, stance, noise, gpos, heading, prog, timer, d_look, d_goal)
        if len(parts) == 1:
            self._advance(known, *args)
        else:   # each thread its own rows of the same arrays
            run_parts(self._advance_range, [(known, s.start, s.stop, 0) + args for s in parts])
        # numpy's arctan2 on the same strided differences as the batched step (both
        # vectors in one call: the same loop over the same strides).
        np.arctan2(dy, dx, out=angles)
        before = (b.guard_state, b.guard_pause, b.guard_wp, b.path_pts, b.path_len,
                  b.guard_sweep, b.guard_meter, b.guard_target, b.guard_searching, on, b.status,
                  b.frame)
        states = b.rng_state
        if len(parts) == 1:
            # One call when no guard's path ends (the usual step); else the walk stops
            # it (-1), their path ends are handled here, then the rest.
            n_left = self._after(known, playing, rows, b.time, lamp_rules, before, a_look,
                                 a_goal, pack, self.path_ends)
            if n_left < 0:
                before, state, states = self._path_ends(b, before, gpos, out[0])
                n_left = self._after_walk(known, playing, rows, b.time, lamp_rules, before,
                                          state, False, pack)
        elif not self.path_ends:
            n_left = self._after_parts(known, parts, packs, playing, rows, b.time, lamp_rules,
                                       before, a_look, a_goal)
        else:
            # In threads, the walk of every run, then the rest of every run: a run that
            # stopped at a path end would do the rest alone, the other thread idle.
            ended = any(run_parts(self._walk, [
                (known,) + _walk_args(s, playing, before, a_look, a_goal) + (p,)
                for s, p in zip(parts, packs)]))
            state = b.guard_state
            if ended:
                before, state, states = self._path_ends(b, before, gpos, out[0])
            n_left = sum(run_parts(self._after_walk, [
                (known,) + _after_walk_args(s, playing, rows, b.time, lamp_rules, before,
                                            state, False) + (p,)
                for s, p in zip(parts, packs)]))
        left = np.flatnonzero(self._work(B)[1][-1]) if n_left else _NONE
        pause, wp, sweep, yaw, ept, exposure, sees, heard, meter, target, searching, \
            state, status, path_len, frame, time, use = out
        new = WorldBatch.of(
            arena=self.arena, seed=b.seed, frame=frame, time=time, status=status,
            player_pos=ppos, player_vel=pvel, player_stance=stance, player_noise=noise,
            exposure=exposure, point_exposure=ept, guard_pos=gpos, guard_heading=heading,
            guard_progress=prog, guard_state=state, guard_meter=meter, guard_target=target,
            guard_timer=timer, guard_pause=pause, guard_sweep=sweep, guard_searching=searching,
            guard_yaw=yaw, guard_sees=sees, guard_heard=heard, guard_wp=wp,
            path_pts=before[3], path_len=path_len, rng_state=states, player_busy=busy,
            player_use_held=use, player_switched=switched, guard_lamp=b.guard_lamp,
            lamps_on=on, lamps_abandoned=abandoned)
        player, grows, patch, stance_o, expo_o, exit_o, lamps_o, r, term, trunc = obs
        view_obs = {"player": player, "stance": stance_o, "exposure": expo_o, "guards": grows,
                    "patch": patch, "exit": exit_o, "lamps": lamps_o}
        self._last = new
        return new, view_obs, r, term, trunc, left

    def _path_ends(self, b: WorldBatch, before: tuple, gpos, pause) -> tuple:
        """The guards at the end of their path (the walk's ``ended``), as the batched
        step handles them (:func:`~umbra.game.world.compiled.events.path_ends`: random
        draws from each world's generator, path requests): writes their ``pause`` (the
        step's output) and returns ``before`` with the new paths, path lengths and
        searching flags, the guards' new states and the generators' states."""
        ev = Events(b, b.path_pts, b.path_len)
        ended = self._work(len(b))[1][0]
        state, new_pause, searching = path_ends(self.arena, ev, ended, b.guard_state, pause,
                                                b.guard_searching, b.guard_target, gpos,
                                                b.guard_lamp)
        pause[...] = new_pause
        before = before[:3] + (ev.path_pts, ev.path_len) + before[5:8] + (searching,) + \
            before[9:]
        return before, state, ev.states()

    def _after_parts(self, known, parts, packs, *args) -> int:
        """``after_advance`` of each run of worlds ``parts`` lists (worlds at a path end
        leave), the last in this thread and the others in worker threads at the same
        time (the kernels release the GIL; a world's stages read and write its own rows
        only, so the bits are those of one call); returns how many worlds left."""
        return sum(run_parts(self._after, [(known,) + _after_args(s, *args) + (p, False)
                                           for s, p in zip(parts, packs)]))

    def adopt(self, b: WorldBatch) -> None:
        """Take ``b`` as the batch the last step returned (a caller that wrote rows of
        that step's arrays into a new batch: its arrays have the kernels' types)."""
        self._last = b

"""Observations, actions and rewards of the Umbra environments, for B worlds at once.

Shared by :class:`umbra.game.rl.env.UmbraEnv` (B = 1) and :class:`umbra.game.rl.vector.UmbraVectorEnv`
(B = num_envs), so both compute every number the same way. Needs gymnasium only for the
spaces (:func:`spaces`); the rest is numpy.

Observation (a dict, all float32 but ``stance``):

``player`` (4,)
    Floor position x, z (m) and velocity vx, vz (m/s).
``stance`` int
    0 walk, 1 sneak, 2 sprint (``umbra.game.world.player.STANCE_*``).
``exposure`` (1,)
    The light meter: the brightest sample point's exposure, ambient included.
``guards`` (G, 6)
    Per guard in level order: position relative to the player (dx, dz, m), heading as
    (cos, sin), alert state (0 patrol, 1 suspicious, 2 alert, 3 returning) and meter as a
    fraction of ``alert_at``.
``exit`` (2,)
    The exit zone's centre relative to the player (dx, dz, m): generated levels
    (``Umbra-Procgen-v0``) put it anywhere.
``patch`` (2, N, N)
    An ego-centric, world-aligned patch of N x N cells of ``cell`` metres centred on the
    player (row = z, column = x): channel 0 occupancy (1 where a blocking box's or
    mesh's footprint or the outside of the level is), channel 1 light at 0.85 m height: the
    lit lamps' occluded exposure (precomputed per level and lamp, summed over the lamps
    that are on in this world) plus the guards' carried beams this step (unoccluded).
``lamps`` (L, 3)
    Per lamp in file order: 1 lit / 0 dark, and its switch's position relative to the
    player (dx, dz, m; 0, 0 for a lamp without a switch).

Action (a dict): ``move`` (2,) float32 in [-1, 1] (world x, z; clipped to the unit
disc), ``stance`` in {0 walk, 1 sneak, 2 sprint} and ``use`` in {0, 1} (1: the use
key held; a press works the lamp switch in reach, :mod:`umbra.game.world.lamps`).

Reward per step (:class:`Reward`, every term configurable): ``time * dt +
exposure * E * dt`` while playing, plus ``escape`` on the step that reaches the exit
and ``caught`` on the step a guard raises the alarm.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, fields

import numpy as np

from umbra.game.world.batch import CAUGHT, ESCAPED, PLAYING, WorldBatch


LIGHT_HEIGHT = 0.85   # m: where the patch's light channel is measured (a body's middle)
_NO_STEP, _NO_TERMS = np.zeros(0, bool), np.zeros(4)   # observe_all's unused step arguments


@dataclass(frozen=True)
class Reward:
    """Reward terms (see the module docstring). Per-second rates are multiplied by dt."""

    escape: float = 10.0
    caught: float = -10.0
    time: float = -0.1
    exposure: float = -1.0

    @property
    def terms(self) -> np.ndarray:
        """(escape, caught, time, exposure) as a float64 array, for compiled code."""
        return np.array([self.escape, self.caught, self.time, self.exposure], float)

    @classmethod
    def of(cls, value) -> "Reward":
        """A Reward from None (defaults), a Reward or a dict of its fields."""
        if value is None:
            return cls()
        if isinstance(value, cls):
            return value
        if isinstance(value, dict):
            names = {f.name for f in fields(cls)}
            bad = sorted(set(value) - names)
            if bad:
                raise ValueError(f"unknown reward terms {bad}; expected some of {sorted(names)}")
            vals = {k: float(v) for k, v in value.items()}
            if not all(np.isfinite(v) for v in vals.values()):
                raise ValueError("reward terms must be finite")
            return cls(**vals)
        raise ValueError(f"reward must be a dict of {[f.name for f in fields(cls)]}, got {value!r}")


@dataclass(frozen=True, eq=False)
class Rasters:
    """The grid of an observer's rasters, which depends only on the world rectangle, the
    patch and the cell: shared by every level of that size (:func:`rasters_of`), so a
    new generated level of a difficulty (all of one size) builds none of it.

    Attributes
    ----------
    xs, zs : (nx + 2h,), (nz + 2h,) arrays
        Cell centres, padded by half a patch ``h`` on every side.
    X, Z : (nz + 2h, nx + 2h) arrays
        Their meshgrid (row = z, column = x).
    inside : (nz + 2h, nx + 2h) bool array
        Centres strictly inside the world.
    points : (M, 3) array
        The inside centres at :data:`LIGHT_HEIGHT`, in C order of ``inside``.
    shape : (int, int)
        (nx, nz), the world's cells.
    """

    xs: np.ndarray
    zs: np.ndarray
    X: np.ndarray
    Z: np.ndarray
    inside: np.ndarray
    points: np.ndarray
    shape: tuple

    @classmethod
    def of(cls, lo, hi, patch: int, cell: float) -> "Rasters":
        nx, nz = (int(v) for v in np.ceil((hi - lo) / cell))
        h = patch // 2
        xs = lo[0] + (np.arange(-h, nx + h) + 0.5) * cell
        zs = lo[1] + (np.arange(-h, nz + h) + 0.5) * cell
        X, Z = np.meshgrid(xs, zs)                                 # (nz + 2h, nx + 2h)
        inside = (X > lo[0]) & (X < hi[0]) & (Z > lo[1]) & (Z < hi[1])
        pts = np.column_stack([X[inside], np.full(int(inside.sum()), LIGHT_HEIGHT), Z[inside]])
        for v in (xs, zs, X, Z, inside, pts):
            v.setflags(write=False)
        return cls(xs, zs, X, Z, inside, pts, (nx, nz))


_RASTERS: "dict[tuple, Rasters]" = {}
MAX_RASTERS = 32
"""Raster grids kept (one per world size, patch and cell; oldest dropped first)."""


def rasters_of(lo, hi, patch: int, cell: float) -> Rasters:
    """The :class:`Rasters` of a world rectangle, patch and cell (built once)."""
    key = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]), int(patch), float(cell))
    r = _RASTERS.get(key)
    if r is None:
        r = _RASTERS[key] = Rasters.of(lo, hi, patch, cell)
        while len(_RASTERS) > MAX_RASTERS:
            del _RASTERS[next(iter(_RASTERS))]
    return r


def boxes_cover(xs, zs, rect_min, rect_max) -> np.ndarray:
    """(len(zs), len(xs)) bool: which grid points (xs[c], zs[r]) lie in or on one of the
    floor rectangles rect_min[k]-rect_max[k]: the per-box comparisons, as one product
    of each box's row and column masks."""
    a, b = np.asarray(rect_min, float).reshape(-1, 2), np.asarray(rect_max, float).reshape(-1, 2)
    cols = (xs[None, :] >= a[:, :1]) & (xs[None, :] <= b[:, :1])     # (B, nx)
    rows = (zs[None, :] >= a[:, 1:]) & (zs[None, :] <= b[:, 1:])     # (B, nz)
    return (rows.T.astype(np.float32) @ cols.astype(np.float32)) > 0.0


class Observer:
    """Per-arena static rasters and the batched observation function.

    ``shared``: the raster grid from :func:`rasters_of` (kept per world size), the
    boxes' occupancy in one product and the lamps' light at the inside cells only (the
    outside is 0 either way); else everything built for this arena cell by cell, as
    before (``bench/level_build.py``'s old way). The same rasters, bit for bit
    (``tests/test_observer_build.py``).
    """

    def __init__(self, arena, patch: int = 9, cell: float = 0.5, shared: bool = True):
        if patch < 1 or patch % 2 == 0:
            raise ValueError(f"patch must be an odd number of cells >= 1, got {patch}")
        if not cell > 0:
            raise ValueError(f"cell must be > 0 metres, got {cell}")
        level = arena.level
        self.arena, self.patch, self.cell = arena, int(patch), float(cell)
        self.lo = np.asarray(level.world_min, float)
        hi = np.asarray(level.world_max, float)
        self.extent = float(np.max(hi - self.lo))
        occ, light, lamp_light, self.shape = (self._rasters if shared else self._rasters_plain)(
            arena, hi)
        self.occ, self.light, self.lamp_light = occ, light, lamp_light
        self.exit_centre = (np.asarray(level.exit_min, float) + np.asarray(level.exit_max, float)) / 2
        self.switch_lamps = np.asarray(level.switch_lamps, np.int64)
        sw = np.zeros((len(level.lamps), 2))
        for k in self.switch_lamps:
            sw[k] = level.lamps[k].switch
        self.switch_xz, self.has_switch = sw, np.array([lp.switch is not None
                                                        for lp in level.lamps], bool)
        self._shape = np.array(self.shape, np.int64)
        h = patch // 2
        off = np.arange(patch) - h
        self.dz, self.dx = np.meshgrid(off, off, indexing="ij")    # (N, N)
        self.offsets = np.stack([self.dx * cell, self.dz * cell], -1).reshape(-1, 2)
        self._static = None

    def _rasters(self, arena, hi):
        """(occupancy, fixed lamps' light, switchable lamps' light, shape) on the shared grid."""
        from umbra.engine.occlusion import lit_exposure

        level, R = arena.level, rasters_of(self.lo, hi, self.patch, self.cell)
        occ = ~R.inside
        if len(arena.rect_min):
            occ |= boxes_cover(R.xs, R.zs, arena.rect_min, arena.rect_max)
        if len(arena.mesh_walls):
            occ |= arena.mesh_walls.covers(np.stack([R.X, R.Z], axis=-1))

        def lit(lights):   # the inside cells' light (a point's light is its own: no mixing)
            out = np.zeros(R.X.shape)
            if lights:
                out[R.inside] = lit_exposure(arena.occluders, lights, R.points)
            return out

        fixed = tuple(lamp.light for lamp in level.lamps if lamp.switch is None)
        lamp_light = [lit((level.lamps[k].light,)) for k in level.switch_lamps]
        return (occ.astype(np.float32), lit(fixed).astype(np.float32),
                np.stack(lamp_light or [np.zeros(R.X.shape)]).astype(np.float32), R.shape)

    def _rasters_plain(self, arena, hi):
        """:meth:`_rasters`, every grid built for this arena and every box compared on
        its own (the former construction)."""
        from umbra.engine.occlusion import lit_exposure

        level, cell, patch = arena.level, self.cell, self.patch
        nx, nz = (int(v) for v in np.ceil((hi - self.lo) / cell))
        h = patch // 2
        # Rasters padded by half a patch on every side, so a patch is a plain slice.
        xs = self.lo[0] + (np.arange(-h, nx + h) + 0.5) * cell
        zs = self.lo[1] + (np.arange(-h, nz + h) + 0.5) * cell
        X, Z = np.meshgrid(xs, zs)                                 # (nz + 2h, nx + 2h)
        inside = (X > self.lo[0]) & (X < hi[0]) & (Z > self.lo[1]) & (Z < hi[1])
        occ = ~inside
        for a, b in zip(arena.rect_min, arena.rect_max):
            occ |= (X >= a[0]) & (X <= b[0]) & (Z >= a[1]) & (Z <= b[1])
        occ |= arena.mesh_walls.covers(np.stack([X, Z], axis=-1))   # the meshes' polygons
        pts = np.column_stack([X.ravel(), np.full(X.size, LIGHT_HEIGHT), Z.ravel()])
        # Lamps without a switch are always lit: one raster. Each switchable lamp gets
        # its own, added per world while it is on.
        fixed = tuple(lamp.light for lamp in level.lamps if lamp.switch is None)
        light = np.asarray(lit_exposure(arena.occluders, fixed, pts), float).reshape(X.shape) \
            if fixed else np.zeros(X.shape)
        lamp_light = np.stack(
            [np.where(inside, np.asarray(lit_exposure(arena.occluders, (level.lamps[k].light,),
                                                      pts), float).reshape(X.shape), 0.0)
             for k in level.switch_lamps] or [np.zeros(X.shape)]).astype(np.float32)
        return (occ.astype(np.float32), np.where(inside, light, 0.0).astype(np.float32),
                lamp_light, (nx, nz))

    def observe(self, b: WorldBatch) -> dict:
        """Observations of every world of ``b`` (leading axis B), in one compiled kernel
        (:func:`umbra.game.rl.jit_observe.observe_all`)."""
        return self._run(b, None, None, None, 0)[0]

    def step(self, before: WorldBatch, after: WorldBatch, cfg: Reward, dt: float, stepped,
             max_steps: int, lamps=None):
        """(observations of ``after``, reward (B,), terminated (B,), truncated (B,)) of
        the step ``before -> after`` in one kernel call: :meth:`observe` and
        :func:`step_outcome`'s numbers. ``lamps``: ``(lit (B,), apex, axis (B, G, 3))``,
        the guards' lamps the step placed in the worlds ``lit`` marks
        (:func:`umbra.game.world.compiled.step.step_batch_lights`), used as they are
        (the same numbers; the others are placed again)."""
        return self._run(after, before, cfg, np.asarray(stepped, bool), max_steps, dt, lamps)

    def _run(self, b: WorldBatch, before, cfg, stepped, max_steps: int, dt: float = 0.0,
             lamps=None):
        from umbra.game.rl.jit_observe import observe_all_range

        obs, r, term, trunc, lamps = buffers(len(b), self.arena.n_guards, self.patch,
                                             len(self.has_switch), lamps)
        score = before is not None
        # The range form over every world (observe_all's own wrapper measured slower).
        observe_all_range(0, len(b), b.player_pos, b.player_vel, b.guard_pos, b.guard_heading,
                          b.guard_state, b.guard_meter, b.guard_yaw, b.player_stance,
                          b.exposure, b.lamps_on, *self.static(), *lamps, score,
                          (before if score else b).status, b.status, b.frame,
                          stepped if score else _NO_STEP, int(max_steps),
                          cfg.terms if score else _NO_TERMS, float(dt), obs["player"],
                          obs["guards"], obs["patch"], obs["stance"], obs["exposure"],
                          obs["exit"], obs["lamps"], r, term, trunc)
        return obs, r, term, trunc

    def static(self) -> tuple:
        """``observe_all``'s 18 static arguments (built at the first call: the kernels'
        tables of the arena and this observer's rasters)."""
        if self._static is None:
            self._static = self._tables()
        return self._static

    def _tables(self) -> tuple:
        from umbra.game.world.compiled.tables import kernels_of

        K = kernels_of(self.arena)
        return (float(self.arena.tuning.alert_at), self.lo, self.cell, self._shape,
                self.patch // 2, LIGHT_HEIGHT, self.occ, self.light, K.constants(1.0), K.guards,
                K.cones, K.solids, K.n_lamps, self.exit_centre, self.switch_xz, self.has_switch,
                self.switch_lamps, self.lamp_light)

    def spaces(self, flat: bool = True):
        """(observation space, action space) of one world; ``flat``: the action space is
        a :class:`umbra.game.rl.spaces.FlatDict` (one-call ``sample()``), else
        gymnasium's ``Dict``."""
        from gymnasium import spaces

        from umbra.game.rl.spaces import FlatDict

        level, T = self.arena.level, self.arena.tuning
        G, N = self.arena.n_guards, self.patch
        lo, hi = np.asarray(level.world_min, np.float32), np.asarray(level.world_max, np.float32)
        v = np.float32(2.0 * max(T.walk_speed, T.sneak_speed, T.sprint_speed) + 1.0)
        f32 = np.float32
        ext = f32(self.extent + 1.0)
        # Exposure is ambient plus I * A * D per light with A, D <= 1: bounded by the sum.
        emax = f32(float(level.ambient) + sum(l.light.intensity for l in level.lamps)
                   + sum(g.light.intensity for g in level.guards) + 1.0)
        glo = np.tile(np.array([-ext, -ext, -1, -1, 0, 0], f32), (G, 1))
        ghi = np.tile(np.array([ext, ext, 1, 1, 3, 1], f32), (G, 1))
        L = len(level.lamps)
        llo = np.tile(np.array([0, -ext, -ext], f32), (L, 1)).reshape(L, 3)
        lhi = np.tile(np.array([1, ext, ext], f32), (L, 1)).reshape(L, 3)
        obs = spaces.Dict({
            "player": spaces.Box(np.array([lo[0], lo[1], -v, -v], f32),
                                 np.array([hi[0], hi[1], v, v], f32), dtype=f32),
            "stance": spaces.Discrete(3),
            "exposure": spaces.Box(0.0, emax, (1,), f32),
            "guards": spaces.Box(glo.reshape(G, 6), ghi.reshape(G, 6), dtype=f32),
            "exit": spaces.Box(-ext, ext, (2,), f32),
            "patch": spaces.Box(np.zeros((2, N, N), f32),
                                np.stack([np.ones((N, N), f32), np.full((N, N), emax, f32)]),
                                dtype=f32),
            "lamps": spaces.Box(llo, lhi, dtype=f32),
        })
        act = (FlatDict if flat else spaces.Dict)({"move": spaces.Box(-1.0, 1.0, (2,), f32), "stance": spaces.Discrete(3),
                           "use": spaces.Discrete(2)})
        return obs, act


def buffers(B: int, G: int, N: int, L: int, lamps=None):
    """The observation kernel's outputs for B worlds (the observation dict, reward,
    terminated, truncated) and ``lamps`` (None: no world's lamps placed yet)."""
    if lamps is None:
        lamps = (np.zeros(B, bool), np.empty((B, G, 3)), np.empty((B, G, 3)))
    obs = {"player": np.empty((B, 4), np.float32), "stance": np.empty(B, np.int64),
           "exposure": np.empty((B, 1), np.float32),
           "guards": np.empty((B, G, 6), np.float32),
           "patch": np.empty((B, 2, N, N), np.float32),
           "exit": np.empty((B, 2), np.float32), "lamps": np.empty((B, L, 3), np.float32)}
    return obs, np.empty(B), np.empty(B, bool), np.empty(B, bool), lamps


class MixedObserver:
    """:class:`Observer` for mixed batches (worlds on the levels of one
    :class:`~umbra.game.world.compiled.stack.LevelStack`): each slot's observer's static
    tables in padded per-slot arrays (:class:`~umbra.game.world.compiled.padded.Padded`),
    one kernel call for every world
    (:func:`umbra.game.rl.jit_observe.observe_mixed`), each world's numbers its own
    level's :class:`Observer`'s. A slot whose level changed is picked up at the next
    call. :meth:`spaces` are the stack's first level's (every level has the same)."""

    def __init__(self, stack, patch: int = 9, cell: float = 0.5):
        from umbra.game.world.compiled.padded import Padded

        self.stack, self.patch, self.cell = stack, int(patch), float(cell)
        first = observer_of(stack.first, patch, cell)
        self.first, self.n_lamps = first, len(first.has_switch)
        self._padded = Padded(first.static(), stack.capacity)
        self.statics = self._padded.tables
        self._versions = np.zeros(stack.capacity, np.int64)   # the stack's, when synced

    def spaces(self, flat: bool = True):
        """The first level's :meth:`Observer.spaces`."""
        return self.first.spaces(flat)

    def _sync(self, slots) -> None:
        """Bring the slots ``slots`` up to the stack's levels."""
        stale = slots[self._versions[slots] != self.stack.versions[slots]]
        if not len(stale):   # most steps: one comparison, no loop over the slots
            return
        arenas = self.stack.arenas
        for k in np.unique(stale).tolist():
            ob = observer_of(arenas[k], self.patch, self.cell)
            self._padded.put(k, ob.static())
            self._versions[k] = self.stack.versions[k]
        self.statics = self._padded.tables   # a new pool where a level was bigger

    def observe(self, b: WorldBatch) -> dict:
        """Observations of every world of the mixed batch ``b``."""
        return self._run(b, None, None, None, 0)[0]

    def step(self, before: WorldBatch, after: WorldBatch, cfg: Reward, dt: float, stepped,
             max_steps: int, lamps=None):
        """:meth:`Observer.step` for mixed batches."""
        return self._run(after, before, cfg, np.asarray(stepped, bool), max_steps, dt, lamps)

    def _run(self, b, before, cfg, stepped, max_steps: int, dt: float = 0.0, lamps=None):
        from umbra.game.rl.jit_observe import observe_mixed
        from umbra.game.world.compiled.threads import run_mixed

        mix = b.arena
        self._sync(mix.slots)
        obs, r, term, trunc, lamps = buffers(len(b), mix.n_guards, self.patch, self.n_lamps,
                                             lamps)
        score = before is not None
        run_mixed(observe_mixed, mix.runs, mix.slots, self.statics, b.player_pos, b.player_vel,
                  b.guard_pos, b.guard_heading, b.guard_state, b.guard_meter, b.guard_yaw,
                  b.player_stance, b.exposure, b.lamps_on, *lamps, score,
                  (before if score else b).status, b.status, b.frame,
                  stepped if score else _NO_STEP, int(max_steps),
                  cfg.terms if score else _NO_TERMS, float(dt), obs["player"],
                  obs["guards"], obs["patch"], obs["stance"], obs["exposure"], obs["exit"],
                  obs["lamps"], r, term, trunc, n=mix.stack.threads)
        return obs, r, term, trunc


def vector_seeds(seed, n: int) -> list:
    """Per-world seeds of a vector env's ``reset(seed=...)``: None for all, an int for
    the first world (the next ones count up from it, as Gymnasium's vector envs do), or
    a sequence of ``n``."""
    if seed is None:
        return [None] * n
    if isinstance(seed, (int, np.integer)):
        return [int(seed) + i for i in range(n)]
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"need {n} seeds, got {len(seeds)}")
    return seeds


def checked_rows(action, n: int | None = None) -> np.ndarray:
    """:func:`action_rows` of an action dict after checking its keys and shapes.

    Parameters
    ----------
    action : dict
        ``{"move": (2,), "stance": int, "use": int}`` for one world, or (n, 2), (n,)
        and (n,) for ``n`` (``use`` may be left out: not held).
    n : int, optional
        Number of worlds of a vector env (None: one env's action).

    Raises
    ------
    ValueError
        Naming the key: a missing or unknown key, a wrong shape, a bad value.
    """
    if n is None and type(action) is dict and len(action) in (2, 3):
        rows = _one_row(action)
        if rows is not None:
            return rows
    if not isinstance(action, dict) or set(action) - {"use"} != {"move", "stance"}:
        got = sorted(action) if isinstance(action, dict) else type(action).__name__
        raise ValueError(f"action must be a dict with keys 'move', 'stance' and 'use', got {got}")
    move, stance = np.asarray(action["move"]), np.asarray(action["stance"])
    want_m, want_s = ((2,), ()) if n is None else ((n, 2), (n,))
    if move.shape != want_m:
        raise ValueError(f"action 'move' must have shape {want_m}, got {move.shape}")
    if stance.shape != want_s and not (n is None and stance.shape == (1,)):
        raise ValueError(f"action 'stance' must have shape {want_s}, got {stance.shape}")
    use = np.asarray(action["use"]) if "use" in action else None
    if use is not None and use.shape != want_s and not (n is None and use.shape == (1,)):
        raise ValueError(f"action 'use' must have shape {want_s}, got {use.shape}")
    return action_rows(move, stance, use)


_INTS = (int, np.int64, np.int32)   # integer types _one_row takes without more checks


def _one_row(action) -> np.ndarray | None:
    """:func:`action_rows` of one well-formed action in plain Python (a step of one
    world is a few microseconds of numpy calls otherwise); None for anything unusual,
    which the general path then checks and reports."""
    try:
        move, stance, use = action["move"], action["stance"], action.get("use", 0)
    except KeyError:
        return None
    # A sample's own types (a float array and two integers): the fewest checks.
    if type(stance) in _INTS and type(use) in _INTS and type(move) is np.ndarray \
            and move.shape == (2,) and move.dtype.kind == "f":
        s, u = int(stance), int(use)
        mx, mz = move.tolist()
        if 0 <= s <= 2 and 0 <= u <= 1 and math.isfinite(mx) and math.isfinite(mz):
            return np.array([[min(max(mx, -1.0), 1.0), min(max(mz, -1.0), 1.0),
                              float(s == 2), float(s == 1), float(u)]])
        return None
    if isinstance(use, np.ndarray):
        if use.shape not in ((), (1,)):
            return None
        use = use.reshape(-1)[0]
    if isinstance(use, (bool, np.bool_)) or use not in (0, 1):
        return None
    if not (isinstance(move, np.ndarray) and move.shape == (2,) and move.dtype.kind == "f"):
        return None
    if isinstance(stance, np.ndarray):
        if stance.shape not in ((), (1,)):
            return None
        stance = stance.reshape(-1)[0]
    if isinstance(stance, (bool, np.bool_)) or stance not in (0, 1, 2):
        return None
    mx, mz = float(move[0]), float(move[1])
    if not (math.isfinite(mx) and math.isfinite(mz)):
        return None
    return np.array([[min(max(mx, -1.0), 1.0), min(max(mz, -1.0), 1.0),
                      float(stance == 2), float(stance == 1), float(use == 1)]])


def action_rows(move, stance, use=None) -> np.ndarray:
    """(B, 5) input rows ``[move_x, move_z, sprint, sneak, use]`` from actions (B, 2),
    (B,) and (B,) (``use`` None: not held)."""
    move = np.asarray(move, float).reshape(-1, 2)
    stance = np.asarray(stance).reshape(-1)
    if len(stance) != len(move):
        raise ValueError(f"{len(move)} moves but {len(stance)} stances")
    if not np.isfinite(move).all():
        raise ValueError("action 'move' must be finite")
    # Three comparisons, not np.isin (which sorts: a tenth of a step's time).
    if not ((stance == 0) | (stance == 1) | (stance == 2)).all():
        raise ValueError(f"action 'stance' must be 0 (walk), 1 (sneak) or 2 (sprint), got {stance}")
    out = np.empty((len(move), 5))
    out[:, :2] = np.minimum(np.maximum(move, -1.0), 1.0)   # np.clip's values, cheaper
    out[:, 2], out[:, 3] = stance == 2, stance == 1
    if use is None:
        out[:, 4] = 0.0
    else:
        use = np.asarray(use).reshape(-1)
        if len(use) != len(move) or not ((use == 0) | (use == 1)).all():
            raise ValueError(f"action 'use' must be 0 or 1 per world, got {use}")
        out[:, 4] = use
    return out


def step_outcome(before: WorldBatch, after: WorldBatch, cfg: Reward, dt: float, stepped,
                 max_steps: int):
    """(reward (B,) float64, terminated (B,), truncated (B,)) of the step ``before -> after``
    in one compiled loop (:func:`umbra.game.rl.jit_observe.finish`; the rewards are
    :func:`rewards`' bits)."""
    from umbra.game.rl.jit_observe import finish

    B = len(after)
    r, term, trunc = np.empty(B), np.empty(B, bool), np.empty(B, bool)
    finish(before.status, after.status, after.exposure, after.frame,
           np.asarray(stepped, bool), int(max_steps), cfg.terms, float(dt), r, term, trunc)
    return r, term, trunc


def rewards(before: WorldBatch, after: WorldBatch, cfg: Reward, dt: float, stepped) -> np.ndarray:
    """(B,) reward of the step ``before -> after`` (0 where a world did not step)."""
    r = cfg.time * dt + cfg.exposure * after.exposure * dt
    r = r + np.where(after.status == ESCAPED, cfg.escape, 0.0) + np.where(after.status == CAUGHT, cfg.caught, 0.0)
    return np.where(stepped & (before.status == PLAYING), r, 0.0)


_OBSERVERS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def observer_of(arena, patch: int = 9, cell: float = 0.5) -> Observer:
    """The arena's :class:`Observer` for this patch size and cell (built once)."""
    per = _OBSERVERS.setdefault(arena, {})
    key = (int(patch), float(cell))
    if key not in per:
        per[key] = Observer(arena, patch, cell)
    return per[key]

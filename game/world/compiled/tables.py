"""An arena's static data in the form the compiled kernels take: :class:`Kernels`.

Built once per arena (:func:`kernels_of`, weakly cached): tuples of contiguous arrays
and one record of scalars (:data:`umbra.game.world.compiled.common.CONSTANTS`), so a
kernel call passes a few dozen pointers. :class:`Walls` buckets the floor rectangles
the player collides with in a uniform grid; the lights' cone constants, the guards'
lamp constants and the occlusion grids (:class:`umbra.engine.broadphase.BoxGrid`) are
the reference rules' numbers (:mod:`umbra.game.world.lights`,
:mod:`umbra.game.world.detection`) precomputed.
"""

from __future__ import annotations

import os

import numpy as np

from umbra.engine.broadphase import BoxGrid
from umbra.game.world.arena import per_arena
from umbra.game.world.bodies import GUARD_SIZE
from umbra.game.world.compiled.common import CONSTANTS
from umbra.game.world.lights import HAND_REACH, LAMP_CLEARANCE, SWEEP_RAMP, level_solids
from umbra.game.world.player import MAX_SUBSTEPS

C = np.ascontiguousarray

CULL = os.environ.get("UMBRA_LIGHT_CULL", "1") != "0"
"""Whether arenas built from now on cull the lights at the player
(:func:`umbra.game.world.compiled.sight.light`): a static lamp is evaluated only where
:class:`LampCells` lists it, a guard's lamp is placed only near the player. The same
bits either way; ``UMBRA_LIGHT_CULL=0`` (or setting this before an arena's first step)
keeps the old loop over every light, which benchmarks compare against."""

MARGIN = 1e-3
"""Metres every culling bound is widened by, far above the rounding of the positions
and distances it is compared with (~1e-14 m), so a culled light is one whose cone and
range miss the player by at least that much."""


def grid_tuple(g: BoxGrid) -> tuple:
    """A BoxGrid as the kernels' tuple (dense grids get empty tables of the same types)."""
    if g.dense or len(g.box_min) == 0:
        z = np.zeros(1, np.int64)
        return (g.box_min, g.box_max, True, np.zeros(2), 1.0, np.ones(2, np.int64), z, z, z)
    return (g.box_min, g.box_max, False, C(g.origin, float), float(g.cell),
            C(g.shape, np.int64), g.start.astype(np.int64),
            g.count.astype(np.int64), g.boxes.astype(np.int64))


class Walls:
    """The floor rectangles the player collides with, bucketed in a uniform grid.

    Each cell lists (in index order, padded with a far-away dummy) the rectangles within
    ``reach`` of it, so a disc centre tests only those: every rectangle it could
    overlap is among them, in the same order, so the deepest overlap found (ties to the
    lowest index) is the one the full scan of :func:`umbra.game.world.player.push_out`
    finds. Few rectangles: no grid.
    """

    DENSE_BELOW = 16

    def __init__(self, arena):
        self.rmin, self.rmax = arena.rect_min, arena.rect_max
        R = len(self.rmin)
        self.grid = R >= self.DENSE_BELOW
        if not self.grid:
            return
        reach = arena.tuning.player_radius + 0.05
        lo = np.asarray(arena.level.world_min, float)
        hi = np.asarray(arena.level.world_max, float)
        cell = max(1.0, float(np.max(hi - lo)) / 256.0)
        shape = np.floor((hi - lo) / cell).astype(np.int64) + 1
        self.lo, self.cell, self.shape = lo, cell, shape
        x0, z0 = self.cell_of(self.rmin - reach)
        x1, z1 = self.cell_of(self.rmax + reach)
        lists = [[] for _ in range(int(shape[0] * shape[1]))]
        for r in range(R):   # once per level
            for cz in range(z0[r], z1[r] + 1):
                for cx in range(x0[r], x1[r] + 1):
                    lists[cz * shape[0] + cx].append(r)
        width = max(1, max(len(c) for c in lists))
        table = np.full((len(lists), width), R, np.int64)           # R: the dummy
        for c, rs in enumerate(lists):
            table[c, :len(rs)] = rs
        self.table = table
        far = np.full((1, 2), 1e9)
        self.pmin = np.vstack([self.rmin, far])
        self.pmax = np.vstack([self.rmax, far + 1.0])

    def cell_of(self, p):
        """Grid cell (column, row) of floor points ``p`` (..., 2), clamped to the grid."""
        i = np.floor((np.asarray(p, float) - self.lo) / self.cell).astype(np.int64)
        i = np.minimum(np.maximum(i, 0), self.shape - 1)
        return i[..., 0], i[..., 1]

    def as_tuple(self) -> tuple:
        """The kernels' ``walls`` tuple (a dense one carries dummy tables)."""
        if self.grid:
            t = (self.rmin, self.rmax, True, np.asarray(self.lo, float), float(self.cell),
                 np.asarray(self.shape, np.int64), self.table, self.pmin, self.pmax)
        else:
            t = (self.rmin, self.rmax, False, np.zeros(2), 1.0, np.ones(2, np.int64),
                 np.zeros((1, 1), np.int64), self.rmin, self.rmax)
        return tuple(C(v) if isinstance(v, np.ndarray) else v for v in t)


walls_of = per_arena(Walls)


def sector_bounds(pos, axis, outer, rng) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bounds of each light's lit region: the points within ``rng`` of the
    apex ``pos`` (L, 3) and within ``outer`` (rad) of its unit ``axis`` (L, 3), where
    :func:`umbra.game.world.compiled.sight.cone_` can be above zero. Along each axis
    e the farthest point is at the range, in the direction of the cone nearest e (at
    ``max(0, angle(axis, e) - outer)``), or the apex if every direction points away.
    Widened by :data:`MARGIN` (and the angle and range by a little) for rounding."""
    pos, axis = np.asarray(pos, float).reshape(-1, 3), np.asarray(axis, float).reshape(-1, 3)
    outer = np.asarray(outer, float).reshape(-1, 1) + 1e-6
    reach = (np.asarray(rng, float) * (1.0 + 1e-6) + 1e-6).reshape(-1, 1)
    up = np.arccos(np.clip(axis, -1.0, 1.0))               # angle to +e per axis
    down = np.pi - up                                     # ... and to -e
    hi = pos + reach * np.maximum(0.0, np.cos(np.maximum(0.0, up - outer)))
    lo = pos - reach * np.maximum(0.0, np.cos(np.maximum(0.0, down - outer)))
    return lo - MARGIN, hi + MARGIN


class LampCells:
    """Which static lamps can light the player where it stands: a grid over the floor
    whose cells list (in lamp order) the lamps whose lit region (:func:`sector_bounds`)
    overlaps the cell's column between the lowest and highest sample point.

    A lamp not listed for the player's cell adds exactly 0 at each sample point there
    (its cone or its range misses them), so the kernel skips it. Built once per arena;
    a player outside the grid (it covers the world and a metre around) tests every lamp.
    """

    MAX_CELLS = 1 << 16

    def __init__(self, level, T, lamps, heights):
        lo_w = np.asarray(level.world_min, float) - 1.0
        hi_w = np.asarray(level.world_max, float) + 1.0
        cell = max(1.0, float(np.sqrt(np.prod(hi_w - lo_w) / self.MAX_CELLS)))
        shape = np.floor((hi_w - lo_w) / cell).astype(np.int64) + 1
        self.origin, self.cell, self.shape = lo_w, cell, shape
        n_cells = int(shape[0] * shape[1])
        cells, ks = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)]
        if lamps:
            lo, hi = sector_bounds([l.position for l in lamps], [l.basis()[2] for l in lamps],
                                   [l.outer_angle for l in lamps], [l.range for l in lamps])
            y0, y1 = float(np.min(heights)), float(np.max(heights))
            c0 = np.clip(np.floor((lo[:, [0, 2]] - lo_w) / cell), 0, shape - 1).astype(np.int64)
            c1 = np.clip(np.floor((hi[:, [0, 2]] - lo_w) / cell), 0, shape - 1).astype(np.int64)
            # Lamps outside the sample points' heights light nothing there.
            for k in np.flatnonzero((hi[:, 1] >= y0) & (lo[:, 1] <= y1)).tolist():
                rows = np.arange(c0[k, 1], c1[k, 1] + 1)[:, None] * shape[0]
                cells.append((rows + np.arange(c0[k, 0], c1[k, 0] + 1)).ravel())
                ks.append(np.full(cells[-1].size, k, np.int64))
        cells, ks = np.concatenate(cells), np.concatenate(ks)
        # Each cell's lamps in lamp order: a stable sort of the (cell, lamp) pairs, made
        # lamp by lamp, by cell.
        order = np.argsort(cells, kind="stable")
        count = np.bincount(cells, minlength=n_cells).astype(np.int64)
        self.start = C(np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.int64))
        self.count = count
        self.lamps = C(ks[order] if len(ks) else np.zeros(1, np.int64))

    def as_tuple(self) -> tuple:
        """``(origin, cell, shape, start, count, lamps)`` for the kernel."""
        return (C(self.origin), self.cell, C(self.shape, np.int64), self.start, self.count,
                self.lamps)


def _arr(vals) -> np.ndarray:
    return np.array(vals, float).reshape(-1)


def guard_tables(level, T) -> tuple:
    """Per-guard lamp constants: sweep angle, period (1 where it does not sweep), whether
    it sweeps, phase, hand height, cos / -sin of the pitch, |-sin|, and the sample-point
    heights standing and sneaking."""
    gl = [g.light for g in level.guards]
    G = len(gl)
    pitch = _arr([l.pitch for l in gl])
    down = -np.sin(pitch)
    return tuple(C(v) for v in (
        _arr([l.sweep_angle for l in gl]),
        _arr([l.sweep_period if l.sweep_period > 0 else 1.0 for l in gl]),
        np.array([l.sweep_period > 0 and l.sweep_angle != 0 for l in gl], bool),
        0.37 * np.arange(G), _arr([l.height for l in gl]), np.cos(pitch), down, np.abs(down),
        np.array([0.0, 0.5 * T.player_height, T.player_height - 0.1]),
        np.array([0.0, 0.5 * T.sneak_height, 0.5 * T.sneak_height])))


def cone_tables(level) -> tuple:
    """Cone constants of every light, lamps first (the order of ``level_lights``):
    cos outer, smoothstep width (1 for a hard edge), hard, range, intensity; plus
    whether any edge is hard and the squared floor reach of each light."""
    lights = [lamp.light for lamp in level.lamps] + [g.light for g in level.guards]
    c = np.array([(l.outer_angle, l.inner_angle, l.range, l.intensity) for l in lights],
                 float).reshape(-1, 4)
    cos_outer = np.array([float(np.cos(v)) for v in c[:, 0]])
    cos_inner = np.array([float(np.cos(v)) for v in c[:, 1]])
    hard = cos_inner == cos_outer
    edge = np.where(hard, 1.0, cos_inner - cos_outer)
    reach2 = (c[:, 2] * (1.0 + 1e-9) + 1e-9) ** 2
    return (C(cos_outer), C(edge), C(hard), C(c[:, 2]), C(c[:, 3])), bool(hard.any()), reach2


class Kernels:
    """An arena's static data in the form the kernels take."""

    def __init__(self, arena):
        level, T = arena.level, arena.tuning
        G = arena.n_guards
        # The boxes' rectangles, then the meshes' floor polygons (compiled.mesh_walls).
        self.walls = walls_of(arena).as_tuple() + (arena.mesh_walls.as_tuple(),)
        r = T.player_radius
        self.lo = np.asarray(level.world_min, float) + r
        self.hi = np.asarray(level.world_max, float) + (-r)
        self.route = arena.routes.kernel_tables()
        self.guard_speed = C(arena.guard_speed, float)
        self.guards = guard_tables(level, T)
        lamps = [lamp.light for lamp in level.lamps]
        self.n_lamps = len(lamps)
        self.cones, any_hard, reach2 = cone_tables(level)
        # Culling (CULL): the cells' lamp lists, and each guard's floor distance from
        # the player beyond which its lamp is not placed in the light stage: its light
        # cannot reach the player (the lamp is within HAND_REACH of the guard on the
        # floor) and the guard cannot sense the player (compiled.sight.look).
        self.cull = CULL
        self.lamp_cells = LampCells(level, T, lamps, np.concatenate(self.guards[8:10]))
        sense = max(T.view_distance, T.close_radius) * (1.0 + 1e-9) + 1e-9
        place = np.maximum(np.sqrt(reach2[len(lamps):]) + HAND_REACH, sense) + MARGIN
        self.culling = (self.lamp_cells.as_tuple(), C(place * place))
        self.lamps = (C(np.array([l.position for l in lamps], float).reshape(-1, 3)),
                      C(np.array([l.basis() for l in lamps], float).reshape(-1, 3, 3)), C(reach2))
        # Occlusion: the static boxes through a grid, the meshes through the occluders'
        # own ray caster (in Python), the arm pull-back against the level's solids.
        occ = arena.occluders
        self.occluders, self.has_mesh = occ, occ.has_mesh
        self.box_grid, self.solid_grid = BoxGrid(occ.box_min, occ.box_max), BoxGrid(*level_solids(level))
        self.boxes, self.solids = grid_tuple(self.box_grid), grid_tuple(self.solid_grid)
        half = np.array([GUARD_SIZE[0] / 2, 0.0, GUARD_SIZE[2] / 2])
        self.body_lo, self.body_hi = C(-half), C(half + np.array([0.0, GUARD_SIZE[1], 0.0]))
        outer = _arr([g.light.outer_angle for g in level.guards])
        self.cos_view = C(np.cos(np.minimum(outer + np.radians(T.peripheral_margin), np.pi)))
        self.visibility = np.array([T.walk_visibility, T.sneak_visibility, T.sprint_visibility])
        self.exit_lo = np.asarray(level.exit_min, float)
        self.exit_hi = np.asarray(level.exit_max, float)
        self.eye_h = float(T.guard_eye_height)
        self._base = dict(
            radius=r, walk_speed=T.walk_speed, sneak_speed=T.sneak_speed,
            sprint_speed=T.sprint_speed, turn_stop=np.radians(T.guard_turn_stop),
            investigate_speed=T.investigate_speed, hand_reach=HAND_REACH, eye_h=self.eye_h,
            clearance=LAMP_CLEARANCE, ambient=float(level.ambient),
            # The farthest floor distance at which a guard can perceive the player at all.
            sense=max(T.view_distance, T.close_radius) * (1.0 + 1e-9) + 1e-9,
            view_distance=T.view_distance, close_radius=T.close_radius,
            see_threshold=T.see_threshold, falloff_distance=T.falloff_distance,
            fill_rate=T.fill_rate, suspicious_gain=T.suspicious_gain, decay_rate=T.decay_rate,
            alert_at=T.alert_at, suspicious_at=T.suspicious_at, noise_radius=T.noise_radius,
            suspicious_pause=T.suspicious_pause, search_time=T.search_time,
            max_substeps=MAX_SUBSTEPS, any_hard=any_hard, has_mesh=self.has_mesh)
        self._turn_rate = np.radians(T.guard_turn_rate)
        self._by_dt: dict[float, np.ndarray] = {}
        assert len(self.guards[0]) == G

    def constants(self, dt: float) -> np.ndarray:
        """The (1,) record of scalars for step length ``dt`` (built once per dt)."""
        cs = self._by_dt.get(dt)
        if cs is None:
            cs = np.zeros(1, CONSTANTS)
            for k, v in self._base.items():
                cs[k] = v
            cs["dt"], cs["turn_dt"] = dt, self._turn_rate * dt
            cs["ramp_lo"], cs["ramp_hi"] = -SWEEP_RAMP * dt, SWEEP_RAMP * dt
            self._by_dt[dt] = cs
        return cs


kernels_of = per_arena(Kernels)
"""The arena's :class:`Kernels` (built once per arena)."""

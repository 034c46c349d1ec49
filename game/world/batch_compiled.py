"""The compiled backend of :func:`umbra.game.world.batch.step_batch`: numba kernels plus glue.

The kernels (:mod:`umbra.game.world.jit_move`, :mod:`umbra.game.world.jit_sight`) do the per-tick
work over (world, guard, point); this module prepares an arena's static data once (:class:`Kernels`, tuples of
contiguous arrays and one record of scalars, so a kernel call passes a few dozen
pointers), allocates the next step's arrays, and runs in Python the parts that are
rare or not numeric: numpy's ``arctan2`` (see the kernels' docstring), mesh occlusion
(trimesh), and the per-guard events that draw random numbers or search paths
(:mod:`umbra.game.world.batch_events`, the same functions as the numpy backend's).
"""

from __future__ import annotations

import numpy as np

from umbra.game.world import jit_move, jit_sight
from umbra.game.world.arena import per_arena
from umbra.game.world.jit_common import CONSTANTS
from umbra.game.world.batch_events import _Events, new_paths, path_ends, paths_back
from umbra.game.world.batch_move import _walls
from umbra.game.world.batch_sight import sight_of
from umbra.game.world.batch_state import WorldBatch
from umbra.game.world.lights import HAND_REACH, LAMP_CLEARANCE
from umbra.game.world.player import MAX_SUBSTEPS


def _grid(g):
    """A BoxGrid as the kernels' tuple (dense grids get empty tables of the same types)."""
    if g.dense or len(g.box_min) == 0:
        z = np.zeros(1, np.int64)
        return (g.box_min, g.box_max, True, np.zeros(2), 1.0, np.ones(2, np.int64), z, z, z)
    return (g.box_min, g.box_max, False, np.ascontiguousarray(g.origin, float), float(g.cell),
            np.ascontiguousarray(g.shape, np.int64), g.start.astype(np.int64),
            g.count.astype(np.int64), g.boxes.astype(np.int64))


class Kernels:
    """An arena's static data in the form the kernels take."""

    def __init__(self, arena):
        level, T = arena.level, arena.tuning
        S = sight_of(arena)
        W = _walls(arena)
        G = arena.n_guards
        if W.grid:
            self.walls = (W.rmin, W.rmax, True, np.asarray(W.lo, float), float(W.cell),
                          np.asarray(W.shape, np.int64), W.table, W.pmin, W.pmax)
        else:
            self.walls = (W.rmin, W.rmax, False, np.zeros(2), 1.0, np.ones(2, np.int64),
                          np.zeros((1, 1), np.int64), W.rmin, W.rmax)
        self.walls = tuple(np.ascontiguousarray(v) if isinstance(v, np.ndarray) else v
                           for v in self.walls) + (arena.mesh_walls.as_tuple(),)
        r = T.player_radius
        self.lo = np.asarray(level.world_min, float) + r
        self.hi = np.asarray(level.world_max, float) + (-r)
        R = arena.routes
        K = R.cumlen.shape[1]
        C = np.ascontiguousarray
        self.route = (C(R.points), C(R.cumlen[:, :-1]), C(R._seglen), C(R._safe_seg),
                      C(R._seg_d.reshape(G, K - 1, 2)), C(R._seg_heading.reshape(G, K - 1)),
                      C(R._has_len), C(R._safe_len), C(R._has_seg))
        self.guard_speed = C(arena.guard_speed, float)
        self.guards = (S.sweep_angle, S.sweep_period, S.sweeps, S.phase, S.height, S.cp,
                       S.down, S._abs_down,
                       np.array([0.0, 0.5 * T.player_height, T.player_height - 0.1]),
                       np.array([0.0, 0.5 * T.sneak_height, 0.5 * T.sneak_height]))
        self.guards = tuple(C(v) for v in self.guards)
        self.lamps = (C(S.lamp_pos), C(S.lamp_basis), C(S._reach2))
        self.cones = (C(S._co[:, 0]), C(S._edge[:, 0]), C(S._hard[:, 0]), C(S._range[:, 0]),
                      C(S._intensity[:, 0]))
        self.boxes, self.solids = _grid(S.boxes), _grid(S.solids)
        self.body_lo, self.body_hi = C(S.body_lo), C(S.body_hi)
        self.cos_view = C(S.cos_view)
        self.visibility = np.array([T.walk_visibility, T.sneak_visibility, T.sprint_visibility])
        self.exit_lo = np.asarray(level.exit_min, float)
        self.exit_hi = np.asarray(level.exit_max, float)
        self.occluders, self.has_mesh = S.occluders, S.has_mesh
        self.n_lamps = S.n_lamps
        self._base = dict(
            radius=r, walk_speed=T.walk_speed, sneak_speed=T.sneak_speed,
            sprint_speed=T.sprint_speed, turn_stop=np.radians(T.guard_turn_stop),
            investigate_speed=T.investigate_speed, hand_reach=HAND_REACH, eye_h=S.eye_h,
            clearance=LAMP_CLEARANCE, ambient=S.ambient, sense=S._sense,
            view_distance=T.view_distance, close_radius=T.close_radius,
            see_threshold=T.see_threshold, falloff_distance=T.falloff_distance,
            fill_rate=T.fill_rate, suspicious_gain=T.suspicious_gain, decay_rate=T.decay_rate,
            alert_at=T.alert_at, suspicious_at=T.suspicious_at, noise_radius=T.noise_radius,
            suspicious_pause=T.suspicious_pause, search_time=T.search_time,
            max_substeps=MAX_SUBSTEPS, any_hard=S._any_hard, has_mesh=S.has_mesh)
        self._turn_rate = np.radians(T.guard_turn_rate)
        self._by_dt: dict[float, np.ndarray] = {}

    def constants(self, dt: float) -> np.ndarray:
        """The (1,) record of scalars for step length ``dt`` (built once per dt)."""
        cs = self._by_dt.get(dt)
        if cs is None:
            from umbra.game.world.batch import _SWEEP_RAMP
            cs = np.zeros(1, CONSTANTS)
            for k, v in self._base.items():
                cs[k] = v
            cs["dt"], cs["turn_dt"] = dt, self._turn_rate * dt
            cs["ramp_lo"], cs["ramp_hi"] = -_SWEEP_RAMP * dt, _SWEEP_RAMP * dt
            self._by_dt[dt] = cs
        return cs


kernels_of = per_arena(Kernels)


def _mesh_lights(K: Kernels, pend, points, apex, e):
    """Zero the point-light pairs ``pend`` marks whose segment a mesh blocks."""
    wb, lk, pk = np.nonzero(pend)
    Lm = K.n_lamps
    pos = np.empty((len(apex), Lm + apex.shape[1], 3))
    pos[:, :Lm], pos[:, Lm:] = K.lamps[0], apex
    blk = K.occluders._mesh_blocks(points[wb, pk], pos[wb, lk])
    e[wb[blk], lk[blk], pk[blk]] = 0.0


def _mesh_sight(K: Kernels, pend, gpos, points, los, eye_h):
    """Clear lines of sight ``pend`` marks that a mesh blocks."""
    wb, gk, pk = np.nonzero(pend)
    eyes = np.empty((len(wb), 3))
    eyes[:, 0], eyes[:, 1], eyes[:, 2] = gpos[wb, gk, 0], eye_h, gpos[wb, gk, 1]
    blk = K.occluders._mesh_blocks(eyes, points[wb, pk])
    los[wb[blk], gk[blk], pk[blk]] = False


def step_compiled(batch: WorldBatch, inp: np.ndarray, dt: float, playing: np.ndarray) -> WorldBatch:
    """:func:`umbra.game.world.batch.step_batch` on the compiled kernels (inputs already
    checked; ``playing`` (B,) the worlds to step)."""
    A = batch.arena
    K = kernels_of(A)
    cs = K.constants(dt)
    B, G = batch.guard_heading.shape
    L = K.n_lamps + G
    E = np.empty
    time = batch.time + dt
    ppos, pvel, stance, noise = E((B, 2)), E((B, 2)), E(B, np.int8), E(B, bool)
    gpos, heading, prog, timer = E((B, G, 2)), E((B, G)), E((B, G)), E((B, G))
    d_look, d_goal = E((B, G, 2)), E((B, G, 2))
    jit_move.advance(playing, inp, batch.player_pos, batch.guard_pos, batch.guard_heading,
                batch.guard_progress, batch.guard_state, batch.guard_timer,
                batch.guard_searching, batch.guard_pause, batch.guard_target, batch.path_pts,
                batch.path_len, batch.guard_wp, K.guard_speed, cs, K.lo, K.hi, K.walls, K.route,
                ppos, pvel, stance, noise, gpos, heading, prog, timer, d_look, d_goal)
    # numpy's arctan2, on the same (B, G, 2) differences the numpy backend takes it of.
    a_look = np.arctan2(d_look[..., 1], d_look[..., 0])
    a_goal = np.arctan2(d_goal[..., 1], d_goal[..., 0])
    pause, wp, ended = E((B, G)), E((B, G), np.int64), E((B, G), bool)
    any_ended = jit_move.walk(playing, batch.guard_state, batch.guard_pause, batch.guard_wp,
                         batch.path_pts, batch.path_len, K.guard_speed, cs, d_look, a_look,
                         d_goal, a_goal, gpos, heading, pause, wp, ended)
    ev = _Events(batch, batch.path_pts, batch.path_len)
    state, searching, target = batch.guard_state, batch.guard_searching, batch.guard_target
    if any_ended:
        state, pause, searching = path_ends(A, ev, ended, state, pause, searching, target, gpos)

    sweep, yaw, apex, axis = E((B, G)), E((B, G)), E((B, G, 3)), E((B, G, 3))
    # The pending-mesh masks are read for every world (np.nonzero): zeros where a world
    # does not play, or garbage would send uninitialised segments to the mesh test.
    points, e, pend = E((B, 3, 3)), E((B, L, 3)), np.zeros((B, L, 3), bool)
    if jit_sight.light(playing, time, state, batch.guard_sweep, gpos, heading, ppos, stance, cs,
                 K.guards, K.lamps, K.cones, K.boxes, K.solids, K.body_lo, K.body_hi,
                 sweep, yaw, apex, axis, points, e, pend):
        _mesh_lights(K, pend, points, apex, e)
    ept, exposure = E((B, 3)), E(B)
    want, los, close_d, pend = E((B, G, 3), bool), E((B, G, 3), bool), E((B, G), bool), \
        np.zeros((B, G, 3), bool)
    if jit_sight.look(playing, gpos, ppos, points, e, apex, axis, K.cos_view, cs, K.boxes,
                K.body_lo, K.body_hi, ept, exposure, want, los, close_d, pend):
        _mesh_sight(K, pend, gpos, points, los, cs["eye_h"][0])

    target, searching = target.copy(), searching.copy()
    sees, heard, meter, new_state = E((B, G), bool), E((B, G), bool), E((B, G)), E((B, G), np.int8)
    # The event masks are read for every world: zeros where a world does not play.
    Z = np.zeros
    status, becomes, repath, give_up = E(B, np.int8), Z((B, G), bool), Z((B, G), bool), \
        Z((B, G), bool)
    any_b, any_r, any_g = jit_sight.decide(playing, batch.guard_state, state, batch.guard_meter, gpos,
                                     ppos, points, ept, want, los, close_d, stance, noise,
                                     K.visibility, target, timer, searching, pause, wp,
                                     K.exit_lo, K.exit_hi, cs, sees, heard, meter, new_state,
                                     status, becomes, repath, give_up)
    if any_b:
        ev.clear(becomes)
    if any_r:
        wp = new_paths(A, ev, repath, gpos, target, wp)
    if any_g:
        prog, wp = paths_back(A, ev, give_up, gpos, prog, wp)

    new = WorldBatch.of(
        arena=A, seed=batch.seed, frame=batch.frame + 1, time=time, status=status,
        player_pos=ppos, player_vel=pvel, player_stance=stance, player_noise=noise,
        exposure=exposure, point_exposure=ept, guard_pos=gpos, guard_heading=heading,
        guard_progress=prog, guard_state=new_state, guard_meter=meter, guard_target=target,
        guard_timer=timer, guard_pause=pause, guard_sweep=sweep, guard_searching=searching,
        guard_yaw=yaw, guard_sees=sees, guard_heard=heard, guard_wp=wp,
        path_pts=ev.path_pts, path_len=ev.path_len, rng_state=ev.states())
    return new.select(playing, batch)

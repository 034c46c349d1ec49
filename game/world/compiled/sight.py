"""Compiled kernels of the step's lights, perception and state changes (numba).

Lights: :func:`light` places the guards' carried lamps and evaluates every light at the
player's sample points with boxes and bodies as occluders; :func:`expose` sums them.
Perception: :func:`look` finds which guards could see or touch the player and whether
their lines of sight are clear; :func:`sense` turns that into perception, meters and
hearing. Events: :func:`decide` makes the state changes and each world's status. Same
rules, same floating-point operations in the same order, as the reference step
(:mod:`umbra.game.world.reference`, :mod:`umbra.game.world.lights`,
:mod:`umbra.game.world.detection`); see :mod:`umbra.game.world.compiled.common` for how.

Mesh occluders stay in Python: :func:`light` and :func:`look` mark the segments that
boxes and bodies leave clear, the glue tests those against the meshes (trimesh), and
the next kernel carries on.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from umbra.game.world.compiled.common import (ALERT, INF, JIT, PATROL, RETURNING, STANCE_SNEAK,
                                   SUSPICIOUS, blocked_, clip_, first_entry_, max_, min_)

@njit(**JIT)
def cone_(p0, p1, p2, l0, l1, l2, R, k, cones, any_hard):
    """``I * A * D`` of light ``k`` at (l0, l1, l2) with frame ``R`` (3, 3) at one point
    (:func:`umbra.engine.cone.exposure`)."""
    co, edge, hard, rng, intensity = cones
    r0, r1, r2 = p0 - l0, p1 - l1, p2 - l2
    x0 = (R[0, 0] * r0 + R[0, 1] * r1) + R[0, 2] * r2
    x1 = (R[1, 0] * r0 + R[1, 1] * r1) + R[1, 2] * r2
    x2 = (R[2, 0] * r0 + R[2, 1] * r1) + R[2, 2] * r2
    d = np.sqrt((x0 * x0 + x1 * x1) + x2 * x2)
    cos_t = x2 / d if d > 0 else 1.0
    t = min_(max_((cos_t - co[k]) / edge[k], 0.0), 1.0)
    a = t * t * (3.0 - 2.0 * t)
    if any_hard and hard[k]:
        a = 1.0 if cos_t >= co[k] else 0.0
    r = d / rng[k]
    r2 = r * r
    w = min_(max_(1.0 - r2 * r2, 0.0), 1.0)
    return (intensity[k] * a) * (w * w / (d * d + 1.0))


@njit(**JIT)
def onb_(n0, n1, n2, R):
    """umbra.engine.cone's ``onb_`` (Duff et al. 2017) into R (3, 3), rows (u, v, n)."""
    s = 1.0 if n2 >= 0 else -1.0
    a = -1.0 / (s + n2)
    b = n0 * n1 * a
    R[0, 0], R[0, 1], R[0, 2] = 1.0 + s * n0 * n0 * a, s * b, -s * n0
    R[1, 0], R[1, 1], R[1, 2] = b, s + n1 * n1 * a, -n1
    R[2, 0], R[2, 1], R[2, 2] = n0, n1, n2


@njit(**JIT)
def guard_light_(b, g, gpos, heading, yaw, c, guards, solids, apex, axis, R):
    """Guard g's carried lamp in world b (:func:`umbra.game.world.lights.guard_spotlight`):
    apex and unit axis into ``apex[b, g]`` / ``axis[b, g]``, the light frame into R (3, 3)."""
    sweep_angle, sweep_period, sweeps, phase, height, cp, down, abs_down, hs_stand, hs_sneak = guards
    ang = heading[b, g] + yaw[b, g]
    dx, dz = cp[g] * np.cos(ang), cp[g] * np.sin(ang)
    # Spotlight's normalisation: scale by the largest component, then unit length.
    m = max_(max_(abs(dx), abs_down[g]), abs(dz))
    wx, wy, wz = dx / m, down[g] / m, dz / m
    n = np.sqrt((wx * wx + wy * wy) + wz * wz)
    axis[b, g, 0], axis[b, g, 1], axis[b, g, 2] = wx / n, wy / n, wz / n
    x, z = gpos[b, g, 0], gpos[b, g, 1]
    h0 = x + c.hand_reach * np.cos(heading[b, g])
    h1 = height[g]
    h2 = z + c.hand_reach * np.sin(heading[b, g])
    if len(solids[0]) == 0:
        apex[b, g, 0], apex[b, g, 1], apex[b, g, 2] = h0, h1, h2
    else:
        # held_lamp_positions: pull the lamp back along the arm from a box face.
        u = first_entry_(x, c.eye_h, z, h0, h1, h2, solids, True)
        v0, v1, v2 = h0 - x, h1 - c.eye_h, h2 - z
        length = np.sqrt((v0 * v0 + v1 * v1) + v2 * v2)
        back = c.clearance / max_(length, 1e-300) if length > 0 else 0.0
        t = min_(max_(u - back, 0.0), 1.0) if np.isfinite(u) else 1.0
        apex[b, g, 0], apex[b, g, 1], apex[b, g, 2] = x + t * v0, c.eye_h + t * v1, z + t * v2
    onb_(axis[b, g, 0], axis[b, g, 1], axis[b, g, 2], R)


@njit(**JIT)
def lamp_candidates_(x, z, cells, Lm):
    """The range of ``cells``' lamp list to test for a player at floor (x, z): its
    cell's lamps, or (-1, Lm) -- every lamp, by index -- where (x, z) is outside the
    grid."""
    origin, cell, shape, start, count, lst = cells
    i, j = np.floor((x - origin[0]) / cell), np.floor((z - origin[1]) / cell)
    if not (i >= 0 and j >= 0 and i < shape[0] and j < shape[1]):
        return -1, Lm
    k = int(j) * shape[0] + int(i)
    return start[k], start[k] + count[k]


@njit(**JIT)
def sweep_yaw_(b, g, state, sweep0, time, guards, c, sweep, yaw):
    """Guard ``g`` of world ``b``: its sweep ramped towards its state's amplitude and its
    lamp's yaw at ``time`` (one step of :func:`light`)."""
    sweep_angle, sweep_period, sweeps, phase = guards[0], guards[1], guards[2], guards[3]
    sg = state[b, g]
    tgt = 1.0 if (sg == PATROL or sg == RETURNING) else (0.5 if sg == SUSPICIOUS else 0.0)
    sweep[b, g] = sweep0[b, g] + min_(max_(tgt - sweep0[b, g], c.ramp_lo), c.ramp_hi)
    wave = sweep_angle[g] * np.sin(2 * np.pi * (time[b] / sweep_period[g] + phase[g]))
    yaw[b, g] = sweep[b, g] * (wave if sweeps[g] else 0.0)


@njit(**JIT)
def light_at_(b, l, lamps, apex, R, points, gpos, cones, boxes, body_lo, body_hi, c, e, pend):
    """Light ``l`` (static lamps first, then the guards' placed lamps: ``apex``, basis
    ``R`` (G, 3, 3)) at world ``b``'s three sample points, occluded by boxes and bodies,
    into ``e[b, l]``; a point it leaves lit in a level with meshes is marked in
    ``pend[b, l]`` for the mesh test. Returns whether any was marked."""
    lamp_pos, lamp_basis, reach2 = lamps
    Lm = len(lamp_pos)
    if l < Lm:
        q0, q1, q2, Rl = lamp_pos[l, 0], lamp_pos[l, 1], lamp_pos[l, 2], lamp_basis[l]
    else:
        q0, q1, q2, Rl = apex[b, l - Lm, 0], apex[b, l - Lm, 1], apex[b, l - Lm, 2], R[l - Lm]
    f0, f2 = points[b, 0, 0] - q0, points[b, 0, 2] - q2
    reach = f0 * f0 + f2 * f2 < reach2[l]
    any_pend = False
    for p in range(3):
        e[b, l, p] = 0.0
        pend[b, l, p] = False
        if not reach:
            continue
        v = cone_(points[b, p, 0], points[b, p, 1], points[b, p, 2], q0, q1, q2, Rl, l,
                  cones, c.any_hard)
        if v > 0 and blocked_(points[b, p, 0], points[b, p, 1], points[b, p, 2], q0, q1, q2,
                              gpos[b], l - Lm if l >= Lm else -1, boxes, body_lo, body_hi):
            v = 0.0
        e[b, l, p] = v
        if v > 0 and c.has_mesh:
            pend[b, l, p] = True
            any_pend = True
    return any_pend


@njit(**JIT)
def light(playing, time, state, sweep0, gpos, heading, ppos, stance, cs, guards, lamps,
          cones, boxes, solids, body_lo, body_hi,
          # outputs
          sweep, yaw, apex, axis, points, e, pend):
    """Guards' sweeps and carried lights, the player's sample points, and every light's
    contribution at them with boxes and bodies as occluders (``e`` (B, L, 3), lamps
    first); a pair that boxes and bodies leave lit is marked in ``pend`` for the mesh
    test when the level has meshes. Returns whether any pair is pending."""
    return light_range(0, heading.shape[0], 0, playing, time, state, sweep0, gpos, heading, ppos,
                       stance, cs, guards, lamps, cones, boxes, solids, body_lo, body_hi, sweep,
                       yaw, apex, axis, points, e, pend)


@njit(**JIT)
def light_range(b0, b1, ci, playing, time, state, sweep0, gpos, heading, ppos, stance, cs, guards,
                lamps, cones, boxes, solids, body_lo, body_hi,
                # outputs
                sweep, yaw, apex, axis, points, e, pend):
    """:func:`light` for worlds ``b0 .. b1 - 1`` with the constants ``cs[ci]``
    (the mixed batch's drivers, :mod:`umbra.game.world.compiled.mixed`)."""
    hs_stand, hs_sneak = guards[8], guards[9]
    Lm = len(lamps[0])
    c = cs[ci]
    B, G = heading.shape
    L = Lm + G
    R = np.empty((G, 3, 3))
    any_pend = False
    for b in range(b0, b1):
        if not playing[b]:
            continue
        for g in range(G):
            sweep_yaw_(b, g, state, sweep0, time, guards, c, sweep, yaw)
            guard_light_(b, g, gpos, heading, yaw, c, guards, solids, apex, axis, R[g])
        hs = hs_sneak if stance[b] == STANCE_SNEAK else hs_stand
        for p in range(3):
            points[b, p, 0], points[b, p, 1], points[b, p, 2] = ppos[b, 0], hs[p], ppos[b, 1]
        for l in range(L):
            if light_at_(b, l, lamps, apex, R, points, gpos, cones, boxes, body_lo, body_hi, c, e, pend):
                any_pend = True
    return any_pend


@njit(**JIT)
def light_culled(playing, time, state, sweep0, gpos, heading, ppos, stance, cs, guards, lamps,
                 cones, boxes, solids, body_lo, body_hi, culling,
                 # outputs
                 sweep, yaw, apex, axis, points, e, pend):
    """:func:`light` with the lights that cannot reach the player culled: they add
    their exact 0 untested (``culling``: the static lamps each floor cell lists,
    :class:`umbra.game.world.compiled.tables.LampCells`, and each guard's squared
    placing distance). Static lamps not listed for the player's cell are skipped; so
    are the lamps of guards farther than their placing distance, which are not placed
    either (``apex`` and ``axis`` NaN: no stage before the lamp rules reads them, and
    :func:`place_rest` places them for those). The same bits as :func:`light` in
    every output it writes (``tests/test_light_culling.py``)."""
    return light_culled_range(0, heading.shape[0], 0, playing, time, state, sweep0, gpos, heading,
                              ppos, stance, cs, guards, lamps, cones, boxes, solids, body_lo,
                              body_hi, culling, sweep, yaw, apex, axis, points, e, pend)


@njit(**JIT)
def light_culled_range(b0, b1, ci, playing, time, state, sweep0, gpos, heading, ppos, stance, cs,
                       guards, lamps, cones, boxes, solids, body_lo, body_hi, culling,
                       # outputs
                       sweep, yaw, apex, axis, points, e, pend):
    """:func:`light_culled` for worlds ``b0 .. b1 - 1`` with the constants ``cs[ci]``
    (the mixed batch's drivers, :mod:`umbra.game.world.compiled.mixed`)."""
    hs_stand, hs_sneak = guards[8], guards[9]
    Lm = len(lamps[0])
    cells, place2 = culling
    lst = cells[5]   # the cells' lamp lists, one after the other
    c = cs[ci]
    B, G = heading.shape
    R = np.empty((G, 3, 3))
    placed = np.empty(G, np.bool_)
    todo = np.empty(Lm + G, np.int64)   # the lights to test, in order
    any_pend = False
    for b in range(b0, b1):
        if not playing[b]:
            continue
        for g in range(G):
            sweep_yaw_(b, g, state, sweep0, time, guards, c, sweep, yaw)
            d0, d1 = gpos[b, g, 0] - ppos[b, 0], gpos[b, g, 1] - ppos[b, 1]
            placed[g] = d0 * d0 + d1 * d1 <= place2[g]
            if placed[g]:
                guard_light_(b, g, gpos, heading, yaw, c, guards, solids, apex, axis, R[g])
            else:
                for k in range(3):
                    apex[b, g, k] = axis[b, g, k] = np.nan
        hs = hs_sneak if stance[b] == STANCE_SNEAK else hs_stand
        for p in range(3):
            points[b, p, 0], points[b, p, 1], points[b, p, 2] = ppos[b, 0], hs[p], ppos[b, 1]
        n = 0
        k0, k1 = lamp_candidates_(ppos[b, 0], ppos[b, 1], cells, Lm)
        for k in range(max(k0, 0), k1):
            todo[n] = lst[k] if k0 >= 0 else k
            n += 1
        for g in range(G):
            if placed[g]:
                todo[n] = Lm + g
                n += 1
        for l in range(Lm + G):   # what the skipped lights add
            for p in range(3):
                e[b, l, p] = 0.0
                pend[b, l, p] = False
        for k in range(n):
            l = todo[k]
            if light_at_(b, l, lamps, apex, R, points, gpos, cones, boxes, body_lo, body_hi, c, e, pend):
                any_pend = True
    return any_pend


@njit(**JIT)
def place_rest(look, gpos, heading, yaw, cs, guards, solids,
               # in-out
               apex, axis):
    """Place the guards' lamps that :func:`light` left unplaced (NaN) in the worlds
    ``look`` marks, at the same poses and yaws: the lamp rules' view cones
    (:func:`umbra.game.world.compiled.lamps.notice`) read every calm guard's."""
    return place_rest_range(0, heading.shape[0], 0, look, gpos, heading, yaw, cs, guards, solids,
                            apex, axis)


@njit(**JIT)
def place_rest_range(b0, b1, ci, look, gpos, heading, yaw, cs, guards, solids,
                     # in-out
                     apex, axis):
    """:func:`place_rest` for worlds ``b0 .. b1 - 1`` with the constants ``cs[ci]``
    (the mixed batch's drivers, :mod:`umbra.game.world.compiled.mixed`)."""
    c = cs[ci]
    B, G = heading.shape
    R = np.empty((3, 3))
    for b in range(b0, b1):
        if not look[b]:
            continue
        for g in range(G):
            if np.isnan(apex[b, g, 0]):
                guard_light_(b, g, gpos, heading, yaw, c, guards, solids, apex, axis, R)


@njit(**JIT)
def expose(playing, e, cs,
           # outputs
           ept, exposure):
    """Each point's exposure (the lights of ``e`` (B, L, 3) summed in order, then the
    ambient added) and the light meter (the brightest point)."""
    return expose_range(0, e.shape[0], 0, playing, e, cs, ept, exposure)


@njit(**JIT)
def expose_range(b0, b1, ci, playing, e, cs,
                 # outputs
                 ept, exposure):
    """:func:`expose` for worlds ``b0 .. b1 - 1`` with the constants ``cs[ci]``
    (the mixed batch's drivers, :mod:`umbra.game.world.compiled.mixed`)."""
    c = cs[ci]
    B, L = e.shape[:2]
    for b in range(b0, b1):
        if not playing[b]:
            continue
        for p in range(3):
            if L == 0:
                ept[b, p] = c.ambient
            else:
                s = e[b, 0, p]
                for l in range(1, L):
                    s = s + e[b, l, p]
                ept[b, p] = c.ambient + s
        exposure[b] = max(ept[b, 0], max(ept[b, 1], ept[b, 2]))


@njit(**JIT)
def look(playing, gpos, ppos, points, ept, apex, axis, cos_view, cs, boxes, body_lo, body_hi,
         # outputs
         want, los, close_d, pend):
    """Which guards have the player in view cone, in range and lit, or within touch;
    their lines of sight (boxes and bodies; ``pend`` marks clear ones for the mesh
    test). Returns whether any line is pending."""
    return look_range(0, gpos.shape[0], 0, playing, gpos, ppos, points, ept, apex, axis, cos_view,
                      cs, boxes, body_lo, body_hi, want, los, close_d, pend)


@njit(**JIT)
def look_range(b0, b1, ci, playing, gpos, ppos, points, ept, apex, axis, cos_view, cs, boxes,
               body_lo, body_hi,
               # outputs
               want, los, close_d, pend):
    """:func:`look` for worlds ``b0 .. b1 - 1`` with the constants ``cs[ci]``
    (the mixed batch's drivers, :mod:`umbra.game.world.compiled.mixed`)."""
    c = cs[ci]
    B, G = gpos.shape[:2]
    any_pend = False
    for b in range(b0, b1):
        if not playing[b]:
            continue
        for g in range(G):
            f0, f1 = gpos[b, g, 0] - ppos[b, 0], gpos[b, g, 1] - ppos[b, 1]
            floor_d = np.sqrt(f0 ** 2 + f1 ** 2)
            close_d[b, g] = False
            for p in range(3):
                want[b, g, p] = los[b, g, p] = pend[b, g, p] = False
            if not floor_d <= c.sense:
                continue
            close_d[b, g] = floor_d <= c.close_radius
            e0, e1, e2 = gpos[b, g, 0], c.eye_h, gpos[b, g, 1]
            a0, a1, a2 = axis[b, g, 0], axis[b, g, 1], axis[b, g, 2]
            n = max_(np.sqrt((a0 ** 2 + a1 ** 2) + a2 ** 2), 1e-300)
            a0, a1, a2 = a0 / n, a1 / n, a2 / n
            for p in range(3):
                v0, v1, v2 = points[b, p, 0] - apex[b, g, 0], points[b, p, 1] - apex[b, g, 1], \
                    points[b, p, 2] - apex[b, g, 2]
                dist = np.sqrt((v0 ** 2 + v1 ** 2) + v2 ** 2)
                dot = (v0 * a0 + v2 * a2) + v1 * a1
                w0, w1, w2 = points[b, p, 0] - e0, points[b, p, 1] - e1, points[b, p, 2] - e2
                near = np.sqrt((w0 ** 2 + w1 ** 2) + w2 ** 2) <= c.view_distance
                want[b, g, p] = dot >= dist * cos_view[g] and near and ept[b, p] > c.see_threshold
                if want[b, g, p] or (p == 1 and close_d[b, g]):
                    clear = not blocked_(e0, e1, e2, points[b, p, 0], points[b, p, 1], points[b, p, 2],
                                         gpos[b], g, boxes, body_lo, body_hi)
                    los[b, g, p] = clear
                    if clear and c.has_mesh:
                        pend[b, g, p] = True
                        any_pend = True
    return any_pend


@njit(**JIT)
def sense(playing, state0, meter0, gpos, ppos, points, ept, want, los, close_d, stance, noise,
          visibility, cs,
          # outputs
          sees, heard, meter):
    """Perception (sight of a lit point, or touch), meters (with the suspicion of the
    step's start) and hearing (a heard guard's meter jumps to ``suspicious_at``)."""
    return sense_range(0, state0.shape[0], 0, playing, state0, meter0, gpos, ppos, points, ept,
                       want, los, close_d, stance, noise, visibility, cs, sees, heard, meter)


@njit(**JIT)
def sense_range(b0, b1, ci, playing, state0, meter0, gpos, ppos, points, ept, want, los, close_d,
                stance, noise, visibility, cs,
                # outputs
                sees, heard, meter):
    """:func:`sense` for worlds ``b0 .. b1 - 1`` with the constants ``cs[ci]``
    (the mixed batch's drivers, :mod:`umbra.game.world.compiled.mixed`)."""
    c = cs[ci]
    B, G = state0.shape
    for b in range(b0, b1):
        if not playing[b]:
            continue
        for g in range(G):
            e0, e1, e2 = gpos[b, g, 0], c.eye_h, gpos[b, g, 1]
            any_seen, e_seen = False, -INF
            for p in range(3):
                if want[b, g, p] and los[b, g, p]:
                    any_seen = True
                    e_seen = max_(e_seen, ept[b, p])
            close = close_d[b, g] and los[b, g, 1]
            q0, q1, q2 = e0 - points[b, 1, 0], e1 - points[b, 1, 1], e2 - points[b, 1, 2]
            d = np.sqrt((q0 ** 2 + q1 ** 2) + q2 ** 2)
            falloff = 1.0 / (1.0 + (d / c.falloff_distance) ** 2)
            term = min_(max_(e_seen - c.see_threshold, 0.0), 1.0) if any_seen else 0.0
            if close:
                term = 1.0
            per = any_seen or close
            rate = (c.fill_rate * visibility[stance[b]]) * term * falloff if per else 0.0
            sees[b, g] = per
            # detection.update_meters, with the suspicion of the step's start.
            susp0 = state0[b, g] == SUSPICIOUS
            gain = c.suspicious_gain if susp0 else 1.0
            drain = 0.0 if susp0 else c.decay_rate
            mt = meter0[b, g] + rate * gain * c.dt if per else meter0[b, g] - drain * c.dt
            mt = clip_(mt, 0.0, c.alert_at)
            hd = False
            if noise[b]:
                hd = np.hypot(gpos[b, g, 0] - ppos[b, 0], gpos[b, g, 1] - ppos[b, 1]) <= c.noise_radius
            heard[b, g] = hd
            if hd:
                mt = max_(mt, c.suspicious_at)
            meter[b, g] = mt


@njit(**JIT)
def decide(playing, state, ppos, sees, heard, meter, target, timer, searching, pause, wp,
           exit_lo, exit_hi, cs,
           # outputs
           new_state, status, becomes, repath, give_up):
    """The guards' state changes, then each world's status. ``target``, ``timer``,
    ``searching``, ``pause`` and ``wp`` are updated in place. Returns (any becomes, any
    repath, any give_up): the events the glue finishes (paths and random draws)."""
    return decide_range(0, state.shape[0], 0, playing, state, ppos, sees, heard, meter, target,
                        timer, searching, pause, wp, exit_lo, exit_hi, cs, new_state, status,
                        becomes, repath, give_up)


@njit(**JIT)
def decide_range(b0, b1, ci, playing, state, ppos, sees, heard, meter, target, timer, searching,
                 pause, wp, exit_lo, exit_hi, cs,
                 # outputs
                 new_state, status, becomes, repath, give_up):
    """:func:`decide` for worlds ``b0 .. b1 - 1`` with the constants ``cs[ci]``
    (the mixed batch's drivers, :mod:`umbra.game.world.compiled.mixed`)."""
    c = cs[ci]
    B, G = state.shape
    any_b = any_r = any_g = False
    for b in range(b0, b1):
        if not playing[b]:
            continue
        caught = False
        for g in range(G):
            mt, hd, sg = meter[b, g], heard[b, g], state[b, g]
            stim = (sees[b, g] or hd) and sg != ALERT
            bec = stim and (sg == PATROL or sg == RETURNING) and (mt >= c.suspicious_at or hd)
            ref = stim and (sg == SUSPICIOUS or bec)
            if ref:
                target[b, g, 0], target[b, g, 1] = ppos[b, 0], ppos[b, 1]
                timer[b, g] = 0.0
                searching[b, g] = False
            if bec:
                pause[b, g] = c.suspicious_pause
                wp[b, g] = 0
                sg = SUSPICIOUS
            becomes[b, g] = bec
            repath[b, g] = ref and not bec and sg == SUSPICIOUS and pause[b, g] <= 0
            give_up[b, g] = sg == SUSPICIOUS and timer[b, g] >= c.search_time
            if give_up[b, g]:
                sg = RETURNING
            if mt >= c.alert_at:
                sg = ALERT
            any_b |= bec
            any_r |= repath[b, g]
            any_g |= give_up[b, g]
            new_state[b, g] = sg
            caught |= sg == ALERT
        escaped = (ppos[b, 0] >= exit_lo[0] and ppos[b, 1] >= exit_lo[1]
                   and ppos[b, 0] <= exit_hi[0] and ppos[b, 1] <= exit_hi[1])
        status[b] = 2 if escaped else (1 if caught else 0)
    return any_b, any_r, any_g

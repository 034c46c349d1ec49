"""Compiled kernels of the batched step (numba): the numpy step's arithmetic, as loops.

:func:`game.world.batch.step_batch` with ``backend="compiled"`` runs these instead of its
numpy program. At one world a numpy step is ~300 calls on arrays of a handful of
elements, so nearly all of its time is per-call overhead; a loop compiled once per
process has none, and over many worlds it also skips the masked-out work that a
vectorised program has to compute and discard.

Every kernel repeats, per (world, guard, point), the numpy step's floating-point
operations in the same order, so the two backends give the same bits (the tests step
every shipped level both ways). Three rules keep that true:

* no ``fastmath`` (no reassociation, no fused multiply-add);
* numpy's tie rules, not Python's: ``np.maximum(a, b)`` returns ``b`` when ``a == b``
  (it matters for signed zeros) and ``np.clip`` with scalar bounds returns ``x`` at a
  bound, see :func:`_max`, :func:`_min`, :func:`_clip`;
* ``arctan2`` is not called here: numpy's differs from the C library's in the last bit
  for ~7 % of arguments, so the glue (:mod:`game.world.batch_compiled`) calls numpy's
  between two kernels on the same (B, G, 2) difference arrays the numpy step uses.

Mesh occluders (trimesh's ray caster) stay in Python: a kernel marks the segments that
boxes and bodies do not block, the glue tests those against the meshes, and the next
kernel carries on. Kernels skip worlds that are not playing; the glue keeps those worlds'
old rows (the numpy step's ``select``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from game.world.guards import ALERT, PATROL, RETURNING, SUSPICIOUS
from game.world.player import MAX_SUBSTEPS, STANCE_SNEAK, STANCE_SPRINT, STANCE_WALK

_JIT = dict(cache=True, nogil=True)
_INF = np.inf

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
    ("search_time", "f8"), ("any_hard", "b1"), ("has_mesh", "b1"),
])


# -- numpy's scalar rules ----------------------------------------------------------------
@njit(**_JIT)
def _max(a, b):
    """``np.maximum(a, b)`` for non-NaN scalars (``b`` on a tie)."""
    return a if a > b else b


@njit(**_JIT)
def _min(a, b):
    """``np.minimum(a, b)`` for non-NaN scalars (``b`` on a tie)."""
    return a if a < b else b


@njit(**_JIT)
def _clip(x, lo, hi):
    """``np.clip(x, lo, hi)`` with scalar bounds (``x`` itself at a bound)."""
    return lo if x < lo else (hi if x > hi else x)


@njit(**_JIT)
def _wrap(a):
    """:func:`game.world.guards.wrap_angle`."""
    return (a + np.pi) % (2 * np.pi) - np.pi


@njit(**_JIT)
def _turn(h, desired, max_step):
    """:func:`game.world.guards.turn_towards`: new heading and remaining error."""
    err = _wrap(desired - h)
    turn = _clip(err, -max_step, max_step)
    return _wrap(h + turn), abs(err - turn)


# -- segments against boxes --------------------------------------------------------------
@njit(**_JIT)
def _slab_axis(o, d, lo, hi):
    if d != 0:
        u1 = (lo - o) / d
        u2 = (hi - o) / d
        return _min(u1, u2), _max(u1, u2)
    if lo < o and o < hi:
        return -_INF, _INF
    return _INF, -_INF


@njit(**_JIT)
def _enter(a0, a1, a2, b0, b1, b2, n0, n1, n2, x0, x1, x2):
    """:func:`engine.broadphase.slab_enter` of one segment a -> b and one box [n, x]:
    ``(u_near, u_far)``."""
    l0, h0 = _slab_axis(a0, b0 - a0, n0, x0)
    l1, h1 = _slab_axis(a1, b1 - a1, n1, x1)
    l2, h2 = _slab_axis(a2, b2 - a2, n2, x2)
    return _max(_max(_max(l0, l1), l2), 0.0), _min(_min(_min(h0, h1), h2), 1.0)


@njit(**_JIT)
def _overlaps(lo0, lo1, lo2, hi0, hi1, hi2, n0, n1, n2, x0, x1, x2):
    """:func:`engine.broadphase.overlaps` (strict) of one segment's box and one box."""
    return (lo0 < x0 and hi0 > n0 and lo2 < x2 and hi2 > n2 and lo1 < x1 and hi1 > n1)


@njit(**_JIT)
def _grid_range(v0, v1, origin, cell, n):
    i0 = _min(_max(np.floor((v0 - origin) / cell), 0.0), n - 1.0)
    i1 = _min(_max(np.floor((v1 - origin) / cell), 0.0), n - 1.0)
    return int(i0), int(i1)


@njit(**_JIT)
def _first_entry(a0, a1, a2, b0, b1, b2, grid, want_first):
    """Smallest u at which segment a -> b enters one of ``grid``'s boxes (inf: none);
    with ``want_first`` False, 0.0 at the first box entered (a yes/no test).

    ``grid`` is (box_min, box_max, dense, origin, cell, shape, start, count, boxes) of an
    :class:`engine.broadphase.BoxGrid`: its candidate boxes, or all of them when dense.
    A box listed in several cells is tested more than once: min and any do not mind."""
    bmin, bmax, dense, origin, cell, shape, start, count, boxes = grid
    best = _INF
    if len(bmin) == 0:
        return best
    lo0, lo1, lo2 = _min(a0, b0), _min(a1, b1), _min(a2, b2)
    hi0, hi1, hi2 = _max(a0, b0), _max(a1, b1), _max(a2, b2)
    if dense:
        for j in range(len(bmin)):
            if _overlaps(lo0, lo1, lo2, hi0, hi1, hi2, bmin[j, 0], bmin[j, 1], bmin[j, 2],
                         bmax[j, 0], bmax[j, 1], bmax[j, 2]):
                un, uf = _enter(a0, a1, a2, b0, b1, b2, bmin[j, 0], bmin[j, 1], bmin[j, 2],
                                bmax[j, 0], bmax[j, 1], bmax[j, 2])
                if un < uf and un < best:
                    best = un
                    if not want_first:
                        return best
        return best
    x0, x1 = _grid_range(lo0, hi0, origin[0], cell, shape[0])
    z0, z1 = _grid_range(lo2, hi2, origin[1], cell, shape[1])
    for cz in range(z0, z1 + 1):
        for cx in range(x0, x1 + 1):
            c = cz * shape[0] + cx
            for k in range(start[c], start[c] + count[c]):
                j = boxes[k]
                if _overlaps(lo0, lo1, lo2, hi0, hi1, hi2, bmin[j, 0], bmin[j, 1], bmin[j, 2],
                             bmax[j, 0], bmax[j, 1], bmax[j, 2]):
                    un, uf = _enter(a0, a1, a2, b0, b1, b2, bmin[j, 0], bmin[j, 1], bmin[j, 2],
                                    bmax[j, 0], bmax[j, 1], bmax[j, 2])
                    if un < uf and un < best:
                        best = un
                        if not want_first:
                            return best
    return best


@njit(**_JIT)
def _blocked(a0, a1, a2, b0, b1, b2, gpos, skip, boxes, body_lo, body_hi):
    """:meth:`game.world.batch_sight.Sight.blocked` without meshes: static boxes, then
    the bodies of one world (``gpos`` (G, 2)) other than guard ``skip``."""
    if _first_entry(a0, a1, a2, b0, b1, b2, boxes, False) < _INF:
        return True
    lo0, lo1, lo2 = _min(a0, b0), _min(a1, b1), _min(a2, b2)
    hi0, hi1, hi2 = _max(a0, b0), _max(a1, b1), _max(a2, b2)
    for g in range(len(gpos)):
        if g == skip:
            continue
        n0, n1, n2 = gpos[g, 0] + body_lo[0], 0.0 + body_lo[1], gpos[g, 1] + body_lo[2]
        x0, x1, x2 = gpos[g, 0] + body_hi[0], 0.0 + body_hi[1], gpos[g, 1] + body_hi[2]
        if _overlaps(lo0, lo1, lo2, hi0, hi1, hi2, n0, n1, n2, x0, x1, x2):
            un, uf = _enter(a0, a1, a2, b0, b1, b2, n0, n1, n2, x0, x1, x2)
            if un < uf:
                return True
    return False


# -- the player ----------------------------------------------------------------------------
@njit(**_JIT)
def _push_out(p0, p1, radius, walls):
    """:func:`game.world.batch_move._push_out` for one disc centre."""
    rmin, rmax, grid, lo, cell, shape, table, pmin, pmax = walls
    if len(rmin) == 0:
        return p0, p1
    for _ in range(4):
        if grid:
            cx = int(_min(_max(np.floor((p0 - lo[0]) / cell), 0.0), shape[0] - 1.0))
            cz = int(_min(_max(np.floor((p1 - lo[1]) / cell), 0.0), shape[1] - 1.0))
            row = table[cz * shape[0] + cx]
            cmin, cmax, n = pmin, pmax, len(row)
        else:
            row = table[0]
            cmin, cmax, n = rmin, rmax, len(rmin)
        best, kb, d0b, d1b, distb = -_INF, -1, 0.0, 0.0, 0.0
        for kk in range(n):
            k = row[kk] if grid else kk
            c0 = _min(_max(p0, cmin[k, 0]), cmax[k, 0])
            c1 = _min(_max(p1, cmin[k, 1]), cmax[k, 1])
            d0, d1 = p0 - c0, p1 - c1
            dist = np.hypot(d0, d1)
            depth = radius - dist if dist > 0 else _INF
            if kb < 0 or depth > best:
                best, kb, d0b, d1b, distb = depth, k, d0, d1, dist
        if not best > 1e-12:
            break
        if distb > 0:
            p0, p1 = p0 + d0b / distb * best, p1 + d1b / distb * best
        else:
            # Centre inside the rectangle (spawned there): leave by the nearest side.
            g0, g1 = p0 - cmin[kb, 0], cmax[kb, 0] - p0
            g2, g3 = p1 - cmin[kb, 1], cmax[kb, 1] - p1
            side, gap = 0, g0
            if g1 < gap:
                side, gap = 1, g1
            if g2 < gap:
                side, gap = 2, g2
            if g3 < gap:
                side, gap = 3, g3
            sign = -1.0 if side % 2 == 0 else 1.0
            if side // 2 == 0:
                p0 = p0 + sign * (gap + radius)
            else:
                p1 = p1 + sign * (gap + radius)
    return p0, p1


@njit(**_JIT)
def _move_player(b, x, z, v0, v1, c, lo, hi, walls):
    """:func:`game.world.batch_move._move` for world ``b``'s disc: the new position."""
    dt, r = c.dt, c.radius
    dist = np.hypot(v0, v1) * dt
    sub = 0.5 * r
    if dist <= MAX_SUBSTEPS * sub:
        n = int(_max(1.0, np.ceil(dist / sub)))
    else:
        n = MAX_SUBSTEPS
    s0, s1 = v0 * (dt / n), v1 * (dt / n)
    if n == MAX_SUBSTEPS and dist > n * sub:
        f = n * sub / dist
        s0, s1 = s0 * f, s1 * f
    for _ in range(n):
        x, z = _push_out(_min(_max(x + s0, lo[0]), hi[0]), _min(_max(z + s1, lo[1]), hi[1]),
                         r, walls)
    return x, z


@njit(**_JIT)
def _route_segment(s, g, route):
    """:meth:`game.world.guards.RouteTable._segment` for guard ``g``."""
    points, cum0, seglen, safe_seg, seg_d, seg_heading, has_len, safe_len, has_seg = route
    K = points.shape[1]
    s = s % safe_len[g] if has_len[g] else 0.0
    i = 0
    if has_seg[g]:
        i = K - 2
        for j in range(K - 2, -1, -1):
            if cum0[g, j] <= s and seglen[g, j] > 0:
                i = j
                break
    return s, i


@njit(**_JIT)
def advance(playing, inp, ppos0, gpos0, heading0, prog0, state, timer0, searching,
            pause0, target, path_pts, path_len, wp, guard_speed, cs, lo, hi, walls, route,
            # outputs
            ppos, pvel, stance, noise, gpos, heading, prog, timer, d_look, d_goal):
    """The player moves; patrolling guards walk their routes; the look and goal vectors
    whose ``arctan2`` the glue takes next (step_batch's first part)."""
    c = cs[0]
    B, G = heading0.shape
    K = path_pts.shape[2]
    speeds = (c.walk_speed, c.sneak_speed, c.sprint_speed)
    points, cum0, seglen, safe_seg, seg_d, seg_heading, has_len, safe_len, has_seg = route
    for b in range(B):
        ppos[b, 0], ppos[b, 1] = ppos0[b, 0], ppos0[b, 1]
        for g in range(G):
            gpos[b, g, 0], gpos[b, g, 1] = gpos0[b, g, 0], gpos0[b, g, 1]
            heading[b, g], prog[b, g], timer[b, g] = heading0[b, g], prog0[b, g], timer0[b, g]
            d_look[b, g, 0] = d_look[b, g, 1] = d_goal[b, g, 0] = d_goal[b, g, 1] = 0.0
        if not playing[b]:
            continue   # its other rows are left as they are: the glue selects the old ones
        sneak, sprint = inp[b, 3] > 0.5, inp[b, 2] > 0.5
        st = STANCE_SNEAK if sneak else (STANCE_SPRINT if sprint else STANCE_WALK)
        m0, m1 = _min(_max(inp[b, 0], -1.0), 1.0), _min(_max(inp[b, 1], -1.0), 1.0)
        mn = np.hypot(m0, m1)
        if mn > 1.0:
            m0, m1 = m0 / mn, m1 / mn
        sp = speeds[st]
        w0, w1 = m0 * sp, m1 * sp
        x, z = _move_player(b, ppos0[b, 0], ppos0[b, 1], w0, w1, c, lo, hi, walls)
        ppos[b, 0], ppos[b, 1] = x, z
        pvel[b, 0], pvel[b, 1] = (x - ppos0[b, 0]) / c.dt, (z - ppos0[b, 1]) / c.dt
        stance[b] = st
        noise[b] = st == STANCE_SPRINT and np.hypot(pvel[b, 0], pvel[b, 1]) > 0.5 * c.walk_speed
        for g in range(G):
            sg = state[b, g]
            timer[b, g] = timer0[b, g] + (0.0 if (sg == SUSPICIOUS and not searching[b, g]) else c.dt)
            if sg == PATROL:
                _, i = _route_segment(prog0[b, g], g, route)
                new_h, err = _turn(heading0[b, g], seg_heading[g, i], c.turn_dt)
                p = prog0[b, g] + guard_speed[g] * c.dt if err <= c.turn_stop else prog0[b, g]
                s, i = _route_segment(p, g, route)
                frac = (s - cum0[g, i]) / safe_seg[g, i] if seglen[g, i] > 0 else 0.0
                f = _min(_max(frac, 0.0), 1.0)
                gpos[b, g, 0] = points[g, i, 0] + f * seg_d[g, i, 0]
                gpos[b, g, 1] = points[g, i, 1] + f * seg_d[g, i, 1]
                heading[b, g], prog[b, g] = new_h, p
            look0 = ppos[b, 0] if sg == ALERT else target[b, g, 0]
            look1 = ppos[b, 1] if sg == ALERT else target[b, g, 1]
            d_look[b, g, 0], d_look[b, g, 1] = look0 - gpos[b, g, 0], look1 - gpos[b, g, 1]
            if wp[b, g] < path_len[b, g]:
                k = min(wp[b, g], K - 1)
                goal0, goal1 = path_pts[b, g, k, 0], path_pts[b, g, k, 1]
            else:
                goal0, goal1 = gpos[b, g, 0], gpos[b, g, 1]
            d_goal[b, g, 0], d_goal[b, g, 1] = goal0 - gpos[b, g, 0], goal1 - gpos[b, g, 1]


@njit(**_JIT)
def walk(playing, state, pause0, wp0, path_pts, path_len, guard_speed, cs, d_look, a_look,
         d_goal, a_goal,
         # in-out (from advance) and outputs
         gpos, heading, pause, wp, ended):
    """Standing guards turn to their target, searching ones walk their grid paths;
    returns whether any guard reached the end of its path (step_batch's second part)."""
    c = cs[0]
    B, G = heading.shape
    K = path_pts.shape[2]
    any_ended = False
    for b in range(B):
        for g in range(G):
            pause[b, g], wp[b, g], ended[b, g] = pause0[b, g], wp0[b, g], False
        if not playing[b]:
            continue
        for g in range(G):
            sg = state[b, g]
            if (sg == SUSPICIOUS and pause0[b, g] > 0) or sg == ALERT:
                if np.hypot(d_look[b, g, 0], d_look[b, g, 1]) > 1e-6:
                    heading[b, g] = _turn(heading[b, g], a_look[b, g], c.turn_dt)[0]
            if sg == SUSPICIOUS:
                pause[b, g] = _max(pause0[b, g] - c.dt, 0.0)
            has_wp = wp0[b, g] < path_len[b, g]
            if (sg == RETURNING or (sg == SUSPICIOUS and pause[b, g] <= 0)) and has_wp:
                k = min(wp0[b, g], K - 1)
                goal0, goal1 = path_pts[b, g, k, 0], path_pts[b, g, k, 1]
                d0, d1 = d_goal[b, g, 0], d_goal[b, g, 1]
                dist = np.hypot(d0, d1)
                want = a_goal[b, g] if dist > 1e-9 else heading[b, g]
                new_h, err = _turn(heading[b, g], want, c.turn_dt)
                speed = c.investigate_speed if sg == SUSPICIOUS else guard_speed[g]
                adv = _min(speed * c.dt, dist) if err <= c.turn_stop else 0.0
                unit = dist if dist > 1e-9 else 1.0
                if dist - adv <= 1e-6:
                    gpos[b, g, 0], gpos[b, g, 1] = goal0, goal1
                    wp[b, g] += 1
                else:
                    gpos[b, g, 0] = gpos[b, g, 0] + adv * (d0 / unit)
                    gpos[b, g, 1] = gpos[b, g, 1] + adv * (d1 / unit)
                heading[b, g] = new_h
            ended[b, g] = wp[b, g] >= path_len[b, g] and (sg == SUSPICIOUS or sg == RETURNING)
            any_ended |= ended[b, g]
    return any_ended


# -- lights, exposure, perception -----------------------------------------------------------
@njit(**_JIT)
def _cone(p0, p1, p2, l0, l1, l2, R, k, cones, any_hard):
    """``I * A * D`` of light ``k`` at (l0, l1, l2) with frame ``R`` (3, 3) at one point
    (:meth:`game.world.batch_sight.Sight._cone`)."""
    co, edge, hard, rng, intensity = cones
    r0, r1, r2 = p0 - l0, p1 - l1, p2 - l2
    x0 = (R[0, 0] * r0 + R[0, 1] * r1) + R[0, 2] * r2
    x1 = (R[1, 0] * r0 + R[1, 1] * r1) + R[1, 2] * r2
    x2 = (R[2, 0] * r0 + R[2, 1] * r1) + R[2, 2] * r2
    d = np.sqrt((x0 * x0 + x1 * x1) + x2 * x2)
    cos_t = x2 / d if d > 0 else 1.0
    t = _min(_max((cos_t - co[k]) / edge[k], 0.0), 1.0)
    a = t * t * (3.0 - 2.0 * t)
    if any_hard and hard[k]:
        a = 1.0 if cos_t >= co[k] else 0.0
    r = d / rng[k]
    r2 = r * r
    w = _min(_max(1.0 - r2 * r2, 0.0), 1.0)
    return (intensity[k] * a) * (w * w / (d * d + 1.0))


@njit(**_JIT)
def _onb(n0, n1, n2, R):
    """engine.cone's ``_onb`` (Duff et al. 2017) into R (3, 3), rows (u, v, n)."""
    s = 1.0 if n2 >= 0 else -1.0
    a = -1.0 / (s + n2)
    b = n0 * n1 * a
    R[0, 0], R[0, 1], R[0, 2] = 1.0 + s * n0 * n0 * a, s * b, -s * n0
    R[1, 0], R[1, 1], R[1, 2] = b, s + n1 * n1 * a, -n1
    R[2, 0], R[2, 1], R[2, 2] = n0, n1, n2


@njit(**_JIT)
def light(playing, time, state, sweep0, gpos, heading, ppos, stance, cs, guards, lamps,
          cones, boxes, solids, body_lo, body_hi,
          # outputs
          sweep, yaw, apex, axis, points, e, pend):
    """Guards' sweeps and carried lights, the player's sample points, and every light's
    unoccluded-by-mesh contribution at them (``e`` (B, L, 3); a point-light pair that
    boxes and bodies do not block is marked in ``pend`` for the mesh test when the level
    has meshes). Returns whether any pair is pending."""
    sweep_angle, sweep_period, sweeps, phase, height, cp, down, abs_down, hs_stand, hs_sneak = guards
    lamp_pos, lamp_basis, reach2 = lamps
    c = cs[0]
    B, G = heading.shape
    Lm = len(lamp_pos)
    L = Lm + G
    R = np.empty((G, 3, 3))
    any_pend = False
    for b in range(B):
        if not playing[b]:
            continue
        for g in range(G):
            sg = state[b, g]
            tgt = 1.0 if (sg == PATROL or sg == RETURNING) else (0.5 if sg == SUSPICIOUS else 0.0)
            sweep[b, g] = sweep0[b, g] + _min(_max(tgt - sweep0[b, g], c.ramp_lo), c.ramp_hi)
            wave = sweep_angle[g] * np.sin(2 * np.pi * (time[b] / sweep_period[g] + phase[g]))
            yaw[b, g] = sweep[b, g] * (wave if sweeps[g] else 0.0)
            ang = heading[b, g] + yaw[b, g]
            dx, dz = cp[g] * np.cos(ang), cp[g] * np.sin(ang)
            m = _max(_max(abs(dx), abs_down[g]), abs(dz))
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
                u = _first_entry(x, c.eye_h, z, h0, h1, h2, solids, True)
                v0, v1, v2 = h0 - x, h1 - c.eye_h, h2 - z
                length = np.sqrt((v0 * v0 + v1 * v1) + v2 * v2)
                back = c.clearance / _max(length, 1e-300) if length > 0 else 0.0
                t = _min(_max(u - back, 0.0), 1.0) if np.isfinite(u) else 1.0
                apex[b, g, 0], apex[b, g, 1], apex[b, g, 2] = x + t * v0, c.eye_h + t * v1, z + t * v2
            _onb(axis[b, g, 0], axis[b, g, 1], axis[b, g, 2], R[g])
        hs = hs_sneak if stance[b] == STANCE_SNEAK else hs_stand
        for p in range(3):
            points[b, p, 0], points[b, p, 1], points[b, p, 2] = ppos[b, 0], hs[p], ppos[b, 1]
        for l in range(L):
            if l < Lm:
                q0, q1, q2, Rl = lamp_pos[l, 0], lamp_pos[l, 1], lamp_pos[l, 2], lamp_basis[l]
            else:
                q0, q1, q2, Rl = apex[b, l - Lm, 0], apex[b, l - Lm, 1], apex[b, l - Lm, 2], R[l - Lm]
            f0, f2 = points[b, 0, 0] - q0, points[b, 0, 2] - q2
            reach = f0 * f0 + f2 * f2 < reach2[l]
            for p in range(3):
                e[b, l, p] = 0.0
                pend[b, l, p] = False
                if not reach:
                    continue
                v = _cone(points[b, p, 0], points[b, p, 1], points[b, p, 2], q0, q1, q2, Rl, l,
                          cones, c.any_hard)
                if v > 0 and _blocked(points[b, p, 0], points[b, p, 1], points[b, p, 2], q0, q1, q2,
                                      gpos[b], l - Lm if l >= Lm else -1, boxes, body_lo, body_hi):
                    v = 0.0
                e[b, l, p] = v
                if v > 0 and c.has_mesh:
                    pend[b, l, p] = True
                    any_pend = True
    return any_pend


@njit(**_JIT)
def look(playing, gpos, ppos, points, e, apex, axis, cos_view, cs, boxes, body_lo, body_hi,
         # outputs
         ept, exposure, want, los, close_d, pend):
    """Each point's exposure (lights summed in order, ambient first); which guards have
    the player in view cone, in range and lit, or within touch; their lines of sight
    (boxes and bodies; ``pend`` marks clear ones for the mesh test). Returns whether any
    line is pending."""
    c = cs[0]
    B, G = gpos.shape[:2]
    L = e.shape[1]
    any_pend = False
    for b in range(B):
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
            n = _max(np.sqrt((a0 ** 2 + a1 ** 2) + a2 ** 2), 1e-300)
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
                    clear = not _blocked(e0, e1, e2, points[b, p, 0], points[b, p, 1], points[b, p, 2],
                                         gpos[b], g, boxes, body_lo, body_hi)
                    los[b, g, p] = clear
                    if clear and c.has_mesh:
                        pend[b, g, p] = True
                        any_pend = True
    return any_pend


@njit(**_JIT)
def decide(playing, state0, state, meter0, gpos, ppos, points, ept, want, los, close_d,
           stance, noise, visibility, target, timer, searching, pause, wp, exit_lo, exit_hi, cs,
           # outputs
           sees, heard, meter, new_state, status, becomes, repath, give_up):
    """Perception, meters, hearing and the guards' state changes, then each world's
    status. ``target``, ``timer``, ``searching``, ``pause`` and ``wp`` are updated in
    place. Returns (any becomes, any repath, any give_up): the events the glue finishes
    (paths and random draws)."""
    c = cs[0]
    B, G = state.shape
    any_b = any_r = any_g = False
    for b in range(B):
        if not playing[b]:
            continue
        caught = False
        for g in range(G):
            e0, e1, e2 = gpos[b, g, 0], c.eye_h, gpos[b, g, 1]
            any_seen, e_seen = False, -_INF
            for p in range(3):
                if want[b, g, p] and los[b, g, p]:
                    any_seen = True
                    e_seen = _max(e_seen, ept[b, p])
            close = close_d[b, g] and los[b, g, 1]
            q0, q1, q2 = e0 - points[b, 1, 0], e1 - points[b, 1, 1], e2 - points[b, 1, 2]
            d = np.sqrt((q0 ** 2 + q1 ** 2) + q2 ** 2)
            falloff = 1.0 / (1.0 + (d / c.falloff_distance) ** 2)
            term = _min(_max(e_seen - c.see_threshold, 0.0), 1.0) if any_seen else 0.0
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
            mt = _clip(mt, 0.0, c.alert_at)
            hd = False
            if noise[b]:
                hd = np.hypot(gpos[b, g, 0] - ppos[b, 0], gpos[b, g, 1] - ppos[b, 1]) <= c.noise_radius
            heard[b, g] = hd
            if hd:
                mt = _max(mt, c.suspicious_at)
            sg = state[b, g]
            stim = (per or hd) and sg != ALERT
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
            meter[b, g], new_state[b, g] = mt, sg
            caught |= sg == ALERT
        escaped = (ppos[b, 0] >= exit_lo[0] and ppos[b, 1] >= exit_lo[1]
                   and ppos[b, 0] <= exit_hi[0] and ppos[b, 1] <= exit_hi[1])
        status[b] = 2 if escaped else (1 if caught else 0)
    return any_b, any_r, any_g

"""Compiled kernels of the step's movement (numba): the player's disc and the guards' walks.

:func:`advance` moves the player (substeps, push-out of the boxes' floor rectangles through
the collision grid and of the meshes' floor polygons,
:mod:`umbra.game.world.compiled.mesh_walls`) and the patrolling guards along their routes,
and leaves the look and
goal vectors whose ``arctan2`` the glue takes; :func:`walk` turns standing guards and
walks searching and returning ones along their grid paths. Same operations, same order,
as the reference step (:mod:`umbra.game.world.player`, :mod:`umbra.game.world.reference`; see
:mod:`umbra.game.world.compiled.common` for the rules).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from umbra.game.world.compiled.common import (ALERT, INF, JIT, PATROL, RETURNING, STANCE_SNEAK,
                                   STANCE_SPRINT, STANCE_WALK, SUSPICIOUS, max_, min_, mod_,
                                   turn_)
from umbra.game.world.compiled.mesh_walls import deepest_mesh

@njit(**JIT)
def push_out_(p0, p1, radius, walls):
    """:func:`umbra.game.world.player.push_out` for one disc centre."""
    rmin, rmax, grid, lo, cell, shape, table, pmin, pmax, meshes = walls
    if len(rmin) == 0 and len(meshes[0]) == 0:
        return p0, p1
    for _ in range(4):
        if grid:
            cx = int(min_(max_(np.floor((p0 - lo[0]) / cell), 0.0), shape[0] - 1.0))
            cz = int(min_(max_(np.floor((p1 - lo[1]) / cell), 0.0), shape[1] - 1.0))
            row = table[cz * shape[0] + cx]
            cmin, cmax, n = pmin, pmax, len(row)
        else:
            row = table[0]
            cmin, cmax, n = rmin, rmax, len(rmin)
        best, kb, d0b, d1b, distb = -INF, -1, 0.0, 0.0, 0.0
        for kk in range(n):
            k = row[kk] if grid else kk
            c0 = min_(max_(p0, cmin[k, 0]), cmax[k, 0])
            c1 = min_(max_(p1, cmin[k, 1]), cmax[k, 1])
            d0, d1 = p0 - c0, p1 - c1
            dist = np.hypot(d0, d1)
            depth = radius - dist if dist > 0 else INF
            if kb < 0 or depth > best:
                best, kb, d0b, d1b, distb = depth, k, d0, d1, dist
        mesh_depth, q0, q1 = deepest_mesh(p0, p1, radius, meshes)
        if mesh_depth > best:   # the meshes' floor polygons (rectangles win ties)
            if not mesh_depth > 1e-12:
                break
            p0, p1 = p0 + q0, p1 + q1
            continue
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


@njit(**JIT)
def move_player_(b, x, z, v0, v1, c, lo, hi, walls):
    """:func:`umbra.game.world.player.move` for world ``b``'s disc: the new position."""
    dt, r = c.dt, c.radius
    dist = np.hypot(v0, v1) * dt
    sub = 0.5 * r
    if dist <= c.max_substeps * sub:
        n = int(max_(1.0, np.ceil(dist / sub)))
    else:
        n = c.max_substeps
    s0, s1 = v0 * (dt / n), v1 * (dt / n)
    if n == c.max_substeps and dist > n * sub:
        f = n * sub / dist
        s0, s1 = s0 * f, s1 * f
    for _ in range(n):
        x, z = push_out_(min_(max_(x + s0, lo[0]), hi[0]), min_(max_(z + s1, lo[1]), hi[1]),
                         r, walls)
    return x, z


@njit(**JIT)
def route_segment_(s, g, route):
    """:meth:`umbra.game.world.guards.RouteTable._segment` for guard ``g``."""
    points, cum0, seglen, safe_seg, seg_d, seg_heading, has_len, safe_len, has_seg = route
    K = points.shape[1]
    s = mod_(s, safe_len[g]) if has_len[g] else 0.0
    i = 0
    if has_seg[g]:
        i = K - 2
        for j in range(K - 2, -1, -1):
            if cum0[g, j] <= s and seglen[g, j] > 0:
                i = j
                break
    return s, i


@njit(**JIT)
def advance(playing, inp, ppos0, gpos0, heading0, prog0, state, timer0, searching,
            pause0, target, path_pts, path_len, wp, guard_speed, cs, lo, hi, walls, route,
            # outputs
            ppos, pvel, stance, noise, gpos, heading, prog, timer, d_look, d_goal):
    """The player moves; patrolling guards walk their routes; the look and goal vectors
    whose ``arctan2`` the glue takes next (step_batch's first part)."""
    return advance_range(0, heading0.shape[0], 0, playing, inp, ppos0, gpos0, heading0, prog0,
                         state, timer0, searching, pause0, target, path_pts, path_len, wp,
                         guard_speed, cs, lo, hi, walls, route, ppos, pvel, stance, noise, gpos,
                         heading, prog, timer, d_look, d_goal)


@njit(**JIT)
def advance_range(b0, b1, ci, playing, inp, ppos0, gpos0, heading0, prog0, state, timer0,
                  searching, pause0, target, path_pts, path_len, wp, guard_speed, cs, lo, hi,
                  walls, route,
                  # outputs
                  ppos, pvel, stance, noise, gpos, heading, prog, timer, d_look, d_goal):
    """:func:`advance` for worlds ``b0 .. b1 - 1`` with the constants ``cs[ci]``
    (the mixed batch's drivers, :mod:`umbra.game.world.compiled.mixed`)."""
    c = cs[ci]
    B, G = heading0.shape
    K = path_pts.shape[2]
    speeds = (c.walk_speed, c.sneak_speed, c.sprint_speed)
    points, cum0, seglen, safe_seg, seg_d, seg_heading, has_len, safe_len, has_seg = route
    for b in range(b0, b1):
        ppos[b, 0], ppos[b, 1] = ppos0[b, 0], ppos0[b, 1]
        for g in range(G):
            gpos[b, g, 0], gpos[b, g, 1] = gpos0[b, g, 0], gpos0[b, g, 1]
            heading[b, g], prog[b, g], timer[b, g] = heading0[b, g], prog0[b, g], timer0[b, g]
            d_look[b, g, 0] = d_look[b, g, 1] = d_goal[b, g, 0] = d_goal[b, g, 1] = 0.0
        if not playing[b]:
            continue   # its other rows are left as they are: the glue selects the old ones
        sneak, sprint = inp[b, 3] > 0.5, inp[b, 2] > 0.5
        st = STANCE_SNEAK if sneak else (STANCE_SPRINT if sprint else STANCE_WALK)
        m0, m1 = min_(max_(inp[b, 0], -1.0), 1.0), min_(max_(inp[b, 1], -1.0), 1.0)
        mn = np.hypot(m0, m1)
        if mn > 1.0:
            m0, m1 = m0 / mn, m1 / mn
        sp = speeds[st]
        w0, w1 = m0 * sp, m1 * sp
        x, z = move_player_(b, ppos0[b, 0], ppos0[b, 1], w0, w1, c, lo, hi, walls)
        ppos[b, 0], ppos[b, 1] = x, z
        pvel[b, 0], pvel[b, 1] = (x - ppos0[b, 0]) / c.dt, (z - ppos0[b, 1]) / c.dt
        stance[b] = st
        noise[b] = st == STANCE_SPRINT and np.hypot(pvel[b, 0], pvel[b, 1]) > 0.5 * c.walk_speed
        for g in range(G):
            sg = state[b, g]
            timer[b, g] = timer0[b, g] + (0.0 if (sg == SUSPICIOUS and not searching[b, g]) else c.dt)
            if sg == PATROL:
                _, i = route_segment_(prog0[b, g], g, route)
                new_h, err = turn_(heading0[b, g], seg_heading[g, i], c.turn_dt)
                p = prog0[b, g] + guard_speed[g] * c.dt if err <= c.turn_stop else prog0[b, g]
                s, i = route_segment_(p, g, route)
                frac = (s - cum0[g, i]) / safe_seg[g, i] if seglen[g, i] > 0 else 0.0
                f = min_(max_(frac, 0.0), 1.0)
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


@njit(**JIT)
def walk(playing, state, pause0, wp0, path_pts, path_len, guard_speed, cs, d_look, a_look,
         d_goal, a_goal,
         # in-out (from advance) and outputs
         gpos, heading, pause, wp, ended):
    """Standing guards turn to their target, searching ones walk their grid paths;
    returns whether any guard reached the end of its path with something to decide
    (``ended``, which :func:`umbra.game.world.compiled.events.path_ends` and
    :func:`~umbra.game.world.compiled.events.lamp_path_ends` handle in step_batch's second
    part)."""
    return walk_range(0, heading.shape[0], 0, playing, state, pause0, wp0, path_pts, path_len,
                      guard_speed, cs, d_look, a_look, d_goal, a_goal, gpos, heading, pause, wp,
                      ended)


@njit(**JIT)
def walk_range(b0, b1, ci, playing, state, pause0, wp0, path_pts, path_len, guard_speed, cs,
               d_look, a_look, d_goal, a_goal,
               # in-out (from advance) and outputs
               gpos, heading, pause, wp, ended):
    """:func:`walk` for worlds ``b0 .. b1 - 1`` with the constants ``cs[ci]``
    (the mixed batch's drivers, :mod:`umbra.game.world.compiled.mixed`)."""
    c = cs[ci]
    B, G = heading.shape
    K = path_pts.shape[2]
    any_ended = False
    for b in range(b0, b1):
        for g in range(G):
            pause[b, g], wp[b, g], ended[b, g] = pause0[b, g], wp0[b, g], False
        if not playing[b]:
            continue
        for g in range(G):
            sg = state[b, g]
            if (sg == SUSPICIOUS and pause0[b, g] > 0) or sg == ALERT:
                if np.hypot(d_look[b, g, 0], d_look[b, g, 1]) > 1e-6:
                    heading[b, g] = turn_(heading[b, g], a_look[b, g], c.turn_dt)[0]
            if sg == SUSPICIOUS:
                pause[b, g] = max_(pause0[b, g] - c.dt, 0.0)
            has_wp = wp0[b, g] < path_len[b, g]
            if (sg == RETURNING or (sg == SUSPICIOUS and pause[b, g] <= 0)) and has_wp:
                k = min(wp0[b, g], K - 1)
                goal0, goal1 = path_pts[b, g, k, 0], path_pts[b, g, k, 1]
                d0, d1 = d_goal[b, g, 0], d_goal[b, g, 1]
                dist = np.hypot(d0, d1)
                want = a_goal[b, g] if dist > 1e-9 else heading[b, g]
                new_h, err = turn_(heading[b, g], want, c.turn_dt)
                speed = c.investigate_speed if sg == SUSPICIOUS else guard_speed[g]
                adv = min_(speed * c.dt, dist) if err <= c.turn_stop else 0.0
                unit = dist if dist > 1e-9 else 1.0
                if dist - adv <= 1e-6:
                    gpos[b, g, 0], gpos[b, g, 1] = goal0, goal1
                    wp[b, g] += 1
                else:
                    gpos[b, g, 0] = gpos[b, g, 0] + adv * (d0 / unit)
                    gpos[b, g, 1] = gpos[b, g, 1] + adv * (d1 / unit)
                heading[b, g] = new_h
            # At the end of its path the index goes back to 0; only a
            # returning guard or a searching one done pausing has something to decide.
            if wp[b, g] >= path_len[b, g] and (sg == SUSPICIOUS or sg == RETURNING):
                wp[b, g] = 0
                if sg == RETURNING or pause[b, g] <= 0:
                    ended[b, g] = True
                    any_ended = True
    return any_ended

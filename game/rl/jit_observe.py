"""The observation of B worlds in one compiled kernel (numba), for
:meth:`umbra.game.rl.observe.Observer.observe`.

One loop (forty numpy calls per step cost more than the step itself at one
environment): the player's and guards' rows (computed in float64 and
rounded to float32 as numpy's assignments round), the patch's occupancy and static light
looked up in the padded rasters, and the guards' beams at the patch's cell centres
(:func:`umbra.game.world.compiled.sight.guard_light_` and ``cone_``, summed in guard order);
:func:`rest` the switchable lamps' light and the small rows; :func:`finish` the rest of an
environment's step: rewards and the end flags; :func:`observe_all` all three in one call
(an environment's step is one kernel call after the world's step).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from umbra.game.world.batch import CAUGHT, ESCAPED, PLAYING
from umbra.game.world.compiled.common import JIT
from umbra.game.world.compiled.common import max_, min_
from umbra.game.world.compiled.mixed import inlined
from umbra.game.world.compiled.padded import statics_at
from umbra.game.world.compiled.sight import cone_, guard_light_, onb_


@njit(**JIT)
def lit_(p0, p1, p2, l0, l1, l2, n0, n1, n2, co, reach):
    """False only where :func:`umbra.game.world.compiled.sight.cone_` of this light is
    exactly 0 at the point: behind the lamp, outside its outer cone, beyond its range.

    ``x2`` is ``cone_``'s own arithmetic (``n`` is the frame's last row, the axis, as
    scalars, not a view of the frame: a view costs a reference count per cell). Behind
    the lamp (x2 < 0) cos_t < 0 < the cosine of an outer angle under 90 degrees.
    Otherwise the squared tests need no square root or division, with a margin (1e-6,
    against rounding of about 1e-15) that keeps every point they drop outside: cos_t =
    x2 / d below ``co`` (the smoothstep's and a hard edge's 0), d above ``reach`` (the
    window's 0); a 0 factor makes the product 0.0.
    """
    r0, r1, r2 = p0 - l0, p1 - l1, p2 - l2
    x2 = (n0 * r0 + n1 * r1) + n2 * r2
    if co > 0.0 and x2 < 0.0:
        return False
    rr = (r0 * r0 + r1 * r1) + r2 * r2
    if rr > reach * reach * (1.0 + 1e-6):
        return False
    return not (co > 0.0 and x2 * x2 < co * co * rr * (1.0 - 1e-6))


@njit(**JIT)
def reaches_(cx, cy, cz, rho, l0, l1, l2, n0, n1, n2, co):
    """False only where a light's cone (apex l, unit axis n, outer cosine ``co``) misses
    the ball of radius ``rho`` about c: the angle from the axis to c is more than the
    cone's half angle plus the ball's angular radius (a margin of 1e-6 rad, against
    rounding of about 1e-15: no point the light reaches is left out)."""
    if co <= 0.0:
        return True
    d0, d1, d2 = cx - l0, cy - l1, cz - l2
    dist = np.sqrt((d0 * d0 + d1 * d1) + d2 * d2)
    if dist <= rho:
        return True
    cos_phi = min_(max_(((n0 * d0 + n1 * d1) + n2 * d2) / dist, -1.0), 1.0)
    return np.arccos(cos_phi) <= np.arccos(min_(co, 1.0)) + np.arcsin(rho / dist) + 1e-6


@njit(**JIT)
def beams_(b, i0, j0, lo, cell, half, light_h, apex, R, near, n_lamps, cones, any_hard, beam):
    """The beams of world b's guards marked ``near`` at the patch's cell centres into
    ``beam`` (N, N): each guard's :func:`umbra.game.world.compiled.sight.cone_` where
    :func:`lit_` allows, summed in guard order (0.0 + v is v for the v >= 0 here, so
    starting from 0 is the sum's first term)."""
    N = beam.shape[0]
    co, reach = cones[0], cones[3]
    beam[:, :] = 0.0
    for g in range(near.shape[0]):
        if not near[g]:
            continue
        l0, l1, l2 = apex[b, g, 0], apex[b, g, 1], apex[b, g, 2]
        n0, n1, n2 = R[g, 2, 0], R[g, 2, 1], R[g, 2, 2]
        k = n_lamps + g
        ck, rk, Rg = co[k], reach[k], R[g]
        for i in range(N):
            z = lo[1] + (((j0 + half + (i - half)) - half) + 0.5) * cell
            for j in range(N):
                x = lo[0] + (((i0 + half + (j - half)) - half) + 0.5) * cell
                if lit_(x, light_h, z, l0, l1, l2, n0, n1, n2, ck, rk):
                    beam[i, j] += cone_(x, light_h, z, l0, l1, l2, Rg, k, cones, any_hard)


@njit(**JIT)
def observe(ppos, pvel, gpos, heading, state, meter, yaw, alert_at, lo, cell, shape, half,
            light_h, occ, light, cs, guards, cones, solids, n_lamps, lit, apex, axis,
            # outputs
            player, grows, patch):
    """Fill ``player`` (B, 4), ``grows`` (B, G, 6) and ``patch`` (B, 2, N, N) (float32).

    ``apex`` and ``axis`` (B, G, 3) hold the guards' lamps of the worlds ``lit`` (B,)
    marks (the step just placed them at these poses:
    :func:`umbra.game.world.compiled.sight.light`, the same numbers; a lamp it left
    NaN, culled, counts as not placed); the other worlds' are placed here (:func:`~umbra.game.world.compiled.sight.guard_light_`, whose arm
    pull-back against the solids is most of an observation's cost) into the same arrays."""
    return observe_range(0, heading.shape[0], ppos, pvel, gpos, heading, state, meter, yaw,
                         alert_at, lo, cell, shape, half, light_h, occ, light, cs, guards, cones,
                         solids, n_lamps, lit, apex, axis, player, grows, patch)


@njit(**JIT)
def observe_range(b0, b1, ppos, pvel, gpos, heading, state, meter, yaw, alert_at, lo, cell, shape,
                  half, light_h, occ, light, cs, guards, cones, solids, n_lamps, lit, apex, axis,
                  # outputs
                  player, grows, patch):
    """:func:`observe` for worlds ``b0 .. b1 - 1`` (:func:`observe_mixed`)."""
    c = cs[0]
    B, G = heading.shape
    N = patch.shape[2]
    R = np.empty((G, 3, 3))
    beam = np.empty((N, N))
    near = np.empty(G, np.bool_)
    co, reach = cones[0], cones[3]   # outer cosines, ranges
    # More than half the patch's diagonal: no cell centre is farther from the centre cell's.
    spread = np.sqrt(2.0) * (half + 1.0) * cell
    for b in range(b0, b1):
        player[b, 0], player[b, 1] = ppos[b, 0], ppos[b, 1]
        player[b, 2], player[b, 3] = pvel[b, 0], pvel[b, 1]
        for g in range(G):
            grows[b, g, 0] = gpos[b, g, 0] - ppos[b, 0]
            grows[b, g, 1] = gpos[b, g, 1] - ppos[b, 1]
            grows[b, g, 2] = np.cos(heading[b, g])
            grows[b, g, 3] = np.sin(heading[b, g])
            grows[b, g, 4] = state[b, g]
            grows[b, g, 5] = meter[b, g] / alert_at
        i0 = int(min(max(np.floor((ppos[b, 0] - lo[0]) / cell), 0.0), shape[0] - 1.0))
        j0 = int(min(max(np.floor((ppos[b, 1] - lo[1]) / cell), 0.0), shape[1] - 1.0))
        cx = lo[0] + (i0 + 0.5) * cell
        cz = lo[1] + (j0 + 0.5) * cell
        for g in range(G):
            # A light reaches exactly 0 at its range (cone_'s window is 0 there, and a
            # sum of non-negative terms is unchanged by +0.0). A guard's lamp is on its
            # arm, within hand_reach of it on the floor plan, so a guard farther than
            # range + hand_reach + the patch's spread (1 % slack for rounding) from the
            # patch's centre adds nothing to any cell: skip its light and cones.
            ex, ez = gpos[b, g, 0] - cx, gpos[b, g, 1] - cz
            far = 1.01 * reach[n_lamps + g] + spread + c.hand_reach
            near[g] = ex * ex + ez * ez <= far * far
            if near[g]:
                # guard_light_'s frame of the axis the step placed (NaN: a lamp the
                # culled light stage left unplaced, placed here)
                if lit[b] and not np.isnan(apex[b, g, 0]):
                    onb_(axis[b, g, 0], axis[b, g, 1], axis[b, g, 2], R[g])
                else:
                    guard_light_(b, g, gpos, heading, yaw, c, guards, solids, apex, axis, R[g])
                # The patch's cell centres lie in a ball about its centre cell's (at
                # light_h) of radius `spread`: a cone that misses it lights none.
                near[g] = reaches_(cx, light_h, cz, spread, apex[b, g, 0], apex[b, g, 1],
                                   apex[b, g, 2], R[g, 2, 0], R[g, 2, 1], R[g, 2, 2],
                                   co[n_lamps + g])
        for i in range(N):
            row = j0 + half + (i - half)
            for j in range(N):
                patch[b, 0, i, j] = occ[row, i0 + half + (j - half)]
        beams_(b, i0, j0, lo, cell, half, light_h, apex, R, near, n_lamps, cones, c.any_hard,
               beam)
        for i in range(N):
            for j in range(N):
                base = np.float64(light[j0 + half + (i - half), i0 + half + (j - half)])
                patch[b, 1, i, j] = base + beam[i, j] if G else base


@njit(**JIT)
def rest(ppos, stance, exposure, lamps_on, lo, cell, shape, half, exit_c, switch_xz,
         has_switch, switch_lamps, lamp_light,
         # outputs
         patch, stance_o, expo_o, exit_o, lamps_o):
    """The rest of the observation of B worlds: each switchable lamp's light raster
    added to the patch's light channel while it is on (in lamp order, float32 sums as
    numpy's ``+=``), the stance, the meter, the way to the exit and the lamps' rows."""
    return rest_range(0, patch.shape[0], ppos, stance, exposure, lamps_on, lo, cell, shape, half,
                      exit_c, switch_xz, has_switch, switch_lamps, lamp_light, patch, stance_o,
                      expo_o, exit_o, lamps_o)


@njit(**JIT)
def rest_range(b0, b1, ppos, stance, exposure, lamps_on, lo, cell, shape, half, exit_c, switch_xz,
               has_switch, switch_lamps, lamp_light,
               # outputs
               patch, stance_o, expo_o, exit_o, lamps_o):
    """:func:`rest` for worlds ``b0 .. b1 - 1`` (:func:`observe_mixed`)."""
    N = patch.shape[2]
    for b in range(b0, b1):
        stance_o[b] = stance[b]
        expo_o[b, 0] = exposure[b]
        exit_o[b, 0] = exit_c[0] - ppos[b, 0]
        exit_o[b, 1] = exit_c[1] - ppos[b, 1]
        for k in range(lamps_o.shape[1]):
            lamps_o[b, k, 0] = 1.0 if lamps_on[b, k] else 0.0
            lamps_o[b, k, 1] = switch_xz[k, 0] - ppos[b, 0] if has_switch[k] else 0.0
            lamps_o[b, k, 2] = switch_xz[k, 1] - ppos[b, 1] if has_switch[k] else 0.0
        i0 = int(min(max(np.floor((ppos[b, 0] - lo[0]) / cell), 0.0), shape[0] - 1.0))
        j0 = int(min(max(np.floor((ppos[b, 1] - lo[1]) / cell), 0.0), shape[1] - 1.0))
        for s in range(len(switch_lamps)):
            if lamps_on[b, switch_lamps[s]]:
                for i in range(N):
                    for j in range(N):
                        patch[b, 1, i, j] += lamp_light[s, j0 + i, i0 + j]


@njit(**JIT)
def observe_all(ppos, pvel, gpos, heading, state, meter, yaw, stance, exposure, lamps_on,
                alert_at, lo, cell, shape, half, light_h, occ, light, cs, guards, cones,
                solids, n_lamps, exit_c, switch_xz, has_switch, switch_lamps, lamp_light,
                # the guards' lamps where the step placed them (lit (B,): which worlds)
                lit, apex, axis,
                # the step's outcome (score False: none, as after a reset)
                score, before_status, after_status, frame, stepped, max_steps, terms, dt,
                # outputs
                player, grows, patch, stance_o, expo_o, exit_o, lamps_o, r, terminated,
                truncated):
    """Everything an environment's step returns but its info, in one call:
    :func:`observe`, :func:`rest` and (``score``) :func:`finish`. ``apex`` and ``axis``
    (B, G, 3) are written for the worlds ``lit`` does not mark."""
    observe_all_range(0, ppos.shape[0], ppos, pvel, gpos, heading, state, meter, yaw, stance,
                      exposure, lamps_on, alert_at, lo, cell, shape, half, light_h, occ, light, cs,
                      guards, cones, solids, n_lamps, exit_c, switch_xz, has_switch, switch_lamps,
                      lamp_light, lit, apex, axis, score, before_status, after_status, frame,
                      stepped, max_steps, terms, dt, player, grows, patch, stance_o, expo_o,
                      exit_o, lamps_o, r, terminated, truncated)


@njit(**JIT)
def observe_all_range(b0, b1, ppos, pvel, gpos, heading, state, meter, yaw, stance, exposure,
                      lamps_on, alert_at, lo, cell, shape, half, light_h, occ, light, cs, guards,
                      cones, solids, n_lamps, exit_c, switch_xz, has_switch, switch_lamps,
                      lamp_light,
                      # the guards' lamps where the step placed them (lit (B,): which worlds)
                      lit, apex, axis,
                      # the step's outcome (score False: none, as after a reset)
                      score, before_status, after_status, frame, stepped, max_steps, terms, dt,
                      # outputs
                      player, grows, patch, stance_o, expo_o, exit_o, lamps_o, r, terminated,
                      truncated):
    """:func:`observe_all` for worlds ``b0 .. b1 - 1`` (:func:`observe_mixed`); its three
    parts inlined (:data:`finish_rows_`, :data:`observe_rows_`, :data:`rest_rows_`)."""
    if score:
        finish_rows_(b0, b1, before_status, after_status, exposure, frame, stepped, max_steps,
                     terms, dt, r, terminated, truncated)
    observe_rows_(b0, b1, ppos, pvel, gpos, heading, state, meter, yaw, alert_at, lo, cell, shape,
                  half, light_h, occ, light, cs, guards, cones, solids, n_lamps, lit, apex, axis,
                  player, grows, patch)
    rest_rows_(b0, b1, ppos, stance, exposure, lamps_on, lo, cell, shape, half, exit_c,
               switch_xz, has_switch, switch_lamps, lamp_light, patch, stance_o, expo_o, exit_o,
               lamps_o)


@njit(**JIT)
def finish(before_status, after_status, exposure, frame, stepped, max_steps, terms, dt,
           # outputs
           r, terminated, truncated):
    """Rewards, ``terminated`` and ``truncated`` of a step of B worlds in one loop:
    :func:`umbra.game.rl.observe.rewards`' numbers (same operations, same order, same
    bits) and the environments' end rules (a stepped world that stopped playing ends;
    one still playing at ``max_steps`` frames is truncated)."""
    return finish_range(0, before_status.shape[0], before_status, after_status, exposure, frame,
                        stepped, max_steps, terms, dt, r, terminated, truncated)


@njit(**JIT)
def finish_range(b0, b1, before_status, after_status, exposure, frame, stepped, max_steps, terms,
                 dt,
                 # outputs
                 r, terminated, truncated):
    """:func:`finish` for worlds ``b0 .. b1 - 1`` (:func:`observe_mixed`)."""
    escape, caught, per_s, per_exposure = terms[0], terms[1], terms[2], terms[3]
    for b in range(b0, b1):
        live = stepped[b] and before_status[b] == PLAYING
        v = per_s * dt + per_exposure * exposure[b] * dt
        v = v + (escape if after_status[b] == ESCAPED else 0.0) + \
            (caught if after_status[b] == CAUGHT else 0.0)
        r[b] = v if live else 0.0
        terminated[b] = stepped[b] and after_status[b] != PLAYING
        truncated[b] = stepped[b] and not terminated[b] and frame[b] >= max_steps


@njit(**JIT)
def observe_mixed(runs, slots, statics, ppos, pvel, gpos, heading, state, meter, yaw, stance,
                  exposure, lamps_on, lit, apex, axis, score, before_status, after_status,
                  frame, stepped, max_steps, terms, dt, player, grows, patch, stance_o,
                  expo_o, exit_o, lamps_o, r, terminated, truncated):
    """:func:`observe_all` for a batch of worlds on different levels, run by run
    (``runs`` (R + 1,) and ``slots`` (R,) as :mod:`umbra.game.world.compiled.mixed`
    takes them; ``statics``: each slot's 18 static arguments, padded
    (:class:`umbra.game.world.compiled.padded.Padded`'s ``tables``))."""
    for q in range(len(slots)):
        (alert_at, lo, cell, shape, half, light_h, occ, light, cs, guards, cones, solids,
         n_lamps, exit_c, switch_xz, has_switch, switch_lamps, lamp_light) = \
            statics_at(statics, slots[q])
        all_rows_(runs[q], runs[q + 1], ppos, pvel, gpos, heading, state, meter, yaw,
                  stance, exposure, lamps_on, alert_at, lo, cell, shape, half,
                  light_h, occ, light, cs, guards, cones, solids, n_lamps, exit_c,
                  switch_xz, has_switch, switch_lamps, lamp_light, lit, apex, axis,
                  score, before_status, after_status, frame, stepped, max_steps,
                  terms, dt, player, grows, patch, stance_o, expo_o, exit_o, lamps_o,
                  r, terminated,
                  truncated=truncated)   # a keyword: over 30 arguments (mixed.inlined)


# Inlined where they are called (umbra.game.world.compiled.mixed.inlined: the same
# functions, the same bits): a run of one world of a mixed batch (a new level every
# reset) would otherwise pay four calls of some thirty array arguments each beside its
# world's work, as much again as that work (256 one-world runs ~0.55 ms a call against
# ~0.08 ms for one run of the same worlds).
finish_rows_ = inlined(finish_range)
observe_rows_ = inlined(observe_range)
rest_rows_ = inlined(rest_range)
all_rows_ = inlined(observe_all_range)

"""The observation of B worlds in one compiled kernel (numba), for
:meth:`umbra.game.rl.observe.Observer.observe`.

One loop (forty numpy calls per step cost more than the step itself at one
environment): the player's and guards' rows (computed in float64 and
rounded to float32 as numpy's assignments round), the patch's occupancy and static light
looked up in the padded rasters, and the guards' beams at the patch's cell centres
(:func:`umbra.game.world.compiled.sight.guard_light_` and ``cone_``, summed in guard order).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from umbra.game.world.compiled.common import JIT
from umbra.game.world.compiled.sight import cone_, guard_light_


@njit(**JIT)
def observe(ppos, pvel, gpos, heading, state, meter, yaw, alert_at, lo, cell, shape, half,
            light_h, occ, light, cs, guards, cones, solids, n_lamps,
            # outputs
            player, grows, patch):
    """Fill ``player`` (B, 4), ``grows`` (B, G, 6) and ``patch`` (B, 2, N, N) (float32)."""
    c = cs[0]
    B, G = heading.shape
    N = patch.shape[2]
    apex, axis, R = np.empty((B, G, 3)), np.empty((B, G, 3)), np.empty((G, 3, 3))
    beam = np.empty((N, N))
    for b in range(B):
        player[b, 0], player[b, 1] = ppos[b, 0], ppos[b, 1]
        player[b, 2], player[b, 3] = pvel[b, 0], pvel[b, 1]
        for g in range(G):
            grows[b, g, 0] = gpos[b, g, 0] - ppos[b, 0]
            grows[b, g, 1] = gpos[b, g, 1] - ppos[b, 1]
            grows[b, g, 2] = np.cos(heading[b, g])
            grows[b, g, 3] = np.sin(heading[b, g])
            grows[b, g, 4] = state[b, g]
            grows[b, g, 5] = meter[b, g] / alert_at
            guard_light_(b, g, gpos, heading, yaw, c, guards, solids, apex, axis, R[g])
        i0 = int(min(max(np.floor((ppos[b, 0] - lo[0]) / cell), 0.0), shape[0] - 1.0))
        j0 = int(min(max(np.floor((ppos[b, 1] - lo[1]) / cell), 0.0), shape[1] - 1.0))
        for i in range(N):
            row = j0 + half + (i - half)
            for j in range(N):
                col = i0 + half + (j - half)
                patch[b, 0, i, j] = occ[row, col]
                x = lo[0] + ((col - half) + 0.5) * cell
                z = lo[1] + ((row - half) + 0.5) * cell
                s = 0.0
                for g in range(G):
                    v = cone_(x, light_h, z, apex[b, g, 0], apex[b, g, 1], apex[b, g, 2], R[g],
                              n_lamps + g, cones, c.any_hard)
                    s = v if g == 0 else s + v
                beam[i, j] = s
        for i in range(N):
            for j in range(N):
                base = np.float64(light[j0 + half + (i - half), i0 + half + (j - half)])
                patch[b, 1, i, j] = base + beam[i, j] if G else base

"""The observation kernel's culls (game/rl/jit_observe.py: guards far from the patch,
cells behind a lamp, outside its cone or beyond its range) change no bit of the patch's
light: the kernel against every guard's cone summed at every cell."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from umbra.game.rl.env import resolve
from umbra.game.rl.observe import LIGHT_HEIGHT, observer_of
from umbra.game.world.compiled.sight import cone_, guard_light_
from umbra.game.world.compiled.tables import kernels_of
from umbra.game.world.update import new_batch, step_batch


def _beams_uncut(ob, b):
    """Every guard's beam at every patch cell centre (cone_, summed in guard order)."""
    K = kernels_of(b.arena)
    c = K.constants(1.0)[0]
    B, G = b.guard_heading.shape
    N, h, cell = ob.patch, ob.patch // 2, ob.cell
    apex, axis, R = np.empty((B, G, 3)), np.empty((B, G, 3)), np.empty((G, 3, 3))
    out = np.zeros((B, N, N))
    for w in range(B):
        for g in range(G):
            guard_light_(w, g, b.guard_pos, b.guard_heading, b.guard_yaw, c, K.guards,
                         K.solids, apex, axis, R[g])
        ij = np.minimum(np.maximum(np.floor((b.player_pos[w] - ob.lo) / cell), 0.0),
                        np.array(ob.shape) - 1.0).astype(int)
        for i in range(N):
            for j in range(N):
                x = ob.lo[0] + ((ij[0] + j - h) + 0.5) * cell
                z = ob.lo[1] + ((ij[1] + i - h) + 0.5) * cell
                s = 0.0
                for g in range(G):
                    v = cone_(x, LIGHT_HEIGHT, z, *apex[w, g], R[g], K.n_lamps + g, K.cones,
                              c["any_hard"])
                    s = v if g == 0 else s + v
                out[w, i, j] = s
    return out


def test_culled_beams_equal_every_cone_at_every_cell():
    arena = resolve("warehouse")
    ob = observer_of(arena, 9, 0.5)
    b = new_batch(arena, list(range(24)))
    rng = np.random.default_rng(4)
    for _ in range(90):
        a = rng.uniform(-1, 1, (24, 2))
        b = step_batch(b, np.column_stack([a, np.zeros((24, 3))]))
    # Put each player beside a guard, at random offsets and headings, so that beams
    # cross the patch at every angle (and some miss it).
    g = rng.integers(0, arena.n_guards, 24)
    near = b.guard_pos[np.arange(24), g] + rng.uniform(-3, 3, (24, 2))
    b = replace(b, player_pos=near, guard_heading=rng.uniform(-np.pi, np.pi, b.guard_heading.shape))
    got = ob.observe(b)["patch"][:, 1]
    want = _beams_uncut(ob, b)
    assert (want > 0).mean() > 0.05 and (want == 0).mean() > 0.05   # lit and unlit cells
    # The kernel adds the beam to the padded static raster in float64, then rounds.
    h = ob.patch // 2
    ij = np.minimum(np.maximum(np.floor((b.player_pos - ob.lo) / ob.cell), 0.0),
                    np.array(ob.shape) - 1.0).astype(int)
    for w in range(24):
        static = ob.light[ij[w, 1]:ij[w, 1] + 2 * h + 1, ij[w, 0]:ij[w, 0] + 2 * h + 1]
        expect = (static.astype(np.float64) + want[w]).astype(np.float32)
        assert expect.tobytes() == got[w].tobytes(), w

"""The player's batched movement: sample points and disc-against-rectangles collision.

:func:`_move` is :func:`umbra.game.world.player.move` for B discs at once (substeps, push out
of the nearest rectangle); :class:`_Walls` buckets the level's floor rectangles in a
uniform grid so each disc tests only the rectangles near it, with the same answer as the
full scan. Used by :func:`umbra.game.world.batch.step_batch`.
"""

from __future__ import annotations

import numpy as np

from umbra.game.world.arena import per_arena
from umbra.game.world.player import MAX_SUBSTEPS, STANCE_SNEAK, move


def _sample_points(pos, stance, T) -> np.ndarray:
    """(B, 3, 3) sample points: feet, centre, head standing; feet, crouched centre and
    the centre again sneaking (:func:`umbra.game.world.player.sample_points`)."""
    B = len(pos)
    sneak = stance == STANCE_SNEAK
    hs = np.where(sneak[:, None], np.array([0.0, 0.5 * T.sneak_height, 0.5 * T.sneak_height]),
                  np.array([0.0, 0.5 * T.player_height, T.player_height - 0.1]))
    out = np.empty((B, 3, 3))
    out[:, :, 0] = pos[:, 0:1]
    out[:, :, 1] = hs
    out[:, :, 2] = pos[:, 1:2]
    return out


# -- the player -----------------------------------------------------------------------
class _Walls:
    """The floor rectangles the player collides with, bucketed in a uniform grid.

    Each cell lists (in index order, padded with a far-away dummy) the rectangles within
    ``reach`` of it, so a disc centre tests only those: every rectangle it could
    overlap is among them, in the same order, so the deepest overlap found (ties to the
    lowest index) is the one the full scan finds. Few rectangles: no grid.
    """

    DENSE_BELOW = 16

    def __init__(self, arena):
        self.rmin, self.rmax = arena.rect_min, arena.rect_max
        self.meshes = arena.mesh_walls
        self.world = (arena.level.world_min, arena.level.world_max)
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
        x0, z0 = self._cell(self.rmin - reach)
        x1, z1 = self._cell(self.rmax + reach)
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

    def _cell(self, p):
        i = np.floor((np.asarray(p, float) - self.lo) / self.cell).astype(np.int64)
        i = np.minimum(np.maximum(i, 0), self.shape - 1)
        return i[..., 0], i[..., 1]

    def near(self, p):
        """Rectangles (B, K, 2) min / max that a disc centred at p (B, 2) may overlap."""
        if not self.grid:
            return self.rmin[None], self.rmax[None]
        cx, cz = self._cell(p)
        idx = self.table[cz * self.shape[0] + cx]
        return self.pmin[idx], self.pmax[idx]


def _push_out(p, radius, walls: _Walls, iterations: int = 4):
    """:func:`umbra.game.world.player.push_out` for B disc centres (B, 2)."""
    if len(walls.rmin) == 0:
        return p
    B = len(p)
    rows = np.arange(B)
    live = np.ones(B, bool)
    for _ in range(iterations):
        rmin, rmax = walls.near(p)                              # (B or 1, K, 2)
        closest = np.minimum(np.maximum(p[:, None, :], rmin), rmax)
        delta = p[:, None, :] - closest
        dist = np.hypot(delta[..., 0], delta[..., 1])
        depth = np.where(dist > 0, radius - dist, np.inf)
        k = np.argmax(depth, axis=1)
        dk = depth[rows, k]
        live &= dk > 1e-12
        if not live.any():
            break
        dd, dist_k = delta[rows, k], dist[rows, k]
        out = dist_k > 0
        with np.errstate(invalid="ignore"):   # inf * 0 where the centre is inside
            pushed = p + dd / np.where(out, dist_k, 1.0)[:, None] * dk[:, None]
        # Centre inside the rectangle (spawned there): leave by the nearest side.
        lo, hi = np.broadcast_to(rmin, (B,) + rmin.shape[1:])[rows, k], \
            np.broadcast_to(rmax, (B,) + rmax.shape[1:])[rows, k]
        gaps = np.stack([p[:, 0] - lo[:, 0], hi[:, 0] - p[:, 0], p[:, 1] - lo[:, 1],
                         hi[:, 1] - p[:, 1]], axis=1)
        side = np.argmin(gaps, axis=1)
        axis, sign = side // 2, np.where(side % 2 == 0, -1.0, 1.0)
        inside = p.copy()
        with np.errstate(invalid="ignore"):
            inside[rows, axis] += sign * (gaps[rows, side] + radius)
        p = np.where(live[:, None], np.where(out[:, None], pushed, inside), p)
    return p


def _move(p0, v, dt, radius, walls, lo, hi):
    """:func:`umbra.game.world.player.move` for B discs (one at a time where the level has
    meshes: this numpy program keeps no vectorised polygon push)."""
    if len(walls.meshes):
        moved = [move(p0[b], v[b], dt, radius, walls.rmin, walls.rmax, *walls.world,
                      walls.meshes) for b in range(len(p0))]
        return (np.array([m[0] for m in moved]).reshape(-1, 2),
                np.array([m[1] for m in moved]).reshape(-1, 2))
    dist = np.hypot(v[:, 0], v[:, 1]) * dt
    sub = 0.5 * radius
    n = np.where(dist <= MAX_SUBSTEPS * sub, np.maximum(1, np.ceil(dist / sub)), MAX_SUBSTEPS)
    n = n.astype(np.int64)
    stepv = v * (dt / n)[:, None]
    short = (n == MAX_SUBSTEPS) & (dist > n * sub)
    if short.any():
        stepv = np.where(short[:, None], stepv * (n * sub / np.where(short, dist, 1.0))[:, None], stepv)
    p = p0
    for i in range(int(n.max())):
        q = _push_out(np.minimum(np.maximum(p + stepv, lo), hi), radius, walls)
        p = q if i == 0 else np.where((i < n)[:, None], q, p)
    return p, ((p - p0) / dt if dt > 0 else np.zeros_like(p))


_walls = per_arena(_Walls)

"""Lights, exposure and perception of B worlds at once: arrays over (world, guard, point).

The batched twin of :func:`umbra.game.world.lights.level_lights`,
:func:`umbra.game.world.detection.point_exposure` and :func:`~umbra.game.world.detection.perceive`
(with the guards' bodies of :mod:`umbra.game.world.bodies` as occluders): the same rules and
the same floating-point operations in the same order, so one world stepped here equals
the per-world reference (:mod:`umbra.game.world.reference`) bit for bit, and B worlds equal B
single ones. Guard lights are arrays (apex, axis, light frame per guard), not
:class:`umbra.engine.cone.Spotlight` objects rebuilt and re-validated every step; the level's
static data (lamps, cone constants, the occlusion grids) is prepared once per arena in
:class:`Sight`.

Sums of three products are written out (``(x0*x0 + x1*x1) + x2*x2``) in the order numpy
reduces a length-3 axis, and the view-cone dot product in the order ``np.einsum`` uses
there, rather than calling a reduction whose order could depend on the array's shape.

Only the segments whose answer matters are ray cast: a point-light pair only where the
light reaches the point (exposure > 0), an eye-point pair only where the point is in
the view cone, in range and lit, or where the close-range rule could fire.
"""

from __future__ import annotations

import numpy as np

from umbra.engine.broadphase import BoxGrid, overlaps, slab_enter
from umbra.game.world.arena import per_arena
from umbra.game.world.bodies import GUARD_SIZE
from umbra.game.world.lights import HAND_REACH, LAMP_CLEARANCE, level_solids


def _sum3(x0, x1, x2):
    return (x0 + x1) + x2


class Sight:
    """Everything static that the batched lights and perception need, per arena."""

    def __init__(self, arena):
        level, T = arena.level, arena.tuning
        self.T = T
        self.ambient = float(level.ambient)
        self.G = G = len(level.guards)
        lamps = [lamp.light for lamp in level.lamps]
        self.n_lamps = len(lamps)
        gl = [g.light for g in level.guards]

        def arr(vals):
            return np.array(vals, float).reshape(-1)

        # Guards' lights: per-guard constants.
        self.sweep_angle = arr([l.sweep_angle for l in gl])
        self.sweep_period = arr([l.sweep_period if l.sweep_period > 0 else 1.0 for l in gl])
        self.sweeps = np.array([l.sweep_period > 0 and l.sweep_angle != 0 for l in gl], bool)
        self.phase = 0.37 * np.arange(G)
        self.height = arr([l.height for l in gl])
        self.cp = np.cos(arr([l.pitch for l in gl]))
        self.down = -np.sin(arr([l.pitch for l in gl]))
        self._abs_down = np.abs(self.down)
        outer = arr([l.outer_angle for l in gl])
        self.cos_view = np.cos(np.minimum(outer + np.radians(T.peripheral_margin), np.pi))
        # Cone constants of every light, lamps first (the order of level_lights).
        every = [(l.outer_angle, l.inner_angle, l.range, l.intensity) for l in lamps] + \
            [(l.outer_angle, l.inner_angle, l.range, l.intensity) for l in gl]
        c = np.array(every, float).reshape(-1, 4)
        self.cos_outer = np.array([float(np.cos(v)) for v in c[:, 0]])
        self.cos_inner = np.array([float(np.cos(v)) for v in c[:, 1]])
        hard = self.cos_inner == self.cos_outer
        self._hard, self._any_hard = hard[:, None], bool(hard.any())
        self._co = self.cos_outer[:, None]
        self._edge = np.where(hard, 1.0, self.cos_inner - self.cos_outer)[:, None]
        self._range = c[:, 2].reshape(-1, 1)
        self._reach2 = (c[:, 2] * (1.0 + 1e-9) + 1e-9) ** 2
        self._intensity = c[:, 3].reshape(-1, 1)
        self.lamp_pos = np.array([l.position for l in lamps], float).reshape(-1, 3)
        self.lamp_basis = np.array([l.basis() for l in lamps], float).reshape(-1, 3, 3)
        # Occlusion: the static boxes through a grid, the meshes through the occluders'
        # own ray caster, the arm pull-back against the level's solids.
        occ = arena.occluders
        self.occluders = occ
        self.boxes = BoxGrid(occ.box_min, occ.box_max)
        self.has_mesh = getattr(occ, "_ray", None) is not None
        self.solids = BoxGrid(*level_solids(level))
        half = np.array([GUARD_SIZE[0] / 2, 0.0, GUARD_SIZE[2] / 2])
        self.body_lo = -half
        self.body_hi = half + np.array([0.0, GUARD_SIZE[1], 0.0])
        self.eye_h = float(T.guard_eye_height)
        # Farthest floor distance at which a guard can perceive the player at all.
        self._sense = max(T.view_distance, T.close_radius) * (1.0 + 1e-9) + 1e-9

    # -- lights ---------------------------------------------------------------------
    def sweep_yaws(self, time, amp):
        """(B, G) sweep offsets at ``time`` (B,) for amplitudes ``amp`` (B, G)."""
        wave = self.sweep_angle * np.sin(2 * np.pi * (time[:, None] / self.sweep_period + self.phase))
        return amp * np.where(self.sweeps, wave, 0.0)

    def guard_lights(self, pos, heading, yaw):
        """Apex (B, G, 3), unit axis (B, G, 3) and light frame (B, G, 3, 3) of each
        guard's carried lamp (:func:`umbra.game.world.lights.guard_spotlight`)."""
        B, G = heading.shape
        x, z = pos[..., 0], pos[..., 1]
        ang = heading + yaw
        dx, dz = self.cp * np.cos(ang), self.cp * np.sin(ang)
        # Spotlight's normalisation: scale by the largest component, then unit length.
        m = np.maximum(np.maximum(np.abs(dx), self._abs_down), np.abs(dz))
        wx, wy, wz = dx / m, self.down / m, dz / m
        n = np.sqrt(_sum3(wx * wx, wy * wy, wz * wz))
        ax = np.empty((B, G, 3))
        ax[..., 0], ax[..., 1], ax[..., 2] = wx / n, wy / n, wz / n
        hand = np.empty((B, G, 3))
        hand[..., 0] = x + HAND_REACH * np.cos(heading)
        hand[..., 1] = self.height
        hand[..., 2] = z + HAND_REACH * np.sin(heading)
        eye = np.empty((B, G, 3))
        eye[..., 0], eye[..., 1], eye[..., 2] = x, self.eye_h, z
        apex = self._held(eye.reshape(-1, 3), hand.reshape(-1, 3)).reshape(B, G, 3)
        return apex, ax, _onb(ax)

    def _held(self, eyes, lamps):
        """:func:`umbra.game.world.lights.held_lamp_positions` against the level's solids."""
        if len(self.solids.box_min) == 0 or len(eyes) == 0:
            return lamps
        u = self.solids.first_entry(eyes, lamps)
        v = lamps - eyes
        length = np.sqrt(_sum3(v[:, 0] * v[:, 0], v[:, 1] * v[:, 1], v[:, 2] * v[:, 2]))
        back = np.where(length > 0, LAMP_CLEARANCE / np.maximum(length, 1e-300), 0.0)
        t = np.where(np.isfinite(u), np.minimum(np.maximum(u - back, 0.0), 1.0), 1.0)
        return eyes + t[:, None] * v

    # -- occlusion ------------------------------------------------------------------
    def blocked(self, a, b, world, skip, body_pos):
        """(N,) whether segments a -> b (N, 3) are blocked by static geometry or by the
        bodies of their own world (``world`` (N,)) other than body ``skip`` (N,)."""
        out = self.boxes.blocked(a, b) if len(self.boxes.box_min) else np.zeros(len(a), bool)
        G = self.G
        if G and len(a):
            lo, hi = np.minimum(a, b), np.maximum(a, b)
            feet = np.stack([body_pos[..., 0], np.zeros(body_pos.shape[:-1]), body_pos[..., 1]], -1)
            bmin = (feet + self.body_lo)[world]              # (N, G, 3)
            bmax = (feet + self.body_hi)[world]
            cand = overlaps(lo[:, None], hi[:, None], bmin, bmax) & (np.arange(G) != skip[:, None])
            si, gi = np.nonzero(cand)
            if len(si):
                u_near, u_far = slab_enter(a[si], b[si], bmin[si, gi], bmax[si, gi])
                out[si[u_near < u_far]] = True
        if self.has_mesh:
            todo = np.nonzero(~out)[0]
            if len(todo):
                out[todo] = self.occluders._mesh_blocks(a[todo], b[todo])
        return out

    # -- exposure -------------------------------------------------------------------
    def exposure(self, points, apex, basis, guard_pos, beams_only: bool = False):
        """Exposure (B, P) of points (B, P, 3): ambient plus every light, occluded.

        ``apex`` / ``basis`` are the guards' lights (:meth:`guard_lights`).
        ``beams_only``: the guards' lights alone, unoccluded, no ambient (a cheap
        picture of where the beams fall, for observations)."""
        B, P, _ = points.shape
        Lm, G = self.n_lamps, self.G
        if beams_only:
            Lm = 0
        L = Lm + G
        if L == 0:
            return np.full((B, P), 0.0 if beams_only else self.ambient)
        pos = np.empty((B, L, 3))
        pos[:, :Lm], pos[:, Lm:] = self.lamp_pos[:Lm], apex
        R = np.empty((B, L, 3, 3))
        R[:, :Lm], R[:, Lm:] = self.lamp_basis[:Lm], basis
        if beams_only:
            bi, li = np.indices((B, L)).reshape(2, -1)
            e = self._cone(points[bi], pos[bi, li], R[bi, li], li + self.n_lamps)
            return e.reshape(B, L, P).sum(axis=1)
        # Only lights whose range reaches the player's column are evaluated: the others
        # give exactly 0 (the distance window is 0 beyond the range), as in the
        # reference. The floor distance bounds the distance from below; the margin is
        # far above rounding.
        h = points[:, 0, None, :] - pos                            # (B, L, 3)
        reach = h[..., 0] * h[..., 0] + h[..., 2] * h[..., 2] < self._reach2
        bi, li = np.nonzero(reach)
        e = np.zeros((B, L, P))
        if len(bi):
            e[bi, li] = self._cone(points[bi], pos[bi, li], R[bi, li], li)
        wb, lk, pk = np.nonzero(e > 0)
        if len(wb):
            skip = np.where(lk >= Lm, lk - Lm, -1)
            blk = self.blocked(points[wb, pk], pos[wb, lk], wb, skip, guard_pos)
            if blk.any():
                e[wb[blk], lk[blk], pk[blk]] = 0.0
        # Lights add up in level_lights order (lamps, then guards), one after another.
        return self.ambient + np.cumsum(e, axis=1)[:, -1]

    def _cone(self, points, pos, R, lk):
        """Unoccluded ``I * A * D`` (M, P) at points (M, P, 3) of M lights at ``pos``
        (M, 3) with frames ``R`` (M, 3, 3); ``lk`` (M,) indexes their cone constants."""
        rel = points - pos[:, None, :]                             # (M, P, 3)
        r0, r1, r2 = rel[..., 0], rel[..., 1], rel[..., 2]
        R = R[:, None]                                             # (M, 1, 3, 3)
        x0 = (R[..., 0, 0] * r0 + R[..., 0, 1] * r1) + R[..., 0, 2] * r2
        x1 = (R[..., 1, 0] * r0 + R[..., 1, 1] * r1) + R[..., 1, 2] * r2
        x2 = (R[..., 2, 0] * r0 + R[..., 2, 1] * r1) + R[..., 2, 2] * r2
        d = np.sqrt(_sum3(x0 * x0, x1 * x1, x2 * x2))
        pos_d = d > 0
        cos_t = np.where(pos_d, x2 / np.where(pos_d, d, 1.0), 1.0)
        co = self._co[lk]
        t = np.minimum(np.maximum((cos_t - co) / self._edge[lk], 0.0), 1.0)
        a = t * t * (3.0 - 2.0 * t)
        if self._any_hard:
            a = np.where(self._hard[lk], np.where(cos_t >= co, 1.0, 0.0), a)
        r = d / self._range[lk]
        r2 = r * r
        w = np.minimum(np.maximum(1.0 - r2 * r2, 0.0), 1.0)
        return (self._intensity[lk] * a) * (w * w / (d * d + 1.0))

    # -- perception -----------------------------------------------------------------
    def perceive(self, apex, axis, guard_pos, player_xz, points, e, visibility):
        """:func:`umbra.game.world.detection.perceive` for B worlds.

        Returns ``perceived`` (B, G) and ``rate`` (B, G)."""
        T, G = self.T, self.G
        B = len(points)
        if G == 0:
            return np.zeros((B, 0), bool), np.zeros((B, 0))
        # Only guards within sight or touch of the player (floor distance: a lower bound
        # of the eye distance; margin far above rounding) are looked at; the others
        # perceive nothing, exactly as the full test would find.
        fd = guard_pos - player_xz[:, None, :]
        floor_d = np.sqrt(fd[..., 0] ** 2 + fd[..., 1] ** 2)       # (B, G)
        bi, gi = np.nonzero(floor_d <= self._sense)
        perceived, rate = np.zeros((B, G), bool), np.zeros((B, G))
        if not len(bi):
            return perceived, rate
        pts = points[bi]                                           # (M, P, 3)
        M = len(bi)
        eyes = np.empty((M, 3))
        eyes[:, 0], eyes[:, 1], eyes[:, 2] = guard_pos[bi, gi, 0], self.eye_h, guard_pos[bi, gi, 1]
        # The view cone: the light's axis (normalised once more, as detection does).
        a = axis[bi, gi]
        n = np.sqrt(_sum3(a[:, 0] ** 2, a[:, 1] ** 2, a[:, 2] ** 2))
        ax = (a / np.maximum(n, 1e-300)[:, None])[:, None, :]      # (M, 1, 3)
        v = pts - apex[bi, gi][:, None, :]                         # (M, P, 3)
        dist = np.sqrt(_sum3(v[..., 0] ** 2, v[..., 1] ** 2, v[..., 2] ** 2))
        dot = (v[..., 0] * ax[..., 0] + v[..., 2] * ax[..., 2]) + v[..., 1] * ax[..., 1]
        inside = dot >= dist * self.cos_view[gi][:, None]
        w = pts - eyes[:, None, :]
        near = np.sqrt(_sum3(w[..., 0] ** 2, w[..., 1] ** 2, w[..., 2] ** 2)) <= T.view_distance
        eb = e[bi]                                                 # (M, P)
        close_d = floor_d[bi, gi] <= T.close_radius
        want = inside & near & (eb > T.see_threshold)
        need = want.copy()
        need[:, 1] |= close_d
        if not need.any():   # nobody can see or touch the player: no ray to cast
            return perceived, rate
        los = np.zeros_like(need)
        mk, pk = np.nonzero(need)
        los[mk, pk] = ~self.blocked(eyes[mk], pts[mk, pk], bi[mk], gi[mk], guard_pos)
        seen = want & los
        close = close_d & los[:, 1]
        c = eyes - pts[:, 1]
        d = np.sqrt(_sum3(c[:, 0] ** 2, c[:, 1] ** 2, c[:, 2] ** 2))
        falloff = 1.0 / (1.0 + (d / T.falloff_distance) ** 2)
        any_seen = seen.any(axis=1)
        e_seen = np.where(seen, eb, -np.inf).max(axis=1)
        light_term = np.where(any_seen, np.minimum(np.maximum(e_seen - T.see_threshold, 0.0), 1.0), 0.0)
        light_term = np.where(close, 1.0, light_term)
        per = any_seen | close
        perceived[bi, gi] = per
        rate[bi, gi] = np.where(per, (T.fill_rate * visibility)[bi] * light_term * falloff, 0.0)
        return perceived, rate


def _onb(n):
    """Light frames (…, 3, 3), rows (u, v, n), around unit axes n (…, 3): umbra.engine.cone's
    ``_onb`` (Duff et al. 2017) elementwise."""
    x, y, z = n[..., 0], n[..., 1], n[..., 2]
    s = np.where(z >= 0, 1.0, -1.0)
    a = -1.0 / (s + z)
    b = x * y * a
    out = np.empty(n.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1.0 + s * x * x * a
    out[..., 0, 1] = s * b
    out[..., 0, 2] = -s * x
    out[..., 1, 0] = b
    out[..., 1, 1] = s + y * y * a
    out[..., 1, 2] = -y
    out[..., 2, :] = n
    return out


sight_of = per_arena(Sight)

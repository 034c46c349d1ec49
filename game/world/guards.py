"""Guards: patrol routes as padded arrays, turning, and the walking rule shared by states.

Alert states (``World.guard_state``)::

    PATROL --meter >= suspicious_at, or noise--> SUSPICIOUS --meter >= alert_at--> ALERT
      ^                                              |
      +---- RETURNING <--- search_time without a stimulus

* PATROL: walk the route at the guard's speed (loop or pingpong), turning at most
  ``guard_turn_rate``; a guard more than ``guard_turn_stop`` off its walking direction
  turns on the spot first (corners, the ends of a pingpong route). The carried light
  sweeps side to side (:func:`umbra.game.world.lights.sweep_offset`).
* SUSPICIOUS: stop and turn to the last seen or heard position for
  ``suspicious_pause`` seconds, then walk there (grid path, ``investigate_speed``); once
  there, wander to seeded random spots within ``search_radius``. Each new sight or
  noise moves the target and restarts the search clock.
* ALERT: the player is caught; the episode is lost.
* RETURNING: walk a grid path back to the nearest point of the route, then PATROL from
  there.

All per-guard state is (G, …) arrays; the only loop over guards is the one that picks
up the next waypoint of a guard that reached one, which happens once per waypoint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from umbra.game.world.patrol import Route

PATROL, SUSPICIOUS, ALERT, RETURNING = 0, 1, 2, 3
STATE_NAMES = ("patrol", "suspicious", "alert", "returning")

REPATH_DIST = 1.0
"""Metres: a suspicious guard's moving target this far from its path's end gets a new path."""


def wrap_angle(a):
    """Angles wrapped into [-pi, pi).

    Parameters
    ----------
    a : array_like
        Radians.

    Returns
    -------
    ndarray of float64
        Same shape; ``a`` plus a multiple of 2 pi.
    """
    return (np.asarray(a, float) + np.pi) % (2 * np.pi) - np.pi


def turn_towards(heading, desired, max_step):
    """Turn ``heading`` toward ``desired`` by at most ``max_step`` radians (…,); also
    returns the remaining absolute heading error.

    Parameters
    ----------
    heading, desired : array_like
        Radians, broadcast together.
    max_step : float or array_like
        Largest turn this step, radians, >= 0. The turn goes the short way round.

    Returns
    -------
    heading : ndarray
        New heading wrapped into [-pi, pi).
    error : ndarray
        Remaining ``|wrap(desired - heading)|`` after the turn, radians in [0, pi].
    """
    err = wrap_angle(np.asarray(desired, float) - heading)
    turn = np.clip(err, -max_step, max_step)
    return wrap_angle(heading + turn), np.abs(err - turn)


@dataclass(frozen=True, eq=False)
class RouteTable:
    """All guards' routes as (G, K) padded arc-length tables, for vectorised poses.

    Shorter routes are padded by repeating their last vertex (zero-length segments that
    :meth:`pose` never lands in, since the arc length is wrapped below the route length).
    """

    points: np.ndarray   # (G, K, 2)
    cumlen: np.ndarray   # (G, K)
    length: np.ndarray   # (G,)

    @classmethod
    def from_guards(cls, guards) -> "RouteTable":
        """Build the table from the guards' patrols.

        Parameters
        ----------
        guards : sequence of Guard
            Each route is ``Route.from_patrol(guard.patrol, guard.mode)``.

        Returns
        -------
        RouteTable
            With K the most vertices of any route (2 when there are no guards).
        """
        routes = [Route.from_patrol(g.patrol, g.mode) for g in guards]
        k = max((len(r.points) for r in routes), default=2)
        pts = np.zeros((len(routes), k, 2))
        cum = np.zeros((len(routes), k))
        for g, r in enumerate(routes):
            n = len(r.points)
            pts[g, :n], pts[g, n:] = r.points, r.points[-1]
            cum[g, :n], cum[g, n:] = r.cumlen, r.cumlen[-1]
        return cls(pts, cum, cum[:, -1].copy())

    def __post_init__(self):
        # Per-segment tables, computed once: the step looks them up instead of
        # differencing the route every tick.
        G, K = self.cumlen.shape
        seglen = np.diff(self.cumlen, axis=1)                       # (G, K-1)
        d = np.diff(self.points, axis=1)                            # (G, K-1, 2)
        pre = dict(_seglen=seglen, _pos_seg=seglen > 0, _safe_seg=np.where(seglen > 0, seglen, 1.0),
                   _has_seg=(seglen > 0).any(axis=1), _cum0=self.cumlen[:, :-1],
                   _has_len=self.length > 0, _safe_len=np.where(self.length > 0, self.length, 1.0),
                   _flat_pts=self.points.reshape(-1, 2), _seg_d=d.reshape(-1, 2),
                   _seg_heading=np.arctan2(d[..., 1], d[..., 0]).reshape(-1),
                   _flat_seglen=seglen.reshape(-1), _flat_safe=np.where(seglen > 0, seglen, 1.0).reshape(-1),
                   _flat_cum=self.cumlen[:, :-1].reshape(-1), _row0=np.arange(G) * (K - 1),
                   _rowp=np.arange(G) * K)
        for k, v in pre.items():
            object.__setattr__(self, k, v)

    def kernel_tables(self) -> tuple:
        """The route as the compiled kernels take it (contiguous arrays: points, segment
        starts, lengths, safe lengths, directions, headings and the has-length flags)."""
        G, K = self.cumlen.shape
        C = np.ascontiguousarray
        return (C(self.points), C(self.cumlen[:, :-1]), C(self._seglen), C(self._safe_seg),
                C(self._seg_d.reshape(G, K - 1, 2)), C(self._seg_heading.reshape(G, K - 1)),
                C(self._has_len), C(self._safe_len), C(self._has_seg))

    def _segment(self, s):
        """Wrapped arc length and the flat index (row * (K-1) + i) of the segment walked."""
        K = self.cumlen.shape[1]
        s = np.where(self._has_len, np.mod(np.asarray(s, float), self._safe_len), 0.0)
        # Segment index: last vertex at or before s that starts a non-empty segment (a
        # route with no such segment is at its first point, segment 0).
        starts = (self._cum0 <= s[..., None]) & self._pos_seg
        i = np.where(self._has_seg, K - 2 - np.argmax(starts[..., ::-1], axis=-1), 0)
        return s, i

    def heading(self, s) -> np.ndarray:
        """Walking headings (..., G) at arc lengths ``s`` (..., G): :meth:`pose`'s second half."""
        _, i = self._segment(s)
        return self._seg_heading[self._row0 + i]

    def pose(self, s) -> tuple[np.ndarray, np.ndarray]:
        """Positions (..., G, 2) and walking headings (..., G) at arc lengths ``s`` (..., G).

        Parameters
        ----------
        s : array_like, shape (G,) or (B, G)
            Arc length along each route, metres; wrapped modulo the route length (a
            zero-length route stays at its first point). A leading batch axis (one row
            per world) is computed elementwise, row by row the same as alone.

        Returns
        -------
        pos : ndarray, shape (..., G, 2)
            Floor positions (x, z).
        heading : ndarray, shape (..., G)
            ``atan2(dz, dx)`` of the segment being walked, radians.
        """
        K = self.cumlen.shape[1]
        s, i = self._segment(s)
        seg = self._row0 + i
        a = self._flat_pts[self._rowp + i]
        sl = self._flat_seglen[seg]
        frac = np.where(sl > 0, (s - self._flat_cum[seg]) / self._flat_safe[seg], 0.0)
        del K
        pos = a + np.minimum(np.maximum(frac, 0.0), 1.0)[..., None] * self._seg_d[seg]
        return pos, self._seg_heading[seg]

    def nearest_progress(self, xz) -> np.ndarray:
        """Arc length (G,) of the route point closest to each guard's ``xz`` (G, 2).

        Parameters
        ----------
        xz : array_like, shape (G, 2) or (B, G, 2)
            One floor position per guard (per world), metres.

        Returns
        -------
        ndarray, shape (G,)
            Arc length along guard g's own route, metres, of its point nearest
            ``xz[g]``; ties go to the earliest segment.
        """
        p = np.asarray(xz, float)[..., None, :]                     # (..., G, 1, 2)
        a, b = self.points[:, :-1], self.points[:, 1:]              # (G, K-1, 2)
        d = b - a
        dd = (d * d).sum(-1)
        t = np.clip(((p - a) * d).sum(-1) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
        t = np.where(dd > 0, t, 0.0)
        q = a + t[..., None] * d
        dist = np.linalg.norm(p - q, axis=-1)
        k = np.argmin(dist, axis=-1)                                # (..., G)
        rows = np.broadcast_to(np.arange(k.shape[-1]), k.shape)
        tk = np.take_along_axis(t, k[..., None], -1)[..., 0]
        return self.cumlen[rows, k] + tk * np.sqrt(dd[rows, k])


def walk_towards(pos, heading, goal, speed, dt: float, turn_rate: float, turn_stop: float,
                 moving):
    """One step of the shared walking rule for guards heading to ``goal`` points.

    Guards turn toward the goal at ``turn_rate`` (rad/s) and advance ``speed * dt``
    (never past the goal) only while within ``turn_stop`` radians of facing it.

    Parameters
    ----------
    pos, goal : (..., G, 2) arrays
    heading, speed : (..., G) arrays (a leading batch axis is elementwise)
    moving : (..., G) bool
        Which guards take part; the others are returned unchanged.

    Returns
    -------
    pos, heading : new (G, 2) / (G,) arrays
    arrived : (G,) bool
        Moving guards now standing on their goal.
    """
    d = goal - pos
    dist = np.hypot(d[..., 0], d[..., 1])
    want = np.where(dist > 1e-9, np.arctan2(d[..., 1], d[..., 0]), heading)
    new_h, err = turn_towards(heading, want, turn_rate * dt)
    adv = np.where(err <= turn_stop, np.minimum(speed * dt, dist), 0.0)
    unit = d / np.where(dist > 1e-9, dist, 1.0)[..., None]
    new_pos = pos + adv[..., None] * unit
    arrived = moving & (dist - adv <= 1e-6)
    new_pos = np.where(arrived[..., None], goal, new_pos)
    return (np.where(moving[..., None], new_pos, pos), np.where(moving, new_h, heading), arrived)

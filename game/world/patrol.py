"""Patrol routes: position and heading along a guard's polyline at a given distance.

A route is a list of floor points walked in straight lines, either as a closed loop or
back and forth ("pingpong"). Vectorised over guards where it matters (the simulation
steps many guards at once), but the per-route geometry is tiny and precomputed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Route:
    """Precomputed arc-length table of one patrol route."""

    points: np.ndarray     # (K+1, 2) polyline actually walked in one cycle
    cumlen: np.ndarray     # (K+1,) arc length at each vertex, cumlen[0] == 0
    length: float          # length of one cycle

    @classmethod
    def from_patrol(cls, patrol: np.ndarray, mode: str) -> "Route":
        pts = np.asarray(patrol, float).reshape(-1, 2)
        if len(pts) == 1:
            pts = np.vstack([pts, pts])
        if mode == "loop":
            walked = np.vstack([pts, pts[:1]])
        elif mode == "pingpong":
            walked = np.vstack([pts, pts[-2::-1]])
        else:
            raise ValueError(f"unknown patrol mode {mode!r}")
        seg = np.linalg.norm(np.diff(walked, axis=0), axis=1)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        return cls(walked, cum, float(cum[-1]))

    def pose(self, s: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Position (…, 2) and heading angle (…,) at arc length ``s`` (wraps around).

        Heading is the angle of the walking direction in the floor plane,
        ``atan2(dz, dx)``.
        """
        s = np.asarray(s, float)
        if self.length <= 0:
            pos = np.broadcast_to(self.points[0], s.shape + (2,)).copy()
            return pos, np.zeros(s.shape)
        s = np.mod(s, self.length)
        i = np.clip(np.searchsorted(self.cumlen, s, side="right") - 1, 0, len(self.cumlen) - 2)
        # Skip zero-length segments (repeated points) by walking to the next real one.
        seg = self.points[i + 1] - self.points[i]
        seglen = self.cumlen[i + 1] - self.cumlen[i]
        frac = np.where(seglen > 0, (s - self.cumlen[i]) / np.where(seglen > 0, seglen, 1), 0.0)
        pos = self.points[i] + frac[..., None] * seg
        heading = np.arctan2(seg[..., 1], seg[..., 0])
        return pos, heading

"""Adaptive render resolution: an internal scale that follows the measured frame time.

The 3D view renders at ``scale x`` the window size (the HUD stays at window size and the
final image is scaled up by :meth:`umbra.engine.gl.renderer.Renderer.blit`); after every
frame :meth:`AdaptiveScale.update` gets the frame's wall time and moves the scale to
hold the target rate. Pure Python (no GL), so it is tested headless.

Control: an exponential average of the frame time (weight :data:`SMOOTHING`), compared
with the budget ``1 / target_fps``. Above ``budget x (1 + HEADROOM)`` the scale drops in
proportion (render cost is about linear in pixels, so the pixel count is scaled by
budget / time, i.e. the side by its square root, at most :data:`MAX_STEP_DOWN` per
change); below ``budget x (1 - 2 HEADROOM)`` it grows by :data:`STEP_UP`. After each
change the controller waits :data:`SETTLE_FRAMES` frames (a resize restarts temporal
accumulation and the average needs new samples), and the internal size is rounded to
multiples of :data:`SIZE_QUANTUM` pixels so that small changes do not resize at all.
"""

from __future__ import annotations

import math

SMOOTHING = 0.2
HEADROOM = 0.08        # +-8 % around the budget is "on target"
MAX_STEP_DOWN = 0.7    # never shrink the side by more than 30 % at once
STEP_UP = 1.06
SETTLE_FRAMES = 12
SIZE_QUANTUM = 16


class AdaptiveScale:
    """Internal render scale that holds ``target_fps``.

    Parameters
    ----------
    target_fps : float
        Frames per second to hold; 0 or less disables adaptation (scale stays ``start``).
    start : float
        Initial scale of the window size (1 = full window resolution).
    min_scale, max_scale : float
        Limits of the scale.

    Attributes
    ----------
    scale : float
        Current scale.
    frame_time : float or None
        Smoothed frame time in seconds (None before the first frame).
    """

    def __init__(self, target_fps: float = 30.0, start: float = 1.0, min_scale: float = 0.35,
                 max_scale: float = 1.0):
        if not (0 < min_scale <= max_scale):
            raise ValueError(f"need 0 < min_scale <= max_scale, got {min_scale}, {max_scale}")
        self.target_fps = float(target_fps)
        self.min_scale, self.max_scale = float(min_scale), float(max_scale)
        self.scale = min(max(float(start), self.min_scale), self.max_scale)
        self.frame_time: float | None = None
        self._wait = 0

    @property
    def enabled(self) -> bool:
        return self.target_fps > 0

    def internal_size(self, window_size: tuple[int, int]) -> tuple[int, int]:
        """The render size for ``window_size`` at the current scale.

        Returns
        -------
        (int, int)
            Each side ``scale x`` the window's, rounded to a multiple of
            :data:`SIZE_QUANTUM` (at least one quantum, at most the window's side).
        """
        out = []
        for side in window_size:
            side = max(1, int(side))
            q = max(SIZE_QUANTUM, int(round(side * self.scale / SIZE_QUANTUM)) * SIZE_QUANTUM)
            out.append(min(side, q))
        return out[0], out[1]

    def update(self, seconds: float) -> float:
        """Feed one frame's wall time (seconds); returns the (possibly new) scale."""
        if not self.enabled or not math.isfinite(seconds) or seconds <= 0:
            return self.scale
        ft = self.frame_time
        self.frame_time = seconds if ft is None else (1 - SMOOTHING) * ft + SMOOTHING * seconds
        if self._wait > 0:
            self._wait -= 1
            return self.scale
        budget = 1.0 / self.target_fps
        t = self.frame_time
        new = self.scale
        if t > budget * (1 + HEADROOM):
            new = self.scale * max(MAX_STEP_DOWN, math.sqrt(budget / t))
        elif t < budget * (1 - 2 * HEADROOM):
            new = self.scale * STEP_UP
        new = min(max(new, self.min_scale), self.max_scale)
        if abs(new - self.scale) > 1e-9:
            self.scale = new
            self._wait = SETTLE_FRAMES
            self.frame_time = None     # the old average measured the old size
        return self.scale

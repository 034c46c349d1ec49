"""Adaptive render resolution: an internal scale that follows the measured frame time.

The 3D view renders at ``scale x`` the window size (the HUD stays at window size and the
final image is scaled up by :meth:`umbra.engine.gl.renderer.Renderer.blit`); after every
frame :meth:`AdaptiveScale.update` gets the frame's wall time and moves the scale to
hold the target rate. Pure Python (no GL), so it is tested headless.

Control (``median=True``, the default): the frames drawn since the last change (less
the first :data:`SKIP_FRAMES`, which pay for the resize) are compared with the budget
``1 / target_fps`` by their median, which one slow frame does not move. Above
``budget x (1 + HEADROOM)`` over the last :data:`DOWN_FRAMES` frames (or above
``budget x`` :data:`OVERLOAD` over the last :data:`FAST_FRAMES`: far too slow, as at
the start at window size) the scale drops in proportion (render cost is about linear
in pixels, so the pixel count is scaled by budget / time, i.e. the side by its square
root, at most :data:`MAX_STEP_DOWN` per change); below ``budget x (1 - 2 HEADROOM)``
over at least :data:`UP_FRAMES` frames it grows by :data:`STEP_UP` (``grow="band"``, the
rule before), or (``grow="predict"``, the default) it grows by the largest step (from
:data:`STEP_UP_FINE` to :data:`GROW_MAX`) whose pixel ratio times the upper quartile of
the frames still fits the budget (the frame's cost taken as all per pixel, an upper
bound: part of it is fixed; the quartile leaves noisier frames more room), so a view
grows back closer to the budget than the band's lower edge, 16 % under it (after a load
spike, or the start's overshoot). Frame times on
llvmpipe under load vary by about 20 % from frame to frame; deciding on medians of
16-24 frames keeps the controller at one size where an exponential average of a dozen
frames swung between neighbouring sizes every second or so (``docs/benchmarks.md``,
issue 22). ``median=False`` keeps that controller (an exponential average with weight
:data:`SMOOTHING`, :data:`SETTLE_FRAMES` frames after each change). The internal size
is rounded to multiples of :data:`SIZE_QUANTUM` pixels so that small changes do not
resize at all.
"""

from __future__ import annotations

import math
import statistics

SMOOTHING = 0.2
HEADROOM = 0.08        # +-8 % around the budget is "on target"
MAX_STEP_DOWN = 0.7    # never shrink the side by more than 30 % at once
STEP_UP = 1.06
STEP_UP_FINE = 1.03    # grow="predict": the smallest step up (about one SIZE_QUANTUM at 640)
GROW_MAX = 1.06        # ... and the largest
GROW_RULES = ("band", "predict")
SETTLE_FRAMES = 12
SIZE_QUANTUM = 16
SKIP_FRAMES = 2        # frames after a change that pay for the resize: not judged
DOWN_FRAMES = 16       # median of this many frames over the band: smaller
UP_FRAMES = 24         # ... of at least this many (up to UP_WINDOW) under it: larger
UP_WINDOW = 60
FAST_FRAMES = 4        # far over the budget (x OVERLOAD) in this many: smaller at once
OVERLOAD = 1.5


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
    median : bool
        Decide on medians of the frames since the last change (True) or on an
        exponential average (False: the controller before, kept for comparison).
    grow : str
        With ``median``: when to grow. ``"predict"``: by the largest step up to
        :data:`GROW_MAX` (at least :data:`STEP_UP_FINE`) whose pixel ratio times the upper
        quartile of the frames fits the budget; ``"band"``: by :data:`STEP_UP` below
        ``budget x (1 - 2 HEADROOM)`` (the rule before).

    Attributes
    ----------
    scale : float
        Current scale.
    frame_time : float or None
        The frame time the last decision used, seconds (None before the first one;
        with ``median=False`` the exponential average).
    """

    def __init__(self, target_fps: float = 30.0, start: float = 1.0, min_scale: float = 0.35,
                 max_scale: float = 1.0, median: bool = True, grow: str = "predict"):
        if not (0 < min_scale <= max_scale):
            raise ValueError(f"need 0 < min_scale <= max_scale, got {min_scale}, {max_scale}")
        if grow not in GROW_RULES:
            raise ValueError(f"grow must be one of {GROW_RULES}, got {grow!r}")
        self.grow = grow
        self.target_fps = float(target_fps)
        self.min_scale, self.max_scale = float(min_scale), float(max_scale)
        self.scale = min(max(float(start), self.min_scale), self.max_scale)
        self.frame_time: float | None = None
        self._wait = 0
        self.median = bool(median)
        self._times: list[float] = []     # frame times since the last change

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
        new = self._decide_median(seconds) if self.median else self._decide_average(seconds)
        new = min(max(new, self.min_scale), self.max_scale)
        if abs(new - self.scale) > 1e-9:
            self.scale = new
            self._wait = SETTLE_FRAMES
            self.frame_time = None     # the old average measured the old size
            self._times = []
        return self.scale

    def _smaller(self, t: float) -> float:
        return self.scale * max(MAX_STEP_DOWN, math.sqrt(1.0 / (self.target_fps * t)))

    def _decide_median(self, seconds: float) -> float:
        """The scale for the next frame, from medians of the frames since the last change."""
        self._times.append(seconds)
        if len(self._times) > SKIP_FRAMES + UP_WINDOW:     # (only the last UP_WINDOW count)
            del self._times[SKIP_FRAMES]
        times = self._times[SKIP_FRAMES:]
        budget = 1.0 / self.target_fps
        if len(times) >= FAST_FRAMES and statistics.median(times[-FAST_FRAMES:]) > OVERLOAD * budget:
            self.frame_time = statistics.median(times[-FAST_FRAMES:])
            return self._smaller(self.frame_time)
        if len(times) >= DOWN_FRAMES:
            recent = statistics.median(times[-DOWN_FRAMES:])
            if recent > budget * (1 + HEADROOM):
                self.frame_time = recent
                return self._smaller(recent)
        if len(times) >= UP_FRAMES:
            self.frame_time = statistics.median(times[-UP_WINDOW:])
            if self.grow == "predict":
                # the upper quartile, not the median: the noisier the frames, the more
                # room a step needs under the budget before it is taken
                upper = statistics.quantiles(times[-UP_WINDOW:], n=4)[2]
                step = min(GROW_MAX, math.sqrt(budget / upper))   # pixels x step^2: time x step^2
                if step >= STEP_UP_FINE and self.scale < self.max_scale:
                    return self.scale * step
            elif self.frame_time < budget * (1 - 2 * HEADROOM):
                return self.scale * STEP_UP
        return self.scale

    def _decide_average(self, seconds: float) -> float:
        """The controller before: an exponential average, judged after a settling wait."""
        ft = self.frame_time
        self.frame_time = seconds if ft is None else (1 - SMOOTHING) * ft + SMOOTHING * seconds
        if self._wait > 0:
            self._wait -= 1
            return self.scale
        budget = 1.0 / self.target_fps
        t = self.frame_time
        if t > budget * (1 + HEADROOM):
            return self._smaller(t)
        if t < budget * (1 - 2 * HEADROOM):
            return self.scale * STEP_UP
        return self.scale

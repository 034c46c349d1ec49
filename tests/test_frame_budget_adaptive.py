"""Adaptive render scale (umbra.engine.gl.adaptive): holds the target frame rate on a frame-time
model linear in pixels, settles instead of oscillating, and stays put when disabled."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.engine.gl.adaptive import SIZE_QUANTUM, AdaptiveScale

WINDOW = (960, 540)


def simulate(ctrl, fixed_ms, ms_per_mpx, frames=400, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    sizes, times = [], []
    for _ in range(frames):
        w, h = ctrl.internal_size(WINDOW)
        t = (fixed_ms + ms_per_mpx * w * h / 1e6) * 1e-3 * (1 + noise * rng.standard_normal())
        ctrl.update(t)
        sizes.append((w, h))
        times.append(t)
    return sizes, np.array(times)


@pytest.mark.parametrize("ms_per_mpx", [60.0, 120.0, 200.0])
def test_settles_where_it_holds_the_target(ms_per_mpx):
    ctrl = AdaptiveScale(target_fps=30.0)
    sizes, times = simulate(ctrl, fixed_ms=6.0, ms_per_mpx=ms_per_mpx, noise=0.05)
    tail = times[-100:]
    fps = 1.0 / np.median(tail)
    full_fps = 1.0 / ((6.0 + ms_per_mpx * 960 * 540 / 1e6) * 1e-3)
    if full_fps >= 30.0 * 1.16:          # fast enough at full size: stays there
        assert sizes[-1] == WINDOW
    else:
        assert 30.0 * 0.9 <= fps <= 30.0 * 1.35, fps
        assert sizes[-1][0] < WINDOW[0]
    # settled: few resizes in the last 100 frames
    changes = sum(a != b for a, b in zip(sizes[-100:], sizes[-99:]))
    assert changes <= 3


def test_disabled_and_bounds():
    ctrl = AdaptiveScale(target_fps=0.0, start=0.5)
    simulate(ctrl, fixed_ms=100.0, ms_per_mpx=500.0, frames=50)
    assert ctrl.scale == 0.5 and not ctrl.enabled
    slow = AdaptiveScale(target_fps=30.0, min_scale=0.4)
    sizes, _ = simulate(slow, fixed_ms=80.0, ms_per_mpx=500.0, frames=200)   # can never hold 30
    assert slow.scale == pytest.approx(0.4) and sizes[-1] == slow.internal_size(WINDOW)
    w, h = AdaptiveScale(start=0.37).internal_size((1001, 333))
    assert w % SIZE_QUANTUM == 0 and h % SIZE_QUANTUM == 0 and w <= 1001 and h <= 333
    assert AdaptiveScale().internal_size((10, 7)) == (10, 7)
    with pytest.raises(ValueError):
        AdaptiveScale(min_scale=0.0)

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


def _largest_holding(fixed_ms, ms_per_mpx, fps=30.0):
    """Pixels of the largest 16:9 quantised view whose model frame time holds ``fps``."""
    sizes = [(w, h) for w in range(SIZE_QUANTUM, 961, SIZE_QUANTUM) for h in range(SIZE_QUANTUM, 541, SIZE_QUANTUM)
             if abs(w / 960 - h / 540) < 0.03 and fixed_ms + ms_per_mpx * w * h / 1e6 <= 1e3 / fps]
    return max(w * h for w, h in sizes)


def _resizes(sizes):
    return sum(a != b for a, b in zip(sizes, sizes[1:]))


@pytest.mark.parametrize("fixed_ms, ms_per_mpx", [(15.0, 80.0), (10.0, 100.0), (20.0, 40.0)])
def test_noisy_frame_times_do_not_swing_the_view_size(fixed_ms, ms_per_mpx):
    # llvmpipe under load: frame times vary by ~20 % from one frame to the next
    counts = {}
    for median in (True, False):
        counts[median] = [_resizes(simulate(AdaptiveScale(30.0, median=median), fixed_ms, ms_per_mpx,
                                            frames=900, noise=0.2, seed=seed)[0][300:])
                          for seed in range(4)]
    assert max(counts[True]) <= 5, counts
    assert sum(counts[False]) > 3 * sum(counts[True]), counts    # the average swung


@pytest.mark.parametrize("fixed_ms, ms_per_mpx", [(15.0, 80.0), (20.0, 40.0), (25.0, 30.0)])
def test_from_a_small_view_it_grows_while_the_next_step_fits_the_budget(fixed_ms, ms_per_mpx):
    # as after a load spike: the view starts small and must grow back
    best = _largest_holding(fixed_ms, ms_per_mpx)
    got = {}
    for grow in ("band", "predict"):
        sizes, times = simulate(AdaptiveScale(30.0, start=0.35, grow=grow), fixed_ms, ms_per_mpx,
                                frames=900, noise=0.03)
        got[grow] = np.mean([w * h for w, h in sizes[600:]]) / best
        assert 1.0 / np.median(times[600:]) >= 30.0 / 1.08 and _resizes(sizes[600:]) <= 2
    # the band stops 16 % under the budget; the fitted step gets closer to the largest view
    assert got["predict"] >= 0.75 and got["predict"] > got["band"] + 0.05, got


def test_an_unknown_grow_rule_is_refused():
    with pytest.raises(ValueError, match="grow must be one of"):
        AdaptiveScale(grow="fast")


@pytest.mark.parametrize("fixed_ms, ms_per_mpx", [(15.0, 80.0), (10.0, 100.0), (20.0, 40.0), (8.0, 150.0)])
def test_settles_at_the_largest_view_that_holds_the_rate(fixed_ms, ms_per_mpx):
    sizes, times = simulate(AdaptiveScale(30.0), fixed_ms, ms_per_mpx, frames=600, noise=0.03)
    pixels = np.array([w * h for w, h in sizes[300:]])
    best = _largest_holding(fixed_ms, ms_per_mpx)
    assert 0.85 * best <= pixels.min() and pixels.max() <= 1.15 * best
    assert 1.0 / np.median(times[300:]) >= 30.0 / 1.08 and _resizes(sizes[300:]) == 0

"""The adaptive resolution controller on a frame-time model: resizes, rate and view size.

    python bench/adaptive.py [--frames 900] [--seeds 4]

Each run feeds :class:`umbra.engine.gl.adaptive.AdaptiveScale` (960x540 window, 30 fps)
the frame time of a model, ``fixed + k x pixels`` times ``1 + noise x N(0, 1)`` (fixed 8-25
ms, k 30-150 ms per megapixel, noise 3, 10 and 20 %: llvmpipe under load varies by about
20 % from frame to frame, ``umbra play --log``'s ``frame_ms``), starting at window size.
For the controller as it is (``median=True``) and the one before (``median=False``, the
exponential average) it prints: resizes after frame 300 over all runs and the most in
one run, the rate over frames 300 on (min / median over runs), the settled view's pixels
against the largest quantised 16:9 view whose model time holds 30 fps (min / median),
the seconds of model time until the view is first within 15 % of that size, and the
settled view against that size again when the run starts at the smallest scale
(``start=0.35``, as after a load spike: the view has to grow back). No GL,
no timing of this machine: the numbers are the model's.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from umbra.engine.gl.adaptive import SIZE_QUANTUM, AdaptiveScale  # noqa: E402

WINDOW = (960, 540)
MODELS = ((15, 80), (15, 60), (10, 100), (20, 40), (8, 150), (25, 30))   # (fixed ms, ms per Mpx)
NOISES = (0.03, 0.1, 0.2)


def simulate(ctrl, fixed_ms, ms_per_mpx, frames, noise, seed):
    """Sizes drawn and frame times (s) of ``frames`` frames under the model."""
    rng = np.random.default_rng(seed)
    sizes, times = [], []
    for _ in range(frames):
        w, h = ctrl.internal_size(WINDOW)
        t = (fixed_ms + ms_per_mpx * w * h / 1e6) * 1e-3 * (1 + noise * rng.standard_normal())
        ctrl.update(t)
        sizes.append((w, h))
        times.append(t)
    return sizes, np.array(times)


def largest_holding(fixed_ms, ms_per_mpx, fps=30.0) -> int:
    """Pixels of the largest quantised 16:9 view whose model time holds ``fps``."""
    return max(w * h for w in range(SIZE_QUANTUM, WINDOW[0] + 1, SIZE_QUANTUM)
               for h in range(SIZE_QUANTUM, WINDOW[1] + 1, SIZE_QUANTUM)
               if abs(w / WINDOW[0] - h / WINDOW[1]) < 0.03 and fixed_ms + ms_per_mpx * w * h / 1e6 <= 1e3 / fps)


def row(median: bool, frames: int, seeds: int, grow: str = "predict") -> dict:
    resizes, rates, rel, settle, grown = [], [], [], [], []
    for fixed, k in MODELS:
        best = largest_holding(fixed, k)
        for noise in NOISES:
            for seed in range(seeds):
                sizes, t = simulate(AdaptiveScale(30.0, median=median, grow=grow), fixed, k, frames,
                                    noise, seed)
                tail = sizes[300:]
                resizes.append(sum(a != b for a, b in zip(tail, tail[1:])))
                rates.append(1.0 / np.mean(t[300:]))
                rel.append(np.mean([w * h for w, h in tail]) / best)
                first = next((i for i, (w, h) in enumerate(sizes) if w * h <= 1.15 * best), len(sizes) - 1)
                settle.append(float(t[:first].sum()))
                sizes, _ = simulate(AdaptiveScale(30.0, start=0.35, median=median, grow=grow),
                                    fixed, k, frames, noise, seed)
                grown.append(np.mean([w * h for w, h in sizes[300:]]) / best)
    return {"resizes": sum(resizes), "most": max(resizes), "runs": len(resizes),
            "fps": (min(rates), float(np.median(rates))), "rel": (min(rel), float(np.median(rel))),
            "settle": float(np.median(settle)), "grown": (min(grown), float(np.median(grown)))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=900)
    ap.add_argument("--seeds", type=int, default=4)
    args = ap.parse_args(argv)
    print("| controller | resizes after frame 300 (runs) | most in one run | fps min / median "
          "| view / largest holding 30 fps, min / median | seconds to settle (median) "
          "| from the smallest scale: view / largest, min / median |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for median, grow, name in ((False, "band", "exponential average"),
                               (True, "band", "medians, grow below the band (before)"),
                               (True, "predict", "medians, grow while the step fits")):
        o = row(median, args.frames, args.seeds, grow)
        print(f"| {name} | {o['resizes']} ({o['runs']}) | {o['most']} | {o['fps'][0]:.1f} / {o['fps'][1]:.1f} "
              f"| {o['rel'][0]:.2f} / {o['rel'][1]:.2f} | {o['settle']:.1f} "
              f"| {o['grown'][0]:.2f} / {o['grown'][1]:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

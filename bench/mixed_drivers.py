"""The new-level-every-reset Procgen rows with this tree's mixed drivers against a
commit's, in one process: MiniGrid Empty-8x8 and ``Umbra-Procgen-v0`` (vec 256, a new
level every reset, 60 s and 5 s episodes, staggered clocks, as ``bench/sim.py --gym``)
interleaved round by round, each row twice: once as this tree runs it, once with the
step's mixed drivers (``game/world/compiled/mixed.py``) and the mixed observation's
kernel (``observe_mixed`` of ``game/rl/jit_observe.py``) of ``--base`` (read with
``git show``, default ``ee0a105``, session 7's end: the kernels called per run, not
inlined), swapped in for that row's ticks. Only those kernels differ between the two
rows; everything else (the level builds, the glue) is this tree's.

    python bench/mixed_drivers.py [--base ee0a105] [--rounds 3] [--slice 1.0] [--cpu-clock]
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

DRIVERS = ("advance_mixed", "walk_mixed", "light_mixed", "place_rest_mixed", "expose_mixed",
           "look_mixed", "sense_mixed", "decide_mixed")


def base_modules(commit: str, where: Path):
    """(mixed, jit_observe) modules of ``commit``, loaded under other names from files
    written to ``where`` (their imports are this tree's, which they only call into)."""
    out = []
    for rel, name in (("game/world/compiled/mixed.py", "base_mixed"),
                      ("game/rl/jit_observe.py", "base_jit_observe")):
        text = subprocess.run(["git", "-C", str(ROOT), "show", f"{commit}:{rel}"], check=True,
                              capture_output=True, text=True).stdout
        path = where / f"{name}.py"
        path.write_text(text)
        spec = importlib.util.spec_from_file_location(name, path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        out.append(mod)
    return out


class Swapped:
    """A bench row whose ticks run with ``kernels`` (module, {name: kernel}) in place."""

    def __init__(self, row, kernels):
        self.row, self.kernels = row, kernels
        self.width, self.slice_scale = row.width, row.slice_scale

    def tick(self) -> None:
        saved = [(m, {k: getattr(m, k) for k in ks}) for m, ks in self.kernels]
        for m, ks in self.kernels:
            for k, v in ks.items():
                setattr(m, k, v)
        try:
            self.row.tick()
        finally:
            for m, ks in saved:
                for k, v in ks.items():
                    setattr(m, k, v)

    @property
    def t(self):
        return self.row.t

    @property
    def ends(self):
        return self.row.ends


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="ee0a105", help="the commit whose kernels to compare")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--slice", type=float, default=1.0, help="seconds per row per round")
    ap.add_argument("--cpu-clock", action="store_true",
                    help="time the slices in the process's CPU time, all threads (as "
                         "bench/sim.py --gym --cpu-clock: a loaded machine's waits left out)")
    args = ap.parse_args(argv)

    from sim import GymEnv, MiniGrid, measure
    import umbra.game.rl.jit_observe as jo
    import umbra.game.world.compiled.mixed as mk

    with tempfile.TemporaryDirectory() as tmp:
        bm, bo = base_modules(args.base, Path(tmp))
        base = [(mk, {k: getattr(bm, k) for k in DRIVERS}),
                (jo, {"observe_mixed": bo.observe_mixed})]
        rows = {"minigrid Empty-8x8": MiniGrid("MiniGrid-Empty-8x8-v0")}
        for label, kernels in ((f"{args.base}'s kernels", base), ("this tree", [])):
            rows[f"new level/reset, 60 s, {label}"] = Swapped(
                GymEnv("Umbra-Procgen-v0", 256, stagger=True, slice_scale=4.0), kernels)
            rows[f"new level/reset, 5 s, {label}"] = Swapped(
                GymEnv("Umbra-Procgen-v0", 256, max_seconds=5.0, stagger=True), kernels)
        for v in rows.values():   # compile (or load) every kernel before measuring
            for _ in range(3):
                v.tick()
        load0 = os.getloadavg()[0]
        rates = measure(rows, rounds=args.rounds, slice_s=args.slice,
                        clock=time.process_time if args.cpu_clock else time.perf_counter)
        load1 = os.getloadavg()[0]
    mg = rates["minigrid Empty-8x8"]
    print(f"load average {load0:.2f} at the start, {load1:.2f} at the end"
          + (" (slices in CPU time)" if args.cpu_clock else ""))
    print(f"{'variant':<48} {'steps/s':>9} {'x Empty-8x8':>12} {'resets/step':>12}")
    for k, r in rates.items():
        v = rows[k]
        ends = f"{v.ends / v.t:.3f}" if isinstance(v, Swapped) and v.t else ""
        print(f"{k:<48} {r:>9.0f} {r / mg:>12.2f} {ends:>12}")


if __name__ == "__main__":
    main()

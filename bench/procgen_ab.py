"""``Umbra-Procgen-v0``'s mixed-batch rows, this tree against a commit, in one process.

The commit's tree (``git archive``) is copied to a temporary folder as the package
``umbra_before`` (every ``umbra`` import renamed), so both trees' vector envs run side
by side in one process: MiniGrid Empty-8x8 and, from each tree, the rows of
``bench/sim.py --gym`` that step one mixed batch (easy, 256 worlds, staggered clocks,
``action_space.sample()`` every step): a new level every reset with the default 60 s
episodes (slices 4x longer) and with 5 s episodes, and a pool of 16 levels (5 s),
interleaved round by round (the same machine's moods for all); median and min of the
rounds. The commit's kernels compile into the temporary folder first (a minute).

``--calls`` times instead the two calls of a vector step that this work changed, the
world step (``step_batch_lights``) and the observation (``MixedObserver.step``), on
each tree's env after 100 steps of a new level every reset (60 s episodes): the same
worlds in both trees (the same seeds and actions, the same bits), ``--rounds`` rounds of
30 calls each, interleaved, in ``UMBRA_THREADS`` threads (default 1 here).

    python bench/procgen_ab.py [--base ee0a105] [--rounds 5] [--slice 1.0]
    python bench/procgen_ab.py --calls [--rounds 6]
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

NAME = "umbra_before"


def renamed_tree(commit: str, where: Path) -> None:
    """``commit``'s package, laid out as installed, under ``where / NAME``, imports renamed."""
    tar = where / "tree.tar"
    with open(tar, "wb") as f:
        subprocess.run(["git", "-C", str(ROOT), "archive", commit], check=True, stdout=f)
    src = where / "src"
    with tarfile.open(tar) as t:
        t.extractall(src, filter="data")
    pkg = where / NAME
    shutil.copytree(src / "umbra", pkg)
    for d in ("engine", "game", "levels", "shaders"):
        shutil.copytree(src / d, pkg / d)
    pat = re.compile(r"\bumbra(?=[.\s])")
    for py in pkg.rglob("*.py"):
        text = py.read_text(encoding="utf-8")
        py.write_text(pat.sub(NAME, text), encoding="utf-8")


class VecRow:
    """A Procgen vector env of package ``pkg`` (``umbra`` or :data:`NAME`) stepped as
    ``bench/sim.py``'s ``GymEnv`` steps one: a sample every step, autoreset, clocks
    staggered over the episode; ``ends`` counts the episodes that ended."""

    def __init__(self, pkg: str, slice_scale: float = 1.0, **kwargs):
        procgen = importlib.import_module(f"{pkg}.game.rl.procgen")
        DT = importlib.import_module(f"{pkg}.game.world.state").DT
        self.env = procgen.UmbraProcgenVectorEnv(num_envs=256, **kwargs)
        self.env.reset(seed=0)
        b, rng = self.env.batch, np.random.default_rng(0)
        frame = rng.integers(0, self.env.max_steps, len(b)).astype(b.frame.dtype)
        self.env.batch = type(b).of(**{**b.__dict__, "frame": frame, "time": frame * DT})
        self.env.action_space.seed(0)
        self.width, self.slice_scale, self.t, self.ends = 256, slice_scale, 0, 0

    def tick(self) -> None:
        self.t += 1
        _, _, term, trunc, _ = self.env.step(self.env.action_space.sample())
        self.ends += int(np.count_nonzero(term | trunc))


def measure_all(variants: dict, rounds: int, slice_s: float) -> dict:
    """Each variant's rates (ticks/s, world-ticks for vector rows), one per round."""
    rates = {k: [] for k in variants}
    for _ in range(rounds):
        for name, v in variants.items():
            v.tick()
            n, t0 = 0, time.perf_counter()
            span = slice_s * getattr(v, "slice_scale", 1.0)
            while True:
                v.tick()
                n += 1
                dt = time.perf_counter() - t0
                if dt >= span and n >= 3:
                    break
            rates[name].append(n * v.width / dt)
    return rates


def time_calls(pkgs: dict, rounds: int) -> None:
    """Print the median and min ms of the world step and the observation calls of each
    package's env (``--calls``; see the module docstring)."""
    calls = {}
    for tag, pkg in pkgs.items():
        v = VecRow(pkg)
        for _ in range(100):
            v.tick()
        env = v.env
        step = importlib.import_module(f"{pkg}.game.world.compiled.step").step_batch_lights
        DT = importlib.import_module(f"{pkg}.game.world.state").DT
        rng = np.random.default_rng(0)
        rows = np.column_stack([rng.uniform(-1, 1, (256, 2)), np.zeros((256, 3))])

        def call(env=env, step=step, DT=DT, rows=rows):
            b = env.batch
            t0 = time.perf_counter()
            after, lamps = step(b, rows)
            t1 = time.perf_counter()
            env.observer.step(b, after, env.reward_terms, DT, np.ones(256, bool),
                              env.max_steps, lamps)
            return t1 - t0, time.perf_counter() - t1

        call()
        calls[tag] = call
    got = {k: [] for k in calls}
    load0 = os.getloadavg()[0]
    for _ in range(rounds):
        for k, c in calls.items():
            got[k] += [c() for _ in range(30)]
    print(f"UMBRA_THREADS={os.environ['UMBRA_THREADS']}, load average {load0:.2f} at the "
          f"start, {os.getloadavg()[0]:.2f} at the end; ms a call, median (min)")
    print(f"{'tree':<14} {'world step':>14} {'observation':>14} {'both':>8}")
    for k, v in got.items():
        a = np.array(v) * 1e3
        md, mn = np.median(a, 0), a.min(0)
        print(f"{k:<14} {md[0]:>7.2f} ({mn[0]:.2f}) {md[1]:>7.2f} ({mn[1]:.2f}) "
              f"{np.median(a.sum(1)):>8.2f}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default="ee0a105", help="the commit to compare with")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--slice", type=float, default=1.0, help="seconds per row per round")
    ap.add_argument("--calls", action="store_true",
                    help="time the world step and observation calls instead of the rows")
    args = ap.parse_args(argv)
    from sim import MiniGrid

    with tempfile.TemporaryDirectory() as tmp:
        renamed_tree(args.base, Path(tmp))
        sys.path.insert(0, tmp)
        if args.calls:
            os.environ.setdefault("UMBRA_THREADS", "1")   # read when each stack is made
            time_calls({args.base: NAME, "this tree": "umbra"}, args.rounds)
            return
        rows = {"minigrid Empty-8x8": MiniGrid("MiniGrid-Empty-8x8-v0")}
        for label, kw in (("new level/reset, 60 s episodes", dict(slice_scale=4.0)),
                          ("new level/reset, 5 s episodes", dict(max_seconds=5.0)),
                          ("pool 16, 5 s episodes", dict(max_seconds=5.0, num_levels=16))):
            for pkg, tag in ((NAME, args.base), ("umbra", "this tree")):
                rows[f"{label}, {tag}"] = VecRow(pkg, **kw)
        for v in rows.values():   # compile or load every kernel before measuring (the
            for _ in range(40):     # copied tree compiles its own, some at a first path end)
                v.tick()
        load0 = os.getloadavg()[0]
        rates = measure_all(rows, args.rounds, args.slice)
        load1 = os.getloadavg()[0]
    mg = np.median(rates["minigrid Empty-8x8"])
    print(f"load average {load0:.2f} at the start, {load1:.2f} at the end; "
          f"{args.rounds} rounds")
    print(f"{'variant':<46} {'steps/s median':>15} {'(min)':>8} {'x Empty-8x8':>12} "
          f"{'resets/step':>12}")
    for k, r in rates.items():
        v, md = rows[k], float(np.median(r))
        ends = f"{v.ends / v.t:.3f}" if isinstance(v, VecRow) else ""
        print(f"{k:<46} {md:>15.0f} {min(r):>8.0f} {md / mg:>12.2f} {ends:>12}")
    for label in ("new level/reset, 60 s episodes", "new level/reset, 5 s episodes",
                  "pool 16, 5 s episodes"):
        a, b = rates[f"{label}, {args.base}"], rates[f"{label}, this tree"]
        ratio = [y / x for x, y in zip(a, b)]
        print(f"{label}: this tree / {args.base} per round "
              + " ".join(f"{q:.2f}" for q in ratio) + f", median {np.median(ratio):.2f}")


if __name__ == "__main__":
    main()

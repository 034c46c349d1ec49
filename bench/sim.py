"""Headless simulation throughput: Umbra's step against MiniGrid, single and batched.

Measures, interleaved in one process (each variant gets a time slice per round, several
rounds, median reported), so that a machine shared with other work slows every variant
alike and the ratios stay meaningful:

* MiniGrid Empty-8x8 and FourRooms (gymnasium + minigrid, random actions): steps/s,
  the baseline; and Umbra's own Gymnasium environment (``Umbra-v0`` on warehouse, random
  actions held 0.5 s), the like-for-like comparison with it;
* per shipped level: one world stepped alone (``umbra.game.world.step``: the B = 1 case of the
  compiled batched step), the reference step (``umbra.game.world.reference``, brute-force
  occlusion), and the compiled batched step at B = 1 ... 1024 (world-ticks/s, finished
  worlds reset in place as a vector environment does);
* box scaling: the stress layout with 16 guards and its crates merged or split into
  ~60 ... ~2000 boxes, single world and B = 256;
* guard scaling: the stress layout with 2, 4, 8 and 16 guards, single world and B = 256.

Inputs are random held moves (a new direction and stance per world every 0.5 s).
Prints a table with ratios to MiniGrid Empty-8x8 and writes a plot of world-ticks/s
against B (``--plot``). ``--profile`` prints cProfile's top lines of the reference and the
compiled step instead. ``run(quick, progress)`` is the entry point of ``umbra bench``.

    python bench/sim.py --plot sim_scaling.png
    python bench/sim.py --quick
    python bench/sim.py --profile
    python bench/sim.py --switches       # issue 20's rows only
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

LEVELS = ("tutorial", "warehouse", "courtyard", "stress")
BATCHES = (1, 4, 16, 64, 256, 1024)


# -- workloads ------------------------------------------------------------------------
class MiniGrid:
    def __init__(self, env_id: str):
        import gymnasium as gym
        import minigrid  # noqa: F401  (registers the environments)

        self.env = gym.make(env_id)
        self.env.reset(seed=0)
        self.rng = np.random.default_rng(0)
        self.width = 1

    def tick(self) -> None:
        _, _, term, trunc, _ = self.env.step(int(self.rng.integers(3)))
        if term or trunc:
            self.env.reset()


class UmbraEnv:
    """``gymnasium.make("Umbra-v0")`` stepped with random actions: the same wrappers and the
    same kind of loop as the MiniGrid baseline (observation, reward, reset included)."""

    def __init__(self, level: str):
        import gymnasium as gym

        import umbra.game.rl  # noqa: F401  (registers Umbra-v0)

        self.env = gym.make("Umbra-v0", level=level)
        self.env.reset(seed=0)
        self.env.action_space.seed(0)
        self.action = self.env.action_space.sample()
        self.t, self.width = 0, 1

    def tick(self) -> None:
        self.t += 1
        if self.t % 30 == 0:
            self.action = self.env.action_space.sample()
        _, _, term, trunc, _ = self.env.step(self.action)
        if term or trunc:
            self.env.reset()


class GymEnv:
    """A Gymnasium env (``gym.make``) or vector env (``gym.make_vec``, ``num_envs`` > 1)
    stepped as an agent's author would: ``action_space.sample()`` every step
    (``held=False``) or a sample held 0.5 s (``held=True``); vector envs autoreset.
    ``stagger``: :func:`stagger_clocks` after the reset; ``slice_scale``: this row's
    time slices are that many times :func:`measure`'s (rare, costly resets)."""

    def __init__(self, env_id: str, num_envs: int = 1, held: bool = False, plain: bool = False,
                 mode: str = "lean", stagger: bool = False, slice_scale: float = 1.0,
                 threads: int | None = None, sample_block: int | None = None, **kwargs):
        import gymnasium as gym

        import umbra.game.rl  # noqa: F401  (registers the environments)

        # UMBRA_GYM (read when built): plain, the paths before issue 23's lean step;
        # batched, the vector env's step before it was fused (session 5).
        # UMBRA_THREADS (read when built): the vector env's threads (None: the default).
        old = os.environ.get("UMBRA_GYM")
        old_threads = os.environ.pop("UMBRA_THREADS", None)
        os.environ["UMBRA_GYM"] = "plain" if plain else mode
        if threads is not None:
            os.environ["UMBRA_THREADS"] = str(threads)
        try:
            self.env = gym.make(env_id, **kwargs) if num_envs == 1 else \
                gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                             **kwargs)
        finally:
            if old is None:
                del os.environ["UMBRA_GYM"]
            else:
                os.environ["UMBRA_GYM"] = old
            os.environ.pop("UMBRA_THREADS", None)
            if old_threads is not None:
                os.environ["UMBRA_THREADS"] = old_threads
        self.vector = num_envs > 1
        self.env.reset(seed=0)
        if stagger:
            stagger_clocks(self.env.unwrapped, np.random.default_rng(0))
        if sample_block is not None:   # FlatDict's samples drawn ahead (1: one at a time)
            self.env.action_space.block = sample_block
        self.env.action_space.seed(0)
        self.action = self.env.action_space.sample()
        self.held, self.t, self.width = held, 0, num_envs
        self.ends = 0   # episodes ended (vector envs: they reset on the next step)
        self.slice_scale = slice_scale

    def tick(self) -> None:
        self.t += 1
        if not self.held or self.t % 30 == 0:
            self.action = self.env.action_space.sample()
        _, _, term, trunc, _ = self.env.step(self.action)
        if not self.vector:
            if term or trunc:
                self.ends += 1
                self.env.reset()
        else:
            self.ends += int(np.count_nonzero(term | trunc))


def stagger_clocks(env, rng) -> None:
    """Start every world of a vector env (``Umbra-v0``'s or ``Umbra-Procgen-v0``'s) at a
    uniform random frame of its episode (``frame`` and ``time``), as in a long run,
    where episodes no longer end together: truncations then come at their steady rate
    from the first step instead of all at once after ``max_seconds``."""
    from umbra.game.world.batch import WorldBatch
    from umbra.game.world.state import DT

    def staggered(b):
        frame = rng.integers(0, env.max_steps, len(b)).astype(b.frame.dtype)
        return WorldBatch.of(**{**b.__dict__, "frame": frame, "time": frame * DT})

    env.batch = staggered(env.batch)


def gym_variants() -> dict:
    """The Gymnasium API's rows (issue 23's targets): single and vector envs, random
    actions every step and held, generated levels; "plain" rows build the envs the
    session-4 way (``UMBRA_GYM=plain``), "batched" rows step Umbra-v0's vector env's worlds
    with the batched step (``UMBRA_GYM=batched``, session 5; Umbra-Procgen-v0's vector env
    has one way, its mixed batch), "leave" rows with session 7's fused step, which leaves
    a world whose guard's path ends to the batched step (``UMBRA_GYM=leave``); "1 sample a
    call": the action space draws each sample's numbers in its own generator call, as
    before session 8 (``FlatDict.block = 1``)."""
    return {
        "Umbra-v0 warehouse single, sampled, plain": GymEnv("Umbra-v0", plain=True,
                                                             level="warehouse"),
        "Umbra-v0 warehouse single, sampled, leave": GymEnv("Umbra-v0", mode="leave",
                                                             level="warehouse"),
        "Umbra-v0 warehouse single, sampled, 1 sample a call": GymEnv(
            "Umbra-v0", level="warehouse", sample_block=1),
        "Umbra-v0 warehouse single, sampled": GymEnv("Umbra-v0", level="warehouse"),
        "Umbra-v0 warehouse single, held": GymEnv("Umbra-v0", held=True, level="warehouse"),
        "Umbra-v0 warehouse vec 256, sampled, plain": GymEnv("Umbra-v0", 256, plain=True,
                                                              level="warehouse"),
        "Umbra-v0 warehouse vec 256, sampled, batched": GymEnv("Umbra-v0", 256, mode="batched",
                                                                level="warehouse"),
        "Umbra-v0 warehouse vec 256, sampled, leave": GymEnv("Umbra-v0", 256, mode="leave",
                                                              level="warehouse"),
        "Umbra-v0 warehouse vec 256, sampled, 1 thread": GymEnv("Umbra-v0", 256, threads=1,
                                                                 level="warehouse"),
        "Umbra-v0 warehouse vec 256, sampled": GymEnv("Umbra-v0", 256, level="warehouse"),
        "Umbra-v0 warehouse vec 256, held": GymEnv("Umbra-v0", 256, held=True, level="warehouse"),
        # 5 s episodes, so that worlds reset (onto new levels) within the measurement;
        # clocks staggered (random play rarely ends an episode before it is truncated:
        # unstaggered, every world would reset on one step, 300 steps in, which a
        # measurement reaches or not depending on its speed).
        "Procgen easy vec 256 pool 16, sampled": GymEnv(
            "Umbra-Procgen-v0", 256, num_levels=16, max_seconds=5.0, stagger=True),
        "Procgen easy vec 256 new level/reset, sampled": GymEnv(
            "Umbra-Procgen-v0", 256, max_seconds=5.0, stagger=True),
        # The env's default 60 s episodes (a long run's steady state), longer slices.
        "Procgen easy vec 256 new level/reset, 60 s episodes": GymEnv(
            "Umbra-Procgen-v0", 256, stagger=True, slice_scale=4.0),
    }


class _Inputs:
    """Random held inputs for B worlds: a new move and stance every 30 ticks; with
    ``use`` > 0, a fifth column holding use with that probability per draw."""

    def __init__(self, B: int, seed: int = 0, use: float = 0.0):
        self.rng = np.random.default_rng(seed)
        self.B, self.t, self.use = B, 0, use
        self.rows = self._draw()

    def _draw(self):
        a = self.rng.uniform(-np.pi, np.pi, self.B)
        cols = [np.cos(a), np.sin(a), np.zeros(self.B),
                (self.rng.random(self.B) < 0.5).astype(float)]
        if self.use:
            cols.append((self.rng.random(self.B) < self.use).astype(float))
        return np.column_stack(cols)

    def next(self):
        self.t += 1
        if self.t % 30 == 0:
            self.rows = self._draw()
        return self.rows


class Single:
    """One World stepped alone by ``step`` (compiled) or by the reference step."""

    def __init__(self, arena, reference: bool = False, use: float = 0.0):
        from umbra.game.world import new_world, step
        from umbra.game.world.reference import new_world_reference, step_reference

        self.new, self.step = (new_world_reference, step_reference) if reference else \
            (new_world, step)
        self.arena, self.seed = arena, 0
        self.world = self.new(arena, 0)
        self.inputs = _Inputs(1, use=use)
        self.width = 1

    def tick(self) -> None:
        self.world = self.step(self.world, self.inputs.next()[0])
        if self.world.status != "playing":
            self.seed += 1
            self.world = self.new(self.arena, self.seed)


class Batched:
    """B worlds stepped by ``step_batch``; finished ones reset in place."""

    def __init__(self, arena, B: int, use: float = 0.0, dark: bool = False):
        from dataclasses import replace

        from umbra.game.world.update import new_batch

        self.arena, self.width = arena, B
        self.batch = new_batch(arena, range(B))
        if dark:   # every switchable lamp put out: guards notice and walk to relight them
            on = self.batch.lamps_on.copy()
            on[:, arena.level.switch_lamps] = False
            self.batch = replace(self.batch, lamps_on=on)
        self.next_seed = B
        self.inputs = _Inputs(B, use=use)

    def tick(self) -> None:
        from umbra.game.world.batch import PLAYING
        from umbra.game.world.update import reset_where, step_batch

        b = step_batch(self.batch, self.inputs.next())
        done = b.status != PLAYING
        if done.any():
            k = int(done.sum())
            b = reset_where(b, done, range(self.next_seed, self.next_seed + k))
            self.next_seed += k
        self.batch = b


def _reference_arena(arena):
    """The arena with brute-force occlusion (the old algorithm) for the reference step."""
    from umbra.engine.occlusion import Occluders
    from umbra.game.world.arena import Arena

    occ = arena.occluders
    meshes = () if occ.mesh is None else (occ.mesh,)
    return Arena(**{**arena.__dict__, "occluders": Occluders(occ.box_min, occ.box_max, meshes=meshes,
                                                             broadphase="none")})


def switch_levels() -> dict:
    """Issue 20's levels: the warehouse as shipped, the warehouse with a switch on each
    of its two lamps (same boxes, guards and lights), the stress layout with 30
    switchable lamps of its 40 (``make_stress_level.py --switches 30``), and that layout
    with the switch lines left out (the same 40 lamps, none switchable)."""
    sys.path.insert(0, str(ROOT / "bench"))
    from make_stress_level import generate
    from umbra.game.level.loader import load_level_text

    text = (ROOT / "levels" / "warehouse.toml").read_text("utf-8")
    switched = text.replace('name = "aisle-lamp"\n', 'name = "aisle-lamp"\nswitch = [9.0, 7.0]\n')
    switched = switched.replace('name = "bay-lamp"\n', 'name = "bay-lamp"\nswitch = [20.0, 9.5]\n')
    assert switched.count("switch = ") == 2
    return {"warehouse": load_level_text(text, ROOT / "levels" / "warehouse.toml"),
            "warehouse+switches": load_level_text(switched, ROOT / "levels" / "warehouse-sw.toml"),
            "switches30": load_level_text(generate(switches=30),
                                          ROOT / "levels" / "switches30.toml"),
            # the same 40 lamps, boxes and guards without the switches
            "switches30 unswitched": load_level_text(
                "\n".join(ln for ln in generate(switches=30).splitlines()
                          if not ln.startswith("switch = ")),
                ROOT / "levels" / "switches30-unswitched.toml")}


def unculled_arena(level):
    """An arena of ``level`` whose compiled step tests every light at the player
    (:data:`umbra.game.world.compiled.tables.CULL` off for its tables): the old way."""
    from umbra.game.world.arena import Arena
    from umbra.game.world.compiled import tables

    A = Arena.from_level(level)
    old, tables.CULL = tables.CULL, False
    try:
        tables.kernels_of(A)   # built now, without culling
    finally:
        tables.CULL = old
    return A


def switch_table(rounds: int, slice_s: float, compare_cull: bool = False) -> dict:
    """Print issue 20's speed rows (one interleaved run, median of ``rounds``): the
    warehouse with and without switches and the 30-switch level with and without its
    switches, one world stepped alone, B = 1 and B = 256, and the 30-switch level at
    B = 256 starting with every switchable lamp out (guards noticing and relighting);
    inputs hold use one draw in five (the same inputs with and without switches).
    Ratios to MiniGrid Empty-8x8, and the cost of the switches. ``compare_cull`` adds the
    same rows stepped without the light culling (:func:`unculled_arena`)."""
    from umbra.game.world.arena import Arena

    variants = {"minigrid Empty-8x8": MiniGrid("MiniGrid-Empty-8x8-v0")}
    for name, level in switch_levels().items():
        A = Arena.from_level(level)
        variants[f"{name} single"] = Single(A, use=0.2)
        variants[f"{name} B=1"] = Batched(A, 1, use=0.2)
        variants[f"{name} B=256"] = Batched(A, 256, use=0.2)
        if name == "switches30":
            variants[f"{name} B=256, lamps out"] = Batched(A, 256, use=0.2, dark=True)
    if compare_cull:   # the same rows lit the old way (every light tested), in the same run
        for name, level in switch_levels().items():
            A = unculled_arena(level)
            variants[f"{name} single, no cull"] = Single(A, use=0.2)
            variants[f"{name} B=1, no cull"] = Batched(A, 1, use=0.2)
            variants[f"{name} B=256, no cull"] = Batched(A, 256, use=0.2)
            if name == "switches30":
                variants[f"{name} B=256, lamps out, no cull"] = Batched(A, 256, use=0.2,
                                                                        dark=True)
    rates = measure(variants, rounds=rounds, slice_s=slice_s)
    base = rates["minigrid Empty-8x8"]
    print(f"{'variant':<36} {'ticks/s':>12} {'x Empty-8x8':>12}")
    for k, r in rates.items():
        print(f"{k:<36} {r:>12.0f} {r / base:>12.2f}")
    for without, with_ in (("warehouse", "warehouse+switches"),
                           ("switches30 unswitched", "switches30")):
        for col in ("single", "B=1", "B=256"):
            a, b = rates[f"{without} {col}"], rates[f"{with_} {col}"]
            print(f"cost of the switches, {with_} {col}: {100 * (a / b - 1):+.1f} %")
    for k in rates:
        if k.endswith(", no cull"):
            print(f"light culling, {k[:-9]}: {rates[k[:-9]] / rates[k]:.2f}x the old way")
    return rates


def box_levels(guards: int = 16):
    """Stress layouts with 16 guards and ~60 / ~220 / ~870 / ~2000 boxes: each crate
    block as one box, as its 4 crates, or each crate split into 2 x 2 / 3 x 3."""
    sys.path.insert(0, str(ROOT / "bench"))
    from make_stress_level import generate
    from umbra.game.level.loader import load_level_text

    text = generate(guards=guards - 1)
    out = {}
    for label, mode in (("blocks", 0), ("crates", 1), ("split2", 2), ("split3", 3)):
        lines, res, i = text.splitlines(), [], 0
        seen_blocks = set()
        while i < len(lines):
            ln = lines[i]
            if ln == "[[box]]" and i + 1 < len(lines) and (m := re.match(
                    r'name = "crate-(\d+)-(\d+)-(\d)(\d)"', lines[i + 1])):
                mn = [float(v) for v in re.findall(r"[-\d.]+", lines[i + 2])]
                mx = [float(v) for v in re.findall(r"[-\d.]+", lines[i + 3])]
                col = lines[i + 4]
                i += 6
                key = (m.group(1), m.group(2))
                if mode == 0:
                    if key in seen_blocks:
                        continue
                    seen_blocks.add(key)
                    mx = [mn[0] + 3.9, 2.0, mn[2] + 3.9]
                    parts = [(mn, mx)]
                else:
                    k = mode
                    sx, sz = (mx[0] - mn[0]) / k, (mx[2] - mn[2]) / k
                    parts = [([mn[0] + a * sx, 0.0, mn[2] + c * sz],
                              [mn[0] + (a + 1) * sx, mx[1], mn[2] + (c + 1) * sz])
                             for a in range(k) for c in range(k)]
                for n, (p, q) in enumerate(parts):
                    res += ["[[box]]", f'name = "c-{key[0]}-{key[1]}-{m.group(3)}{m.group(4)}-{n}"',
                            f"min = [{p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}]",
                            f"max = [{q[0]:.3f}, {q[1]:.3f}, {q[2]:.3f}]", col, ""]
                continue
            res.append(ln)
            i += 1
        level = load_level_text("\n".join(res), ROOT / "levels" / f"stress-{label}.toml")
        out[f"stress-{label}"] = level
    return out


def guard_levels(counts=(2, 4, 8, 16)):
    """The stress layout with 2 ... 16 guards (the same boxes, lamps and floor)."""
    sys.path.insert(0, str(ROOT / "bench"))
    from make_stress_level import generate
    from umbra.game.level.loader import load_level_text

    return {g: load_level_text(generate(guards=g - 1), ROOT / "levels" / f"stress-g{g}.toml")
            for g in counts}


# -- measurement ----------------------------------------------------------------------
def measure(variants: dict, rounds: int, slice_s: float, progress=None,
            clock=time.perf_counter) -> dict:
    """Median ticks/s (world-ticks/s) per variant over interleaved rounds; ``clock``
    times the slices (``time.thread_time``: the CPU time of this thread, which waiting
    for a core on a loaded machine does not add to)."""
    rates = {k: [] for k in variants}
    total, done = rounds * len(variants), 0
    for r in range(rounds):
        for name, v in variants.items():
            v.tick()                                   # warm (first tick of a round)
            n, t0 = 0, clock()
            span = slice_s * getattr(v, "slice_scale", 1.0)
            while True:
                v.tick()
                n += 1
                dt = clock() - t0
                if dt >= span and n >= 3:
                    break
            rates[name].append(n * v.width / dt)
            done += 1
            if progress:
                progress(done, total, name)
    return {k: float(np.median(v)) for k, v in rates.items()}


def build_variants(quick: bool):
    from umbra.game.level import load_level
    from umbra.game.world.arena import Arena
    from umbra.paths import resolve_level

    v = {"minigrid Empty-8x8": MiniGrid("MiniGrid-Empty-8x8-v0"),
         "minigrid FourRooms": MiniGrid("MiniGrid-FourRooms-v0"),
         "Umbra-v0 warehouse (env step)": UmbraEnv("warehouse"), **gym_variants()}
    batches = (1, 16, 256) if quick else BATCHES
    for name in LEVELS:
        A = Arena.from_level(load_level(resolve_level(name)))
        v[f"{name} single"] = Single(A)
        v[f"{name} reference"] = Single(_reference_arena(A), reference=True)
        for B in batches:
            v[f"{name} B={B}"] = Batched(A, B)
    if not quick:
        for label, level in box_levels().items():
            A = Arena.from_level(level)
            nb = len(level.boxes)
            v[f"{label} ({nb} boxes) single"] = Single(A)
            v[f"{label} ({nb} boxes) B=256"] = Batched(A, 256)
        for g, level in guard_levels().items():
            A = Arena.from_level(level)
            v[f"stress-g{g} ({g} guards) single"] = Single(A)
            v[f"stress-g{g} ({g} guards) B=256"] = Batched(A, 256)
    return v


def run(quick: bool = False, progress=None) -> dict:
    """Sweep for ``umbra bench``: the table of rates and ratios, and the scaling curves."""
    variants = build_variants(quick)
    rates = measure(variants, rounds=2 if quick else 3, slice_s=0.15 if quick else 0.5,
                    progress=progress)
    base = rates["minigrid Empty-8x8"]
    rows = [[k, round(r, 1), round(r / base, 3)] for k, r in rates.items()]
    curves = []
    for name in LEVELS:
        pts = [(B, rates[f"{name} B={B}"]) for B in BATCHES if f"{name} B={B}" in rates]
        curves.append({"method": name, "points": pts, "default": None})
    # The baselines as flat lines over the same B range (one env each, not batched).
    for k in ("minigrid Empty-8x8", "minigrid FourRooms"):
        curves.append({"method": f"{k} (single env)", "points": [(1, rates[k]), (BATCHES[-1], rates[k])],
                       "default": None})
    return {"title": "Headless simulation",
            "tables": [{"name": "ticks/s (world-ticks/s for B > 1), ratio to MiniGrid Empty-8x8",
                        "columns": ["variant", "ticks/s", "x MiniGrid Empty-8x8"], "rows": rows}],
            "curves": curves, "rates": rates}


def plot(rates: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=110)
    for name in LEVELS:
        pts = [(B, rates[f"{name} B={B}"]) for B in BATCHES if f"{name} B={B}" in rates]
        if pts:
            ax.plot(*zip(*pts), marker="o", label=f"Umbra {name} (batched)")
    for k, ls in (("minigrid Empty-8x8", "--"), ("minigrid FourRooms", ":")):
        ax.axhline(rates[k], color="k", ls=ls, lw=1, label=f"{k} (single env)")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("worlds per batch B")
    ax.set_ylabel("world-ticks per second")
    ax.set_title("Umbra batched step vs MiniGrid (one process, interleaved)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)


def profile(ticks: int = 600) -> None:
    """cProfile top lines (tottime) of the old step and of both backends of the new one,
    warehouse and stress."""
    import cProfile
    import io
    import pstats

    from umbra.game.level import load_level
    from umbra.game.world.arena import Arena
    from umbra.paths import resolve_level

    for name in ("warehouse", "stress"):
        A = Arena.from_level(load_level(resolve_level(name)))
        for label, v in (("before (reference step)", Single(_reference_arena(A), reference=True)),
                         ("compiled backend (step = B=1 batch)", Single(A))):
            for _ in range(10):   # warm: imports, numba's cache load, first allocations
                v.tick()
            pr = cProfile.Profile()
            pr.enable()
            for _ in range(ticks):
                v.tick()
            pr.disable()
            s = io.StringIO()
            pstats.Stats(pr, stream=s).sort_stats("tottime").print_stats(10)
            print(f"### {name}, {label}, {ticks} ticks")
            print("\n".join(line for line in s.getvalue().splitlines()
                            if line.strip() and not line.startswith(("   Ordered", "   List"))))
            print()


def gym_table(rounds: int, slice_s: float, cpu: bool = False) -> dict:
    """Print the Gymnasium rows' rates and ratios to MiniGrid Empty-8x8 (one interleaved
    run; ``cpu``: slices timed in the process's CPU time, every thread's: a threaded
    row's rate is then its rate per CPU)."""
    variants = {"minigrid Empty-8x8": MiniGrid("MiniGrid-Empty-8x8-v0"), **gym_variants()}
    rates = measure(variants, rounds=rounds, slice_s=slice_s,
                    clock=time.process_time if cpu else time.perf_counter)
    if cpu:
        print("(slices timed in the process's CPU time, all its threads: threaded rows per CPU)")
    base = rates["minigrid Empty-8x8"]
    print(f"{'variant':<56} {'steps/s':>10} {'x Empty-8x8':>12} {'resets/step':>12}")
    for k, r in rates.items():
        v = variants[k]
        ends = f"{v.ends / v.t:.3f}" if getattr(v, "vector", False) and v.t else ""
        print(f"{k:<56} {r:>10.0f} {r / base:>12.2f} {ends:>12}")
    print("resets/step: episodes ended per step of the vector env over every step it took "
          "(each resets on the next step)")
    return rates


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer variants, shorter slices")
    ap.add_argument("--plot", type=Path, default=None, help="write the scaling plot (PNG)")
    ap.add_argument("--profile", action="store_true", help="print cProfile top lines instead")
    ap.add_argument("--gym", action="store_true",
                    help="only the Gymnasium API's rows (single and vector envs, sampled and "
                         "held actions, generated levels) beside MiniGrid")
    ap.add_argument("--switches", action="store_true",
                    help="only issue 20's rows: warehouse with and without switches, the "
                         "30-switch level, single, B=1 and B=256, beside MiniGrid")
    ap.add_argument("--no-cull-too", action="store_true",
                    help="with --switches: also the rows stepped without the light culling "
                         "(every light tested at the player, the old way), same run")
    ap.add_argument("--cpu-clock", action="store_true",
                    help="with --gym: time the slices in the process's CPU time, all "
                         "threads (a loaded machine's waits left out; threaded rows per CPU)")
    ap.add_argument("--rounds", type=int, default=None, help="rounds of time slices")
    ap.add_argument("--slice", type=float, default=None, help="seconds per variant per round")
    args = ap.parse_args(argv)
    if args.profile:
        profile()
        return
    if args.gym:
        gym_table(args.rounds or 3, args.slice or 1.0, args.cpu_clock)
        return
    if args.switches:
        switch_table(args.rounds or 40, args.slice or 0.08, args.no_cull_too)
        return

    def prog(done, total, name):
        print(f"\r[{done}/{total}] {name:<40}", end="", file=sys.stderr, flush=True)

    res = run(args.quick, prog)
    print(file=sys.stderr)
    rates = res["rates"]
    base, fr = rates["minigrid Empty-8x8"], rates["minigrid FourRooms"]
    print(f"{'variant':<36} {'ticks/s':>12} {'x Empty-8x8':>12} {'x FourRooms':>12}")
    for k, r in rates.items():
        print(f"{k:<36} {r:>12.0f} {r / base:>12.3f} {r / fr:>12.3f}")
    if args.plot:
        plot(rates, args.plot)
        print(f"plot: {args.plot}")


if __name__ == "__main__":
    main()

"""``umbra sim LEVEL``: play episodes headless (no window, no OpenGL) and report them.

::

    umbra sim warehouse                                   # the planner, seed 0
    umbra sim courtyard --policy random --episodes 8 --workers 2 --json runs.json
    umbra sim stress --policy rush --seconds 30
    umbra sim warehouse --save-inputs win.npy             # then: umbra play warehouse --replay win.npy
    umbra sim warehouse --policy capture --episodes 3 --save-inputs 'lose-{seed}.npy'
    umbra sim stress --policy random --episodes 64 --backend ray --workers 2
    umbra sim stress --policy random --episodes 1000 --backend ray --ray-address auto
    umbra sim warehouse --episodes 200 --heatmap heat.png

Prints one table row per episode (seed, outcome, game time, steps, highest light
meter reading, sightings) and a summary: outcomes, the win rate with its 95 % Wilson
interval, median times and how many episodes each guard caught. Episodes are played
in batched worlds (up to 256 episodes stepped together by one numpy program); a
progress bar goes to stderr once a run has taken a couple of seconds. Episodes use
seeds S, S+1, ..., S+N-1 and are reproducible: the same command prints the same table
for any ``--workers`` and either ``--backend`` (``ray``: one Ray task per chunk of
episodes, on a local Ray of ``--workers`` CPUs or, with ``--ray-address``, an existing
cluster; tasks carry the level's content and the job carries the game's packages).

``--heatmap PNG`` draws, on the level's plan, the time-averaged light field, how
densely the players' paths covered the floor, and where each caught episode ended.

``--save-inputs FILE`` writes the (T, 5) input rows ``[move_x, move_z, sprint, sneak, use]``
each episode played, one per 60 Hz step, as a ``.npy`` file: ``umbra play LEVEL
--replay FILE --seed S`` steps them again in the window, bit-identically. With several
episodes FILE must contain ``{seed}``, replaced by each episode's seed.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from umbra.cli import UserError
from umbra.commands import level_name
from umbra.paths import resolve_level

DEFAULT_SECONDS = 120.0
MAX_SEED = 2**63 - 1   # umbra.game.world.MAX_SEED, spelled here so the parser imports no game code


# umbra.game.sim.POLICIES, spelled here so that building the parser imports no game code.
POLICY_NAMES = ("planner", "idle", "random", "rush", "capture", "switcher")
BACKEND_NAMES = ("process", "ray")   # umbra.game.sim.BACKENDS


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "sim", help="play episodes headless with a scripted policy",
        description="Play a level headless (no window, no OpenGL) with a scripted policy "
                    "and print one row per episode and a summary.")
    p.add_argument("level", metavar="LEVEL", type=level_name,
                   help="level file or bundled level name")
    # Checked in cmd_sim, not by argparse choices, so a bad value is one line, exit 2.
    p.add_argument("--policy", default="planner", metavar="NAME",
                   help=f"{' | '.join(POLICY_NAMES)} (default planner)")
    p.add_argument("--episodes", type=int, default=1, metavar="N", help="episodes to play (default 1)")
    p.add_argument("--seed", type=int, default=0, metavar="S",
                   help="seed of the first episode; episode i uses S+i (default 0)")
    p.add_argument("--workers", type=int, default=1, metavar="K",
                   help="worker processes (default 1: run in this process)")
    p.add_argument("--backend", default="process", metavar="NAME",
                   help="process (default: a process pool of --workers) | ray (one Ray task "
                        "per episode; needs pip install 'umbra[ray]')")
    p.add_argument("--ray-address", default=None, metavar="ADDR",
                   help="with --backend ray: join this Ray cluster (e.g. auto, host:6379, "
                        "ray://host:10001) instead of starting a local Ray of --workers CPUs")
    p.add_argument("--seconds", type=float, default=DEFAULT_SECONDS, metavar="T",
                   help=f"game seconds before an episode ends as a timeout (default {DEFAULT_SECONDS:g})")
    p.add_argument("--json", type=Path, default=None, metavar="FILE",
                   help="also write every episode and the summary as JSON")
    p.add_argument("--heatmap", type=Path, default=None, metavar="PNG",
                   help="draw where episodes were caught, how densely paths covered the floor "
                        "and the time-averaged light field on the level's plan (runs in this "
                        "process: --workers 1, --backend process; needs matplotlib, "
                        "pip install 'umbra[plot]')")
    p.add_argument("--save-inputs", default=None, metavar="FILE",
                   help="write each episode's per-step input rows (T, 5) as .npy, for "
                        "`umbra play --replay`; with several episodes FILE must contain {seed}")
    p.set_defaults(func=cmd_sim)


def format_table(results) -> str:
    """The per-episode table printed by ``umbra sim``."""
    lines = [f"{'seed':>6}  {'outcome':<8}  {'time (s)':>8}  {'steps':>6}  {'max light':>9}  {'seen':>4}"]
    for r in results:
        lines.append(f"{r.seed:>6}  {r.status:<8}  {r.time:>8.2f}  {r.steps:>6}  "
                     f"{r.max_exposure:>9.3f}  {r.times_seen:>4}")
    return "\n".join(lines)


def format_summary(summary: dict, guards=()) -> str:
    """The summary lines: outcomes; win rate with its 95 % Wilson interval and median
    times; how many episodes each guard (``guards``: names, level order) caught."""
    mean = summary["mean_time_won"]
    lines = [f"won {summary['won']}/{summary['episodes']} (caught {summary['caught']}, "
             f"timeout {summary['timeout']}), mean time to escape "
             + ("-" if mean is None else f"{mean:.2f} s")]
    if summary.get("win_rate") is not None:
        lo, hi = summary["win_rate_ci95"]
        med, medw = summary["median_time"], summary["median_time_won"]
        lines.append(f"win rate {100 * summary['win_rate']:.1f} % (95 % Wilson interval "
                     f"{100 * lo:.1f}-{100 * hi:.1f} %), median time {med:.2f} s, median time to "
                     "escape " + ("-" if medw is None else f"{medw:.2f} s"))
        catches = summary.get("catches_per_guard", {})
        names = list(guards) + [n for n in catches if n not in guards]
        if names:
            lines.append("catches per guard: " + ", ".join(f"{n} {catches.get(n, 0)}" for n in names))
    return "\n".join(lines)


PROGRESS_DELAY = 2.0
"""Seconds before the progress bar appears (short runs print none)."""


def progress_bar(total: int, desc: str):
    """A tqdm bar on stderr, shown once the run has taken :data:`PROGRESS_DELAY` seconds."""
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="ep", file=sys.stderr, delay=PROGRESS_DELAY,
                dynamic_ncols=True, leave=True)


def check_json_out(path: Path) -> None:
    """UserError unless ``path`` can be written as the --json file (checked before running)."""
    if path.is_dir():
        raise UserError(f"--json {path}: is a folder, not a file")
    if not path.parent.is_dir():
        raise UserError(f"--json {path}: directory {path.parent} does not exist")
    existed = path.exists()
    try:
        with open(path, "a"):   # append: an existing file is not emptied before the run
            pass
    except OSError as exc:
        raise UserError(f"--json {path}: cannot write: {exc.strerror or exc}") from None
    if not existed:
        path.unlink(missing_ok=True)


def check_png_out(path: Path) -> None:
    """UserError unless ``path`` is a writable .png file name (checked before running)."""
    if path.suffix.lower() != ".png":
        raise UserError(f"--heatmap must end in .png, got {str(path)!r}")
    if path.is_dir():
        raise UserError(f"--heatmap {path}: is a folder, not a file")
    if not path.parent.is_dir():
        raise UserError(f"--heatmap {path}: directory {path.parent} does not exist")
    try:
        import matplotlib  # noqa: F401  (the heatmap's only extra dependency)
    except ImportError:
        raise UserError("--heatmap needs matplotlib: pip install 'umbra[plot]'") from None


def cmd_sim(args) -> int:
    from umbra.game.agents import POLICIES
    from umbra.game.level import LevelError
    from umbra.game.sim import load_arena, run_many, summarize

    if args.policy not in POLICIES:
        raise UserError(f"--policy must be one of {', '.join(POLICIES)}, got {args.policy!r}")
    if args.episodes < 1:
        raise UserError(f"--episodes must be >= 1, got {args.episodes}")
    if args.seed < 0:
        raise UserError(f"--seed must be >= 0, got {args.seed}")
    if args.seed + args.episodes - 1 > MAX_SEED:
        raise UserError(f"--seed: episode seeds S .. S+N-1 must be <= {MAX_SEED} (2**63 - 1), "
                        f"got {args.seed} .. {args.seed + args.episodes - 1}")
    if args.workers < 1:
        raise UserError(f"--workers must be >= 1, got {args.workers}")
    if args.backend not in BACKEND_NAMES:
        raise UserError(f"--backend must be one of {', '.join(BACKEND_NAMES)}, got {args.backend!r}")
    if args.ray_address is not None:
        if args.backend != "ray":
            raise UserError("--ray-address needs --backend ray")
        if not args.ray_address.strip():
            raise UserError("--ray-address must not be empty (use auto for the running cluster)")
    if args.backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise UserError("--backend ray needs Ray, which is not installed: "
                            "pip install 'umbra[ray]'") from None
    if not args.seconds > 0 or args.seconds != args.seconds or args.seconds == float("inf"):
        raise UserError(f"--seconds must be a positive number, got {args.seconds:g}")
    if args.json is not None:
        check_json_out(args.json)
    save = args.save_inputs
    if save is not None:
        if args.episodes > 1 and "{seed}" not in save:
            raise UserError("--save-inputs: with several episodes the file name must contain "
                            f"{{seed}} (e.g. inputs-{{seed}}.npy), got {save!r}")
        try:
            names = [Path(save.replace("{seed}", str(s)))
                     for s in range(args.seed, args.seed + args.episodes)]
        except ValueError as exc:
            raise UserError(f"--save-inputs {save!r}: {exc}") from None
        for n in names:
            if n.is_dir():
                raise UserError(f"--save-inputs {n}: is a folder, not a file")
            if not n.parent.is_dir():
                raise UserError(f"--save-inputs {n}: directory {n.parent} does not exist")
    path = resolve_level(args.level)
    try:
        arena = load_arena(path)
    except LevelError as exc:
        more = len(exc.errors) - 1
        raise UserError(exc.errors[0] + (f" (and {more} more; see `umbra level check`)" if more else "")) from None

    seeds = range(args.seed, args.seed + args.episodes)
    if args.heatmap is not None:
        if args.workers != 1 or args.backend != "process":
            raise UserError("--heatmap runs the episodes in this process: use --workers 1 "
                            "and --backend process")
        check_png_out(args.heatmap)

    bar = progress_bar(args.episodes, f"{arena.level.name} {args.policy}")

    def progress(done, total, r):
        bar.update(done - bar.n)

    try:
        if args.heatmap is not None:
            from umbra.game.sim.batched import Coverage, LightField, run_batch

            coverage, light = Coverage(arena.level), LightField(arena)
            results = []
            for a in range(0, args.episodes, 256):
                chunk = list(seeds)[a:a + 256]
                results += run_batch(path, args.policy, chunk, args.seconds, save is not None,
                                     progress=lambda d, n, base=a: progress(base + d, 0, None),
                                     coverage=coverage, light=light)
        else:
            results = run_many(path, args.policy, seeds, workers=args.workers,
                               max_seconds=args.seconds, progress=progress,
                               record_inputs=save is not None, backend=args.backend,
                               ray_address=args.ray_address)
    except ConnectionError as exc:   # ray.init could not reach --ray-address
        if args.backend != "ray":
            raise
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise UserError(f"--ray-address {args.ray_address or '(local)'}: {msg}") from None
    finally:
        bar.close()
    summary = summarize(results)
    print(f"{arena.level.name} ({path.name}), policy {args.policy}, {args.episodes} episode"
          f"{'s' if args.episodes != 1 else ''}, up to {args.seconds:g} s each")
    print(format_table(results))
    print(format_summary(summary, [g.name for g in arena.level.guards]))
    if args.heatmap is not None:
        from umbra.game.sim.heatmap import save_heatmap

        try:
            save_heatmap(args.heatmap, arena.level, coverage, light, results,
                         title=f"{arena.level.name}: {args.episodes} episodes, policy {args.policy}")
        except OSError as exc:
            raise UserError(f"--heatmap {args.heatmap}: cannot write: {exc.strerror or exc}") from None
        print(f"heatmap: {args.heatmap}")
    if save is not None:
        from umbra.game.sim import save_inputs

        for n, r in zip(names, results):
            try:
                save_inputs(n, r.inputs)
            except OSError as exc:
                raise UserError(f"--save-inputs {n}: cannot write: {exc.strerror or exc}") from None
        first = names[0]
        print(f"inputs saved: {', '.join(str(n) for n in names) if len(names) <= 3 else f'{len(names)} files'}; "
              f"replay with `umbra play {args.level} --replay {first} --seed {args.seed}`")
    if args.json is not None:
        doc = {"level": str(path), "policy": args.policy, "seconds": args.seconds,
               "episodes": [r.to_dict() for r in results], "summary": summary}
        try:
            args.json.write_text(json.dumps(doc, indent=2) + "\n")
        except OSError as exc:
            raise UserError(f"--json {args.json}: cannot write: {exc.strerror or exc}") from None
    return 0

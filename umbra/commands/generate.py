"""``umbra level generate``: draw fair levels (:mod:`umbra.game.level.generate`).

``umbra level generate --seed S [--size W H] [--guards N] [--lamps N] [--difficulty D]
--out FILE.toml`` writes the first draw of seed S that passes the fairness check
(:func:`umbra.game.sim.generated.generate_fair`) and says how many draws it tried;
``--count N --out-dir DIR`` writes seeds S .. S+N-1 as ``DIR/<difficulty>-<seed>.toml``
with a progress bar. Exit 1 when a seed has no fair draw within ``--tries``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from umbra.cli import UserError

MAX_COUNT = 100_000


def add_parser(sub) -> None:
    """The ``generate`` action of ``umbra level``."""
    g = sub.add_parser("generate", help="draw fair levels from the level generator",
                       description="Draw a level (rooms with doors, a corridor, crates, lamps, "
                                   "guards with patrols), play it with the fairness check of "
                                   "`umbra level check --beatable`, redraw with the next "
                                   "sub-seed until it is fair, and write it as TOML.")
    g.add_argument("--seed", type=int, default=0, help="generator seed (the first with --count)")
    g.add_argument("--size", type=float, nargs=2, default=None, metavar=("W", "H"),
                   help="world size in metres (default per difficulty: easy 16 12, "
                        "normal 24 16, hard 32 20)")
    g.add_argument("--guards", type=int, default=None, help="guards (default per difficulty)")
    g.add_argument("--lamps", type=int, default=None, help="static lamps (default per difficulty)")
    g.add_argument("--switches", type=int, default=0,
                   help="lamps with switches (not in the level format yet: must be 0)")
    g.add_argument("--difficulty", default="normal", metavar="{easy,normal,hard}",
                   help="easy, normal or hard: size, counts, guard speed and light, tuning")
    g.add_argument("--out", "-o", type=Path, default=None, help="level file to write (.toml)")
    g.add_argument("--count", type=int, default=None, metavar="N",
                   help="draw N levels (seeds S..S+N-1) into --out-dir")
    g.add_argument("--out-dir", type=Path, default=None, metavar="DIR",
                   help="folder for --count's files (created if missing)")
    g.add_argument("--tries", type=int, default=30, metavar="T",
                   help="most draws per seed before giving up")
    g.add_argument("--check-seeds", type=int, default=20, metavar="N",
                   help="episodes per policy of the fairness check (as check --seeds)")
    g.add_argument("--workers", type=int, default=1, metavar="W",
                   help="worker processes of the fairness check")
    g.set_defaults(func=cmd_generate)


def _writable_folder(folder: Path, option: str, create: bool) -> None:
    if create and not folder.exists():
        try:
            folder.mkdir(parents=True)
        except OSError as exc:
            raise UserError(f"{option} {folder}: cannot create: {exc.strerror or exc}") from None
    if not folder.is_dir():
        raise UserError(f"{option} {folder}: folder does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise UserError(f"{option} {folder}: folder is not writable")


def _check(args) -> None:
    if args.count is None:
        if args.out is None:
            raise UserError("--out FILE.toml is required (or --count N --out-dir DIR)")
        if args.out_dir is not None:
            raise UserError("--out-dir goes with --count; use --out for one level")
        if args.out.suffix.lower() != ".toml":
            raise UserError(f"--out must end in .toml, got {str(args.out)!r}")
        if args.out.is_dir():
            raise UserError(f"--out {args.out}: is a folder, not a file")
        _writable_folder(args.out.parent, "--out", create=False)
    else:
        if not 1 <= args.count <= MAX_COUNT:
            raise UserError(f"--count must be in 1..{MAX_COUNT}, got {args.count}")
        if args.out is not None or args.out_dir is None:
            raise UserError("--count writes into --out-dir DIR (not --out)")
        _writable_folder(args.out_dir, "--out-dir", create=True)
    for name, lo, hi in (("tries", 1, 10_000), ("check_seeds", 1, 1000), ("workers", 1, 64)):
        v = getattr(args, name)
        if not lo <= v <= hi:
            raise UserError(f"--{name.replace('_', '-')} must be in {lo}..{hi}, got {v}")


def _write(path: Path, text: str) -> None:
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise UserError(f"cannot write {path}: {exc.strerror or exc}") from None


def cmd_generate(args) -> int:
    from umbra.game.level.generate import GenerateError, spec
    from umbra.game.sim.generated import generate_fair

    _check(args)
    count = args.count or 1
    try:
        specs = [spec(args.seed + k, args.size, args.guards, args.lamps, args.switches,
                      args.difficulty) for k in range(count)]
    except GenerateError as exc:
        raise UserError(str(exc)) from None
    bar = None
    if args.count is not None:
        from umbra.commands.sim import progress_bar

        bar = progress_bar(count, "levels")
        bar.unit = "level"
    failed = 0
    for s in specs:
        got = generate_fair(s, tries=args.tries, seeds=args.check_seeds, workers=args.workers)
        out = args.out if args.count is None else args.out_dir / f"{s.difficulty}-{s.seed}.toml"
        if got.ok:
            _write(out, got.text)
            line = (f"{out}: seed {s.seed}: fair on draw {got.draw} ({got.tried} draw"
                    f"{'s' * (got.tried != 1)} tried): {got.fairness.line()}")
        else:
            failed += 1
            last = f"; last draw: {'; '.join(got.fairness.failures)}" if got.fairness else ""
            line = f"seed {s.seed}: no fair level in {got.tried} draws{last}"
        if bar is None:
            print(line, file=sys.stdout if got.ok else sys.stderr)
        else:
            bar.write(line, file=sys.stderr if not got.ok else sys.stdout)
            bar.update(1)
    if bar is not None:
        bar.close()
        print(f"{count - failed} of {count} levels written to {args.out_dir}",
              file=sys.stderr if failed else sys.stdout)
    return 1 if failed else 0

"""``umbra level check --beatable [--seeds N]``: play each valid level with four scripted
players and fail the ones that are not beatable (:mod:`umbra.game.sim.fairness`).

Prints one line per level with the planner's escape rate, how often rushing to the exit
is caught, how often standing still at the start is caught within 60 s and the random
walk's escape rate; then one line per broken rule. A level fails (exit code 1) when the
planner escapes in fewer than 95 % of the episodes or rushing escapes even once; the
idle and random rules are reported as warnings.
"""

from __future__ import annotations

import sys

from umbra.cli import UserError

MAX_SEEDS = 1000


def add_arguments(parser) -> None:
    """The ``--beatable``, ``--seeds`` and ``--workers`` options of ``umbra level check``."""
    parser.add_argument("--beatable", action="store_true",
                        help="also play each level with the planner, rush, idle and random "
                             "policies and fail it unless the planner escapes (>= 95%%) and "
                             "rushing is always caught")
    parser.add_argument("--seeds", type=int, default=20, metavar="N",
                        help="episodes per policy for --beatable (seeds 0..N-1, default 20)")
    parser.add_argument("--workers", type=int, default=1, metavar="W",
                        help="worker processes for --beatable (default 1)")
    parser.add_argument("--seconds", type=float, default=120.0, metavar="S",
                        help="game seconds of the planner, rush and random episodes "
                             "(default 120; idle always plays 60)")


def check_options(args) -> None:
    """Reject bad ``--seeds`` / ``--workers`` / ``--seconds`` before any level is played."""
    if not getattr(args, "beatable", False):
        return
    if not 1 <= args.seeds <= MAX_SEEDS:
        raise UserError(f"--seeds must be in 1..{MAX_SEEDS}, got {args.seeds}")
    if not 1 <= args.workers <= 64:
        raise UserError(f"--workers must be in 1..64, got {args.workers}")
    if not 0 < args.seconds <= 3600:
        raise UserError(f"--seconds must be in (0, 3600], got {args.seconds:g}")


def check(path, args) -> bool:
    """Play ``path`` and print its rates; False when it is not beatable."""
    from umbra.game.sim.fairness import fairness

    f = fairness(path, seeds=range(args.seeds), workers=args.workers,
                 episode_seconds=args.seconds)
    print(f"{path}: {f.line()}")
    for reason in f.failures:
        print(f"{path}: {'FAIL' if not f.beatable and ('planner' in reason or 'rushing' in reason) else 'warning'}: {reason}",
              file=sys.stderr)
    return f.beatable

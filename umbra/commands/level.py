"""``umbra level``: check level files, draw their top-down maps, watch them while editing.

``umbra level check LEVEL...`` validates each file (all of them, even after a bad one)
and prints one summary line per valid file or every error of a bad one; exit code 0
when all are valid, 1 otherwise. ``umbra level map LEVEL --out map.png`` draws the
level from above (see :mod:`umbra.game.view.levelmap`); a level with errors is drawn too,
with each error's place marked in red and listed beside the map
(:mod:`umbra.game.view.errormap`), and the command exits 1. ``umbra level watch LEVEL
[--out map.png]`` re-checks (and redraws) whenever the file or a mesh it names changes
(:class:`umbra.game.level.watch.FileWatch`), printing the errors, until Ctrl-C.
``umbra level generate`` draws fair levels (:mod:`umbra.commands.generate`).
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

from umbra.cli import UserError
from umbra.commands import add_level_argument, beatable, generate
from umbra.paths import bundled_levels, campaign_path, level_dir, level_not_found, resolve_level


def register(subparsers) -> None:
    p = subparsers.add_parser("level", help="check level files, draw level maps",
                              description="Check level files and draw top-down level maps.")
    sub = p.add_subparsers(dest="level_command", metavar="ACTION")
    p.set_defaults(func=lambda args: (p.print_help(), 0)[1])

    c = sub.add_parser("check", help="validate level files",
                       description="Validate level files; prints a summary per valid file "
                                   "and every error of the invalid ones. Exit 0 when all "
                                   "are valid, 1 when any is not.")
    c.add_argument("levels", nargs="+", metavar="LEVEL",
                   help="level file or bundled level name (e.g. warehouse)")
    beatable.add_arguments(c)
    c.set_defaults(func=cmd_check)

    m = sub.add_parser("map", help="draw a top-down map of a level as PNG",
                       description="Draw the level from above: geometry, exit, start, "
                                   "patrol routes and the floor footprint of every light.")
    add_level_argument(m)
    m.add_argument("--out", "-o", required=True, type=Path,
                   help="PNG file to write (must end in .png; its folder must exist)")
    m.add_argument("--scale", type=float, default=None, metavar="PX_PER_M",
                   help="pixels per metre (default: fit the level in about 1000 px)")
    m.set_defaults(func=cmd_map)

    w = sub.add_parser("watch", help="re-check (and redraw the map) whenever the level changes",
                       description="Check the level, then again whenever the file or a mesh "
                                   "file it names is saved, printing every error; with --out, "
                                   "redraw the map each time (errors marked in red). "
                                   "Runs until Ctrl-C.")
    add_level_argument(w)
    w.add_argument("--out", "-o", type=Path, default=None,
                   help="PNG map to redraw on each change (default: none, only print)")
    w.add_argument("--scale", type=float, default=None, metavar="PX_PER_M",
                   help="pixels per metre of the map (default: fit about 1000 px)")
    w.add_argument("--interval", type=float, default=0.5, metavar="S",
                   help="seconds between looks at the files")
    w.add_argument("--checks", type=int, default=None, metavar="N",
                   help="stop after N checks (default: run until Ctrl-C)")
    w.set_defaults(func=cmd_watch)

    generate.add_parser(sub)

    ls = sub.add_parser("list", help="list the bundled levels, the campaign's first in its order",
                        description="List the campaign's levels in play order with their "
                                    "difficulty (the planner's escape time, s, stored in "
                                    "levels/campaign.toml) and briefing, then the other bundled "
                                    "levels.")
    ls.add_argument("--measure", action="store_true",
                    help="measure each campaign level's difficulty again (headless planner "
                         "runs) and print it beside the stored number")
    ls.set_defaults(func=cmd_list)


def summary(level) -> str:
    size = level.world_max - level.world_min
    return (f"ok: {level.name!r}: {len(level.boxes)} boxes, {len(level.meshes)} meshes, "
            f"{len(level.lamps)} lamps, {len(level.guards)} guards, "
            f"world {size[0]:g} x {size[1]:g} m")


def _resolve(name) -> Path:
    """Resolve a level name; shown relative to the working directory when inside it."""
    path = resolve_level(name)
    try:
        return path.resolve().relative_to(Path.cwd().resolve()) if path.is_absolute() else path
    except ValueError:
        return path


def cmd_check(args) -> int:
    from umbra.game.level import LevelError, load_level

    beatable.check_options(args)
    bad = 0
    for name in args.levels:
        path = _resolve(name)
        if not path.exists():
            bad += 1
            print(level_not_found(name), file=sys.stderr)
            continue
        try:
            level = load_level(path)
        except LevelError as exc:
            bad += 1
            for line in exc.errors:
                print(line, file=sys.stderr)
            continue
        print(f"{path}: {summary(level)}")
        if getattr(args, "beatable", False) and not beatable.check(path, args):
            bad += 1
    if len(args.levels) > 1:
        print(f"{len(args.levels) - bad} of {len(args.levels)} level files valid",
              file=sys.stderr if bad else sys.stdout)
    return 1 if bad else 0


def check_png_out(out: Path) -> None:
    """``--out`` must name a .png file in an existing folder (like ``umbra render``)."""
    if out.suffix.lower() != ".png":
        raise UserError(f"--out must end in .png, got {str(out)!r}")
    if not out.parent.is_dir():
        raise UserError(f"output folder does not exist: {out.parent}")
    if out.is_dir():
        raise UserError(f"--out is a folder, not a file: {out}")


def _check_scale(scale) -> None:
    if scale is not None and not (0 < scale <= 400):
        raise UserError(f"--scale must be in (0, 400] pixels per metre, got {scale:g}")


def draw_map(path: Path, out: Path | None, scale=None):
    """Load ``path`` and, with ``out``, draw its map (errors marked when it has any).

    Returns ``(level or None, error or None, size or None)``."""
    from umbra.game.level import LevelError, load_level

    level = error = size = None
    try:
        level = load_level(path)
    except LevelError as exc:
        error = exc
    if out is None:
        return level, error, None
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    import pygame

    try:
        if error is None:
            from umbra.game.view.levelmap import save_map

            size = save_map(level, out, scale=scale)
        else:
            from umbra.game.view.errormap import save_error_map

            size = save_error_map(error, out, scale=scale, path=path)
    except OSError as exc:
        raise UserError(f"cannot write {out}: {exc.strerror or exc}") from None
    except pygame.error as exc:  # pygame.image.save reports an unwritable file this way
        raise UserError(f"cannot write {out}: {str(exc).strip() or 'pygame error'}") from None
    return level, error, size


def cmd_map(args) -> int:
    _check_scale(args.scale)
    check_png_out(args.out)
    path = _resolve(args.level)
    level, error, size = draw_map(path, args.out, args.scale)
    if error is not None:
        for line in error.errors:
            print(line, file=sys.stderr)
        n = len(error.errors)
        marked = sum(p is not None for p in error.places)
        print(f"{args.out}: {size[0]} x {size[1]} px map with {n} error{'s' * (n != 1)} "
              f"({marked} marked on the map)", file=sys.stderr)
        return 1
    print(f"{args.out}: {size[0]} x {size[1]} px map of {level.name!r}")
    return 0


def cmd_watch(args) -> int:
    from umbra.game.level.watch import FileWatch

    _check_scale(args.scale)
    if args.out is not None:
        check_png_out(args.out)
    if not (math.isfinite(args.interval) and 0.01 <= args.interval <= 3600):
        raise UserError(f"--interval must be in 0.01..3600 seconds, got {args.interval:g}")
    if args.checks is not None and args.checks < 1:
        raise UserError(f"--checks must be >= 1, got {args.checks}")
    path = _resolve(args.level)
    watch = FileWatch(path, min_interval=0.0)
    done = 0
    try:
        while True:
            level, error, _ = draw_map(path, args.out, args.scale)
            stamp = time.strftime("%H:%M:%S")
            if error is None:
                print(f"[{stamp}] {path}: {summary(level)}", flush=True)
            else:
                n = len(error.errors)
                print(f"[{stamp}] {path}: {n} error{'s' * (n != 1)}", flush=True)
                for line in error.errors:
                    print(line, flush=True)
            if args.out is not None:
                print(f"[{stamp}] map written to {args.out}", flush=True)
            done += 1
            if args.checks is not None and done >= args.checks:
                return 0 if error is None else 1
            while not watch.changed():
                time.sleep(args.interval)
    except KeyboardInterrupt:
        return 0


def cmd_list(args) -> int:
    from umbra.game.level import LevelError, load_level
    from umbra.game.level.campaign import load_campaign

    campaign = load_campaign(campaign_path())
    print(f"campaign ({len(campaign.levels)} levels; difficulty = the planner's escape time, s):")
    for i, c in enumerate(campaign.levels, 1):
        measured = ""
        if getattr(args, "measure", False):
            from umbra.game.sim.difficulty import difficulty

            measured = f" (measured {difficulty(c.path):6.2f})"
        print(f"{i:2d}. {c.key:12s} difficulty {c.difficulty:6.2f}{measured}  {c.briefing}")
    others = [level_dir() / f"{n}.toml" for n in bundled_levels() if n not in campaign.keys()]
    if others:
        print("other levels:")
    for path in others:
        try:
            print(f"    {path.stem:12s} {summary(load_level(path))}")
        except LevelError as exc:
            print(f"    {path.stem:12s} INVALID ({len(exc.errors)} errors)")
    return 0

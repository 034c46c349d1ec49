"""``umbra level``: check level files and draw their top-down maps.

``umbra level check LEVEL...`` validates each file (all of them, even after a bad one)
and prints one summary line per valid file or every error of a bad one; exit code 0
when all are valid, 1 otherwise. ``umbra level map LEVEL --out map.png`` draws the
level from above (see :mod:`game.view.levelmap`).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from umbra.cli import UserError
from umbra.commands import add_level_argument
from umbra.paths import level_dir, resolve_level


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

    ls = sub.add_parser("list", help="list the bundled levels")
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
    from game.level import LevelError, load_level

    bad = 0
    for name in args.levels:
        path = _resolve(name)
        try:
            level = load_level(path)
        except LevelError as exc:
            bad += 1
            for line in exc.errors:
                print(line, file=sys.stderr)
            continue
        print(f"{path}: {summary(level)}")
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


def cmd_map(args) -> int:
    from game.level import load_level

    if args.scale is not None and not (0 < args.scale <= 400):
        raise UserError(f"--scale must be in (0, 400] pixels per metre, got {args.scale:g}")
    check_png_out(args.out)
    level = load_level(_resolve(args.level))
    from game.view.levelmap import save_map

    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    import pygame

    try:
        size = save_map(level, args.out, scale=args.scale)
    except OSError as exc:
        raise UserError(f"cannot write {args.out}: {exc.strerror or exc}") from None
    except pygame.error as exc:  # pygame.image.save reports an unwritable file this way
        raise UserError(f"cannot write {args.out}: {str(exc).strip() or 'pygame error'}") from None
    print(f"{args.out}: {size[0]} x {size[1]} px map of {level.name!r}")
    return 0


def cmd_list(args) -> int:
    from game.level import LevelError, load_level

    for path in sorted(level_dir().glob("*.toml")):
        try:
            print(f"{path.stem:12s} {summary(load_level(path))}")
        except LevelError as exc:
            print(f"{path.stem:12s} INVALID ({len(exc.errors)} errors)")
    return 0

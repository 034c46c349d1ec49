"""The ``umbra`` command line.

Each command lives in its own module under :mod:`umbra.commands` and exposes
``register(subparsers)``, which adds its parser and sets ``func`` (called with the parsed
arguments, returning an exit code). Only commands whose module exists are listed, so
``umbra --help`` never advertises something that is not built.

Bad input (a broken level, a bad option) ends in a one-line message and a non-zero exit
code, never a traceback: commands raise :class:`UserError` (or ``LevelError``) for it.
"""

from __future__ import annotations

import argparse
import importlib
import sys

# Order of appearance in --help.
COMMAND_MODULES = ("play", "level", "render", "sim", "bench")


# Defined in its own module so that `python -m umbra.cli` (which loads this file as
# __main__) and the commands share one UserError class.
from umbra.errors import UserError  # noqa: E402  (re-exported for the commands)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="umbra",
        description="Umbra: a stealth game lit by ambient occlusion and volumetric spotlights.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f"umbra.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"umbra.commands.{name}":
                continue  # not built yet: not listed
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``umbra`` console script."""
    from game.level import LevelError

    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except (UserError, LevelError) as exc:
        print(f"umbra {args.command}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())

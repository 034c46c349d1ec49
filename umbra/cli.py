"""The ``umbra`` command line.

Each command lives in its own module under :mod:`umbra.commands` and exposes
``register(subparsers)``, which adds its parser and sets ``func`` (called with the parsed
arguments, returning an exit code). Only commands whose module exists are listed, so
``umbra --help`` never advertises something that is not built.

Bad input (a broken level, a bad option) ends in a one-line message and a non-zero exit
code, never a traceback: commands raise :class:`UserError` (or ``LevelError``) for it,
and argparse's own errors are one line too (:class:`Parser`), also for option values
that start with ``-`` (:func:`join_dash_values`). Every option's default is in its
``--help`` (:class:`HelpFormatter`).
"""

from __future__ import annotations

import argparse
import importlib
import sys

# Order of appearance in --help.
COMMAND_MODULES = ("play", "edit", "level", "render", "sim", "bench")


# Defined in its own module so that `python -m umbra.cli` (which loads this file as
# __main__) and the commands share one UserError class.
from umbra.errors import UserError  # noqa: E402  (re-exported for the commands)


class HelpFormatter(argparse.HelpFormatter):
    """Help that states every option's default: ``(default: X)`` is appended to a help
    text that does not already mention its default."""

    def _get_help_string(self, action):
        text = action.help or ""
        field = getattr(action, "settings_field", None)
        if field is not None:
            # A renderer setting: its default is RenderSettings' (imported only for --help:
            # parsing must not import umbra.engine.gl for headless commands).
            from umbra.engine.gl.settings import RenderSettings

            return text + f" (default {getattr(RenderSettings(), field)})"
        if action.default is argparse.SUPPRESS or action.required or not action.option_strings:
            return text
        if "default" in text or action.nargs == 0:
            return text
        if action.default is None:
            return text + " (default: none)"
        return text + " (default: %(default)s)"


class Parser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line: ``umbra COMMAND: message``."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):
        message = message.removeprefix("argument LEVEL: ")
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


def version() -> str:
    """The installed distribution's version (the checkout's pyproject.toml otherwise)."""
    from importlib import metadata

    try:
        return metadata.version("umbra")
    except metadata.PackageNotFoundError:
        import tomllib
        from pathlib import Path

        pyproject = Path(__file__).resolve().parent.parent / "pyproject.toml"
        return tomllib.loads(pyproject.read_text("utf-8"))["project"]["version"]


def _walk(parser):
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _walk(sub)


def join_dash_values(parser: argparse.ArgumentParser, argv: list[str]) -> list[str]:
    """Let an option's value start with ``-``: ``--size -5x10`` becomes ``--size=-5x10``.

    argparse takes ``-5x10`` (or ``-1e300``) for an option and prints its usage; joined,
    the value reaches the command, which says in one line why it is bad."""
    takes_value, known = set(), set()
    for p in _walk(parser):
        for action in p._actions:
            known.update(action.option_strings)
            if action.option_strings and action.nargs is None and \
                    isinstance(action, (argparse._StoreAction, argparse._AppendAction)):
                takes_value.update(action.option_strings)
    out, i = [], 0
    while i < len(argv):
        tok = argv[i]
        nxt = argv[i + 1] if i + 1 < len(argv) else None
        if tok in takes_value and nxt is not None and nxt.startswith("-") and \
                nxt not in known and nxt != "--" and nxt.split("=", 1)[0] not in known:
            out.append(f"{tok}={nxt}" if tok.startswith("--") else tok + nxt)
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="umbra",
        description="Umbra: a stealth game lit by ambient occlusion and volumetric spotlights.",
    )
    parser.add_argument("--version", action="version", version=f"umbra {version()}")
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
    from umbra.game.level import LevelError

    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = parser.parse_args(join_dash_values(parser, argv))
    except SystemExit as exc:   # --help, --version, or a one-line usage error
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    name = " ".join(n for n in (args.command, getattr(args, "level_command", None)) if n)
    try:
        return int(args.func(args) or 0)
    except (UserError, LevelError) as exc:
        print(f"umbra {name}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())

"""One module per ``umbra`` command; each exposes ``register(subparsers)``."""

import argparse

from umbra.paths import DEFAULT_LEVEL, level_not_found, resolve_level


def level_name(text: str) -> str:
    """argparse type of a LEVEL: the text unchanged, or a one-line error with a
    did-you-mean when it is neither a file nor a bundled level (checked while parsing,
    so before any window or GL context opens)."""
    if not resolve_level(text).exists():
        raise argparse.ArgumentTypeError(level_not_found(text))
    return text


def add_level_argument(parser) -> None:
    """The optional LEVEL positional shared by the commands that open one level."""
    parser.add_argument("level", nargs="?", default=DEFAULT_LEVEL, metavar="LEVEL",
                        type=level_name,
                        help=f"level file or bundled level name (default {DEFAULT_LEVEL})")

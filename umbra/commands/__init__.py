"""One module per ``umbra`` command; each exposes ``register(subparsers)``."""

from umbra.paths import DEFAULT_LEVEL


def add_level_argument(parser) -> None:
    """The optional LEVEL positional shared by the commands that open one level."""
    parser.add_argument("level", nargs="?", default=DEFAULT_LEVEL, metavar="LEVEL",
                        help=f"level file or bundled level name (default {DEFAULT_LEVEL})")

"""F5 / ``--watch``: load the level file again, keep playing the old one on error.
"""

from __future__ import annotations

from umbra.game.level.checker import LevelError
from umbra.game.level.loader import load_level
from umbra.game.world import Arena, new_world


def reload_level(path, seed: int = 0):
    """Load the level file again for F5.

    Returns
    -------
    (arena, world, None) on success, or (None, None, message) when the file no longer
    loads (the caller keeps playing the old level and shows the message).
    """
    try:
        arena = Arena.from_level(load_level(path))
    except LevelError as exc:
        return None, None, "reload failed (still playing the old level):\n" + str(exc)
    except Exception as exc:  # a mesh file that fails to parse, etc.
        return None, None, f"reload failed (still playing the old level): {type(exc).__name__}: {exc}"
    return arena, new_world(arena, seed=seed), None

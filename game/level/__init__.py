"""The level: the typed immutable model, the TOML loader and its errors, tuning, walk grid.

Holds :class:`Level` and its parts (:mod:`game.level.model`), per-level gameplay
constants (:mod:`game.level.tuning`), the loader (:func:`load_level`, which collects
every problem into one :class:`LevelError`; sections read in :mod:`game.level.sections`,
geometry checked in :mod:`game.level.geometry`, limits in :mod:`game.level.limits`) and
the walk grid (:mod:`game.level.walkgrid`: static floor geometry derived from the level,
on which the loader proves the exit reachable). Imports only :mod:`engine` (no GL),
numpy, scipy and trimesh; nothing else in :mod:`game`.
"""

from game.level.checker import LevelError
from game.level.limits import GUARD_LIGHT_DEFAULTS
from game.level.loader import load_level, load_level_text
from game.level.model import Box, Guard, GuardLight, Lamp, Level, MeshInstance
from game.level.tuning import Tuning

__all__ = ["Box", "GUARD_LIGHT_DEFAULTS", "Guard", "GuardLight", "Lamp", "Level", "LevelError",
           "MeshInstance", "Tuning", "load_level", "load_level_text"]

"""The level: the typed immutable model, the TOML loader and its errors, tuning, walk grid.

Holds :class:`Level` and its parts (:mod:`umbra.game.level.model`), per-level gameplay
constants (:mod:`umbra.game.level.tuning`), the loader (:func:`load_level`, which collects
every problem into one :class:`LevelError`; sections read in :mod:`umbra.game.level.sections`,
geometry checked in :mod:`umbra.game.level.geometry`, limits in :mod:`umbra.game.level.limits`) and
the walk grid (:mod:`umbra.game.level.walkgrid`: static floor geometry derived from the level,
on which the loader proves the exit reachable). Imports only :mod:`engine` (no GL),
numpy, scipy and trimesh; nothing else in :mod:`game`.
"""

from umbra.game.level.checker import LevelError
from umbra.game.level.limits import GUARD_LIGHT_DEFAULTS
from umbra.game.level.loader import load_level, load_level_text
from umbra.game.level.model import Box, Guard, GuardLight, Lamp, Level, MeshInstance
from umbra.game.level.tuning import Tuning

__all__ = ["Box", "GUARD_LIGHT_DEFAULTS", "Guard", "GuardLight", "Lamp", "Level", "LevelError",
           "MeshInstance", "Tuning", "load_level", "load_level_text"]

"""Limits and defaults of the level format: every cap, range and default the loader applies.

``docs/levels.md`` documents the same numbers (a test keeps the two in step).
"""

from __future__ import annotations

from typing import Any

MAX_WORLD_SIZE = 500.0
"""Largest world side (m): keeps the walk grid (and a typo like 1e9) bounded."""

MAX_COORD = 1.0e5
"""Largest absolute coordinate accepted anywhere (m)."""

MAX_NAME_LENGTH = 80
"""Longest level name or object name (characters)."""
MAX_DESCRIPTION_LENGTH = 500
"""Longest level description (characters)."""
MAX_PATH_LENGTH = 1024
"""Longest mesh file name (characters)."""

DEFAULT_BOX_COLOR = (0.5, 0.5, 0.5)
DEFAULT_FLOOR_COLOR = (0.45, 0.44, 0.42)
DEFAULT_LAMP_COLOR = (1.0, 1.0, 1.0)
DEFAULT_MESH_COLOR = (0.6, 0.6, 0.6)

GUARD_LIGHT_DEFAULTS: dict[str, Any] = {
    "outer_angle": 22.0,      # degrees
    "inner_angle": 14.0,      # degrees
    "range": 9.0,             # m
    "intensity": 18.0,
    "height": 1.4,            # m above the floor
    "pitch": 25.0,            # degrees below horizontal
    "color": (1.0, 0.95, 0.85),
    "sweep_angle": 15.0,      # degrees, amplitude of the side-to-side sweep
    "sweep_period": 4.0,      # s
}
"""Defaults of the ``[guard.light]`` table (the whole table may be omitted)."""

GUARD_DEFAULT_SPEED = 1.2
GUARD_MAX_SPEED = 10.0

# Tuning fields that may be 0 (the others must be > 0, or >= their lower bound below).
TUNING_MAY_BE_ZERO = {"see_threshold", "decay_rate", "peripheral_margin", "close_radius",
                      "noise_radius", "search_time", "suspicious_at",
                      "use_seconds", "switch_noise", "relight_seconds"}

PLAYER_MAX_SPEED = 20.0
"""Fastest player speed (m/s) a level may set: walk, sneak and sprint."""

# Accepted range (lo, hi) of every [tuning] field, both ends inclusive, except that a
# lower bound of 0 is exclusive for the fields not in TUNING_MAY_BE_ZERO. Units as in
# umbra.game.level.tuning: m, m/s, s, degrees, meter levels; docs/levels.md lists the same table.
TUNING_BOUNDS: dict[str, tuple[float, float]] = {
    "see_threshold": (0.0, 1000.0),       # irradiance
    "fill_rate": (0.0, 100.0),            # meter per s
    "decay_rate": (0.0, 100.0),           # meter per s
    "falloff_distance": (0.0, 1000.0),    # m
    "suspicious_at": (0.0, 1000.0),       # meter level (also <= alert_at)
    "alert_at": (0.0, 1000.0),            # meter level
    "suspicious_gain": (0.0, 100.0),      # fill-rate multiplier while suspicious
    "peripheral_margin": (0.0, 90.0),     # degrees
    "view_distance": (0.0, 1000.0),       # m
    "close_radius": (0.0, 100.0),         # m
    "noise_radius": (0.0, 1000.0),        # m
    "search_time": (0.0, 3600.0),         # s
    "walk_speed": (0.0, PLAYER_MAX_SPEED),    # m/s
    "sneak_speed": (0.0, PLAYER_MAX_SPEED),   # m/s
    "sprint_speed": (0.0, PLAYER_MAX_SPEED),  # m/s
    "sneak_visibility": (0.0, 100.0),     # fill-rate multiplier
    "walk_visibility": (0.0, 100.0),
    "sprint_visibility": (0.0, 100.0),
    "player_radius": (0.05, 2.0),         # m
    "player_height": (0.2, 3.0),          # m (the head point is 0.1 m below the top)
    "sneak_height": (0.2, 3.0),           # m
    "guard_eye_height": (0.1, 3.0),       # m
    "guard_turn_rate": (0.0, 3600.0),     # degrees per s
    "guard_turn_stop": (0.0, 180.0),      # degrees
    "investigate_speed": (0.0, GUARD_MAX_SPEED),  # m/s, as a guard's patrol speed
    "suspicious_pause": (0.0, 60.0),      # s
    "search_radius": (0.0, 100.0),        # m
    "use_radius": (0.05, 10.0),           # m, player centre to a lamp's switch
    "use_seconds": (0.0, 10.0),           # s the player stands still at a switch
    "switch_noise": (0.0, 1000.0),        # m, a switch is heard within it
    "relight_seconds": (0.0, 60.0),       # s a guard takes to relight a lamp
}

# -- untrusted input: caps on what a level file may make the loader do ----------------
# Level files are shared between people, so a file must not be able to make the loader
# read anything outside its folder, parse a huge mesh, or build unbounded arrays.
MAX_LEVEL_BYTES = 4 * 1024 * 1024
"""Largest level file (bytes); a bigger file is refused before it is read."""
MAX_MESH_BYTES = 32 * 1024 * 1024
"""Largest mesh file (bytes); checked with ``stat`` before it is opened."""
MAX_MESH_TRIANGLES = 200_000
"""Most triangles of one mesh file: estimated from the file's header or face lines
before trimesh parses it, and checked again after."""
MESH_SUFFIXES = (".obj", ".glb", ".gltf", ".stl", ".ply", ".off")
"""Mesh file types a level may name."""
MAX_BOXES = 5000
MAX_MESHES = 64
MAX_LAMPS = 256
MAX_GUARDS = 256
MAX_PATROL_POINTS = 5000
"""Caps of the arrays of a level: ``[[box]]``, ``[[mesh]]``, ``[[lamp]]``, ``[[guard]]``
tables and points of one ``guard.patrol``."""
MAX_ARRAY = {"box": MAX_BOXES, "mesh": MAX_MESHES, "lamp": MAX_LAMPS, "guard": MAX_GUARDS}

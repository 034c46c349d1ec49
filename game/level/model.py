"""The typed, immutable level model that every layer reads.

A level file (TOML, see ``docs/levels.md``) is parsed and validated by
:mod:`umbra.game.level.loader` into a :class:`Level`. Everything downstream (the
renderer's frame description, the simulation, the map) reads these objects and never
the TOML. Geometry conventions: metres, right-handed, y up; the floor is the plane
y = 0 and 2D points in the level file are (x, z) floor coordinates. Angles are degrees
in the file and radians here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from umbra.engine.cone import Spotlight
from umbra.game.level.tuning import Tuning


def read_only(a, dtype=np.float64) -> np.ndarray:
    arr = np.array(a, dtype=dtype)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Box:
    """A named axis-aligned box (wall, crate, pillar). ``min``/``max`` are (3,) corners."""

    name: str
    min: np.ndarray
    max: np.ndarray
    color: np.ndarray


@dataclass(frozen=True, eq=False)
class MeshInstance:
    """A mesh file placed in the level; ``vertices`` are already in world coordinates."""

    name: str
    path: Path
    position: np.ndarray
    yaw: float
    scale: float
    color: np.ndarray
    vertices: np.ndarray  # (V, 3) world coordinates
    faces: np.ndarray     # (F, 3) int

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.vertices.min(axis=0), self.vertices.max(axis=0)


@dataclass(frozen=True, eq=False)
class Lamp:
    """A static spotlight of the level.

    ``switch`` is the (2,) floor point (x, z) of the lamp's switch, or None for a lamp
    that cannot be switched; ``on`` is its state when the level starts (a lamp without
    a switch is always on).
    """

    name: str
    light: Spotlight
    switch: np.ndarray | None = None
    on: bool = True


@dataclass(frozen=True, eq=False)
class GuardLight:
    """The spotlight a guard carries, relative to the guard.

    ``height`` is the hand height above the floor (m), ``pitch`` the downward tilt
    (radians), ``sweep_angle`` the amplitude of the side-to-side sweep (radians) and
    ``sweep_period`` its period (s).
    """

    outer_angle: float
    inner_angle: float
    range: float
    intensity: float
    color: np.ndarray
    height: float
    pitch: float
    sweep_angle: float
    sweep_period: float


@dataclass(frozen=True, eq=False)
class Guard:
    """A patrolling guard. ``patrol`` is (K, 2) floor points, ``mode`` 'loop' or 'pingpong'."""

    name: str
    patrol: np.ndarray
    mode: str
    speed: float
    light: GuardLight


@dataclass(frozen=True, eq=False)
class Level:
    """A loaded, validated level."""

    path: Path
    name: str
    description: str
    world_min: np.ndarray   # (2,) floor rectangle (x, z)
    world_max: np.ndarray   # (2,)
    floor_color: np.ndarray
    ambient: float
    boxes: tuple[Box, ...]
    meshes: tuple[MeshInstance, ...]
    lamps: tuple[Lamp, ...]
    player_start: np.ndarray  # (2,)
    exit_min: np.ndarray      # (2,) exit zone rectangle on the floor
    exit_max: np.ndarray
    guards: tuple[Guard, ...]
    tuning: Tuning = field(default_factory=Tuning)

    @cached_property
    def box_min(self) -> np.ndarray:
        """(B, 3) minimum corners of all boxes, in file order."""
        return read_only(np.array([b.min for b in self.boxes]).reshape(-1, 3))

    @cached_property
    def box_max(self) -> np.ndarray:
        """(B, 3) maximum corners of all boxes, in file order."""
        return read_only(np.array([b.max for b in self.boxes]).reshape(-1, 3))

    @cached_property
    def lamps_on_at_start(self) -> np.ndarray:
        """(L,) bool: each lamp's state when the level starts, in file order."""
        return read_only([bool(lp.on) for lp in self.lamps], bool).reshape(-1)

    @cached_property
    def switch_lamps(self) -> np.ndarray:
        """(S,) int: the indices (file order) of the lamps that have a switch."""
        return read_only([i for i, lp in enumerate(self.lamps) if lp.switch is not None],
                   np.int64).reshape(-1)

    @cached_property
    def switch_points(self) -> np.ndarray:
        """(S, 2) floor points of the switches, in :attr:`switch_lamps` order."""
        return read_only([self.lamps[i].switch for i in self.switch_lamps]).reshape(-1, 2)

    @cached_property
    def box_names(self) -> tuple[str, ...]:
        return tuple(b.name for b in self.boxes)

    def __repr__(self) -> str:
        return (f"Level({self.name!r}, {len(self.boxes)} boxes, {len(self.meshes)} meshes, "
                f"{len(self.lamps)} lamps, {len(self.guards)} guards)")

"""Everything static about a level that the step needs: the :class:`Arena`.

Built once per level and shared by every world of that level (the occluders, the walk
grid and its path graph, route tables, colliders). The path finder is built on first use:
a world asks for a path only when a guard leaves its route, and most short episodes of a
new generated level (``Umbra-Procgen-v0``) never do. No GL here.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from umbra.game.level.model import Level
from umbra.game.world.guards import RouteTable
from umbra.game.world.pathing import PathFinder
from umbra.game.world.mesh_walls import MeshWalls
from umbra.game.world.player import colliders


_PATHS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
"""Each arena's path finder, once built (:attr:`Arena.paths`)."""


@dataclass(frozen=True, eq=False)
class Arena:
    """Everything static about a level that the step needs, built once per level.

    Attributes
    ----------
    level : Level
    tuning : Tuning
    occluders : umbra.engine.occlusion.Occluders
        Static boxes and meshes (guards' and player's bodies do not occlude).
    paths : PathFinder
        Walk grid and its graph, for guards' paths: built at the first use (``cell``
        and the tuning's player radius).
    routes : RouteTable
    rect_min, rect_max : (B, 2) arrays
        Floor rectangles of the boxes the player collides with.
    mesh_walls : MeshWalls
        Floor polygons of the meshes the player collides with.
    guard_speed : (G,) array
    cell : float
        The walk grid's cell (m).
    patrol_trees : bool
        Whether the path finder keeps the shortest-path trees of the patrols' cells on
        disk (:meth:`PathFinder.precompute_along`); off for generated levels, whose
        unbounded number would fill the disk with a file each.
    """

    level: Level
    tuning: object
    occluders: object
    routes: RouteTable
    rect_min: np.ndarray
    rect_max: np.ndarray
    guard_speed: np.ndarray
    mesh_walls: MeshWalls
    cell: float = 0.25
    patrol_trees: bool = True

    @property
    def paths(self) -> PathFinder:
        """The walk grid's path finder, built at the first call (kept beside the arena,
        not in its fields: ``Arena(**arena.__dict__)`` still copies an arena)."""
        pf = _PATHS.get(self)
        if pf is None:
            pf = PathFinder.from_level(self.level, cell=self.cell,
                                       radius=self.tuning.player_radius)
            if not self.patrol_trees:
                pf.precompute_along([])
            _PATHS[self] = pf
        return pf

    @property
    def has_paths(self) -> bool:
        """Whether :attr:`paths` has been built."""
        return self in _PATHS

    @classmethod
    def from_level(cls, level: Level, cell: float = 0.25, patrol_trees: bool = True) -> "Arena":
        from umbra.engine.occlusion import Occluders

        tuning = level.tuning
        meshes = ()
        if level.meshes:  # only levels with meshes pay for trimesh
            import trimesh

            meshes = tuple(trimesh.Trimesh(vertices=m.vertices, faces=m.faces, process=False)
                           for m in level.meshes)
        occ = Occluders(level.box_min, level.box_max, meshes=meshes)
        rmin, rmax, mesh_walls = colliders(level)
        return cls(level=level, tuning=tuning, occluders=occ,
                   routes=RouteTable.from_guards(level.guards), rect_min=rmin, rect_max=rmax,
                   guard_speed=np.array([g.speed for g in level.guards], float),
                   mesh_walls=mesh_walls, cell=float(cell), patrol_trees=bool(patrol_trees))

    @property
    def n_guards(self) -> int:
        return len(self.level.guards)


def per_arena(build):
    """``build(arena)`` computed once per arena and kept while the arena lives (weakly
    keyed), for the static tables each part of the step derives from it.

    Parameters
    ----------
    build : callable
        ``build(arena) -> value``.

    Returns
    -------
    callable
        ``get(arena) -> value``, building on the first call for each arena.
    """
    cache: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()

    def get(arena):
        value = cache.get(arena)
        if value is None:
            value = cache[arena] = build(arena)
        return value

    get.__doc__ = f"The arena's ``{build.__name__}``, built once (:func:`per_arena`)."
    return get

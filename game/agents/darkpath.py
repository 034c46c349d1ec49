"""A path to the exit through the dark: the grid path the planner follows.
"""

from __future__ import annotations

import numpy as np

from umbra.game.world.arena import Arena


def dark_path(level, goal, paths=None, lamps_on=None, start=None) -> np.ndarray:
    """Grid path from the player start to ``goal`` that prefers darkness and keeps off
    patrol routes.

    The path finder's own graph, re-weighted: each edge costs its length times
    ``1 + 30 * lamp light + 4 * (within 3 m of a patrol route)`` averaged over its two
    cells (lamp light is the lit lamps' occluded exposure at 0.85 m). Unsmoothed:
    smoothing would cut back across the light it avoids.

    Parameters
    ----------
    level : Level or Arena
    goal : (2,) array
    paths : PathFinder, optional
        Defaults to the arena's (the walk grid the guards use).
    lamps_on : (L,) bool array, optional
        Which lamps light the floor (default: the level's start states); a lamp that is
        off costs nothing.
    start : (2,) array, optional
        Where the path starts (default: the player start).

    Returns
    -------
    (K, 2) array
        Cell centres from the start's cell to the goal's.
    """
    from scipy.sparse.csgraph import dijkstra

    from umbra.engine.occlusion import lit_exposure
    from umbra.game.world.guards import RouteTable

    arena = level if isinstance(level, Arena) else None
    level = arena.level if arena is not None else level
    if paths is None:
        paths = (arena or Arena.from_level(level)).paths
    xz = paths.grid.to_world(paths.cells)
    on = level.lamps_on_at_start if lamps_on is None else np.asarray(lamps_on, bool)
    lamps = [lp.light for lp, lit in zip(level.lamps, on) if lit]
    if lamps:
        if arena is not None:
            occ = arena.occluders
        else:
            from umbra.engine.occlusion import Occluders

            occ = Occluders(level.box_min, level.box_max)
        pts = np.column_stack([xz[:, 0], np.full(len(xz), 0.85), xz[:, 1]])
        lit = lit_exposure(occ, lamps, pts)
    else:
        lit = np.zeros(len(xz))
    routes = arena.routes if arena is not None else RouteTable.from_guards(level.guards)
    near = np.zeros(len(xz), bool)
    for g in range(len(level.guards)):  # distance of every cell to the route polyline
        a, b = routes.points[g, :-1], routes.points[g, 1:]
        d = b - a
        dd = np.maximum((d * d).sum(-1), 1e-12)
        t = np.clip(((xz[:, None, :] - a[None]) * d[None]).sum(-1) / dd, 0, 1)
        dist = np.linalg.norm(xz[:, None, :] - (a[None] + t[..., None] * d[None]), axis=-1).min(1)
        near |= dist < 3.0
    pen = 1.0 + 30.0 * np.minimum(lit, 1.0) + 4.0 * near
    g = paths.graph.copy().tocsr()
    rows = np.repeat(np.arange(g.shape[0]), np.diff(g.indptr))
    g.data = g.data * 0.5 * (pen[rows] + pen[g.indices])
    begin = level.player_start if start is None else start
    src = int(paths.node[paths.grid.nearest_free(begin)])
    dst = int(paths.node[paths.grid.nearest_free(goal, max_dist=1.0)])
    _, pred = dijkstra(g, directed=False, indices=src, return_predecessors=True)
    chain = [dst]
    while chain[-1] != src:
        if chain[-1] < 0:
            raise ValueError("the exit cannot be reached from the player start")
        chain.append(int(pred[chain[-1]]))
    return xz[np.array(chain[::-1])]

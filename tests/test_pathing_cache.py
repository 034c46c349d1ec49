"""Guards' paths from cached shortest-path trees: the same bits as a search per request."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from umbra.game.level import load_level
from umbra.game.world import pathing
from umbra.game.world.pathing import PathFinder
from umbra.paths import resolve_level


def _searched(pf, a, b, snap=1.5):
    """The rule before the cache: one Dijkstra per request, every later point tested."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    src, dst = pf._node_near(a, snap), pf._node_near(b, snap)
    if src < 0 or dst < 0:
        return None
    if src == dst:
        end = b if bool(pf.grid.is_free(b)) else pf.grid.to_world(pf.cells[dst])
        return np.asarray([end]) if np.linalg.norm(end - a) > 1e-9 else np.zeros((0, 2))
    dist, pred = dijkstra(pf.graph, directed=False, indices=src, return_predecessors=True)
    if not np.isfinite(dist[dst]):
        return None
    chain = [dst]
    while chain[-1] != src:
        chain.append(int(pred[chain[-1]]))
    pts = pf.grid.to_world(pf.cells[np.array(chain[::-1])])
    if bool(pf.grid.is_free(a)):
        pts[0] = a
    if bool(pf.grid.is_free(b)):
        pts[-1] = b
    pts = np.vstack([a, pts]) if not np.allclose(pts[0], a) else pts
    keep, i = [0], 0
    while i < len(pts) - 1:
        later = pts[i + 1:]
        start = np.broadcast_to(pts[i], later.shape)
        m = max(int(np.ceil(np.linalg.norm(later - start, axis=1).max() / (pf.grid.cell / 4))) + 1, 2)
        t = np.linspace(0.0, 1.0, m)
        samples = start[:, None, :] + t[None, :, None] * (later - start)[:, None, :]
        vis = pf.grid.is_free(samples).all(axis=1)
        if vis.any():
            vis[vis] = pf.grid.clear_segments(start[vis], later[vis])
        vis[0] = True
        i = i + 1 + int(np.nonzero(vis)[0].max())
        keep.append(i)
    return pts[keep][1:]


@pytest.mark.parametrize("name", ["warehouse", "courtyard"])
def test_cached_paths_equal_a_search_per_request(name, tmp_path, monkeypatch):
    monkeypatch.setenv("UMBRA_CACHE_DIR", str(tmp_path))
    lv = load_level(resolve_level(name))
    pf = PathFinder.from_level(lv)
    rng = np.random.default_rng(3)
    starts = rng.uniform(lv.world_min, lv.world_max, (40, 2))
    goals = np.vstack([rng.uniform(lv.world_min, lv.world_max, (20, 2)),
                       starts[:20] + rng.uniform(-3, 3, (20, 2))])
    for a, b in zip(np.vstack([starts, starts[:5]]), np.vstack([goals, goals[:5]])):  # repeats hit the memo
        want, got = _searched(pf, a, b), pf.path(a, b)
        assert (want is None) == (got is None)
        if want is not None:
            assert want.shape == got.shape and want.tobytes() == got.tobytes()


def test_patrol_trees_are_kept_on_disk_by_content_hash(tmp_path, monkeypatch):
    monkeypatch.setenv("UMBRA_CACHE_DIR", str(tmp_path))
    lv = load_level(resolve_level("tutorial"))
    first = PathFinder.from_level(lv)
    p = first.path(lv.guards[0].patrol[0], lv.player_start)
    files = list((tmp_path / "paths").glob("*.npz"))
    assert [f.stem for f in files] == [first.content_hash()]
    again = PathFinder.from_level(lv)
    monkeypatch.setattr(pathing, "dijkstra", None)   # a second search would fail
    q = again.path(lv.guards[0].patrol[0], lv.player_start)
    assert p.tobytes() == q.tobytes() and len(again._trees) == len(first._trees)


def test_tree_memory_is_bounded_by_the_budget(monkeypatch):
    lv = load_level(resolve_level("tutorial"))
    monkeypatch.setattr(pathing, "TREE_BUDGET", 4 * 2000 * 3)
    pf = PathFinder.from_level(lv)
    n = len(pf.cells)
    assert pf.max_trees == max(1, 4 * 2000 * 3 // (4 * n))
    for node in range(0, n, max(1, n // 20)):
        pf.tree(node)
    assert len(pf._trees) <= pf.max_trees

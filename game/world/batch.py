"""B worlds of one level stepped by one numpy program: :class:`WorldBatch` and :func:`step_batch`.

Every array of :class:`~game.world.state.World` gets a leading batch axis (B, …); each
world keeps its own PCG64 generator (``rng_state``, one state per world) and its own
frame, time and status, so worlds of a batch may be at different moments (a vector
environment resets them one by one). :func:`step_batch` is *the* update: a single
world is the B = 1 case (:func:`game.world.update.step` wraps it), and B worlds stepped
together are bit-identical to each stepped alone, because every operation is
elementwise over the batch, reductions run over fixed small axes in a fixed order, and
the rare events that draw random numbers or search a path (a guard reaching the end of
its path, starting or giving up a search) are handled per (world, guard) in a fixed
order with that world's own generator.

Guards' paths are padded arrays (B, G, K, 2) with lengths (B, G); a world's path rows
beyond its length are meaningless.

Inputs are validated here, once per call, at the boundary; nothing checks the internal
state per tick.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, fields, replace

import numpy as np

from game.world import detection
from game.world.arena import Arena
from game.world.batch_sight import sight_of
from game.world.guards import ALERT, PATROL, RETURNING, SUSPICIOUS, turn_towards, walk_towards
from game.world.player import MAX_SUBSTEPS, STANCE_SNEAK, STANCE_SPRINT, STANCE_WALK
from game.world.state import DT, STATUSES, World, check_seed, new_world_fields

PLAYING, CAUGHT, ESCAPED = 0, 1, 2
"""Status codes of :attr:`WorldBatch.status`: indices into :data:`game.world.STATUSES`."""

_SWEEP_RAMP = 2.0    # per second: how fast a guard's light sweep fades in and out
_REPATH_DIST = 1.0   # m: a moving target this far from a path's end gets a new path


@dataclass(frozen=True, eq=False)
class WorldBatch:
    """B worlds of one arena at one step each. Arrays have a leading axis B.

    The fields are those of :class:`~game.world.state.World` with a batch axis
    (``guard_pos`` is (B, G, 2), ``exposure`` (B,), ``status`` (B,) int codes
    :data:`PLAYING`, :data:`CAUGHT`, :data:`ESCAPED`), except that guards' paths are
    ``path_pts`` (B, G, K, 2) padded with ``path_len`` (B, G), point exposures are
    always (B, 3) (a sneaking player's two points, the second repeated), and
    ``rng_state`` is a tuple of B generator states. Treat every array as read-only.
    """

    arena: Arena
    seed: np.ndarray
    frame: np.ndarray
    time: np.ndarray
    status: np.ndarray
    player_pos: np.ndarray
    player_vel: np.ndarray
    player_stance: np.ndarray
    player_noise: np.ndarray
    exposure: np.ndarray
    point_exposure: np.ndarray
    guard_pos: np.ndarray
    guard_heading: np.ndarray
    guard_progress: np.ndarray
    guard_state: np.ndarray
    guard_meter: np.ndarray
    guard_target: np.ndarray
    guard_timer: np.ndarray
    guard_pause: np.ndarray
    guard_sweep: np.ndarray
    guard_searching: np.ndarray
    guard_yaw: np.ndarray
    guard_sees: np.ndarray
    guard_heard: np.ndarray
    guard_wp: np.ndarray
    path_pts: np.ndarray
    path_len: np.ndarray
    rng_state: tuple

    def __len__(self) -> int:
        return len(self.frame)

    @property
    def playing(self) -> np.ndarray:
        """(B,) bool: still playing."""
        return self.status == PLAYING

    def world(self, i: int = 0) -> World:
        """World ``i`` as a single :class:`~game.world.state.World` (arrays are views)."""
        G = self.guard_pos.shape[1]
        n = 2 if self.player_stance[i] == STANCE_SNEAK else 3
        plen = self.path_len[i]
        w = World(
            arena=self.arena, seed=int(self.seed[i]), frame=int(self.frame[i]),
            time=float(self.time[i]), status=STATUSES[self.status[i]],
            player_pos=self.player_pos[i], player_vel=self.player_vel[i],
            player_stance=int(self.player_stance[i]), player_noise=bool(self.player_noise[i]),
            exposure=float(self.exposure[i]), point_exposure=self.point_exposure[i, :n],
            guard_pos=self.guard_pos[i], guard_heading=self.guard_heading[i],
            guard_progress=self.guard_progress[i], guard_state=self.guard_state[i],
            guard_meter=self.guard_meter[i], guard_target=self.guard_target[i],
            guard_timer=self.guard_timer[i], guard_pause=self.guard_pause[i],
            guard_sweep=self.guard_sweep[i], guard_searching=self.guard_searching[i],
            guard_yaw=self.guard_yaw[i], guard_sees=self.guard_sees[i],
            guard_heard=self.guard_heard[i],
            guard_paths=tuple(self.path_pts[i, g, :plen[g]] for g in range(G)),
            guard_wp=self.guard_wp[i], rng_state=self.rng_state[i])
        if len(self) == 1:
            object.__setattr__(w, "_batch", self)   # step(w) continues from here, no copy
        return w

    def worlds(self) -> list[World]:
        return [self.world(i) for i in range(len(self))]

    @classmethod
    def stack(cls, worlds) -> "WorldBatch":
        """A batch of single worlds (one arena). A world made by :meth:`world` of a
        one-world batch is turned back into that batch without copying."""
        worlds = list(worlds)
        if not worlds:
            raise ValueError("need at least one world")
        if len(worlds) == 1:
            cached = worlds[0].__dict__.get("_batch")
            if cached is not None:
                return cached
        arena = worlds[0].arena
        if any(w.arena is not arena for w in worlds):
            raise ValueError("every world of a batch must share one arena")
        G = arena.n_guards
        K = max([1] + [len(p) for w in worlds for p in w.guard_paths])
        pts = np.zeros((len(worlds), G, K, 2))
        plen = np.zeros((len(worlds), G), np.int64)
        for i, w in enumerate(worlds):
            for g, p in enumerate(w.guard_paths):
                pts[i, g, :len(p)] = p
                plen[i, g] = len(p)
        pe = np.zeros((len(worlds), 3))
        for i, w in enumerate(worlds):
            e = np.asarray(w.point_exposure, float).reshape(-1)
            pe[i, :len(e)] = e
            pe[i, len(e):] = e[-1] if len(e) else 0.0

        n = len(worlds)

        def col(name, dtype=None, shape=None):
            a = np.array([getattr(w, name) for w in worlds], dtype)
            return a if shape is None else a.reshape((n,) + shape)

        return cls(arena=arena, seed=col("seed", np.int64), frame=col("frame", np.int64),
                   time=col("time", float),
                   status=np.array([STATUSES.index(w.status) for w in worlds], np.int8),
                   player_pos=col("player_pos", float), player_vel=col("player_vel", float),
                   player_stance=col("player_stance", np.int8),
                   player_noise=col("player_noise", bool), exposure=col("exposure", float),
                   point_exposure=pe, guard_pos=col("guard_pos", float, (G, 2)),
                   guard_heading=col("guard_heading", float, (G,)),
                   guard_progress=col("guard_progress", float, (G,)),
                   guard_state=col("guard_state", np.int8, (G,)),
                   guard_meter=col("guard_meter", float, (G,)),
                   guard_target=col("guard_target", float, (G, 2)),
                   guard_timer=col("guard_timer", float, (G,)),
                   guard_pause=col("guard_pause", float, (G,)),
                   guard_sweep=col("guard_sweep", float, (G,)),
                   guard_searching=col("guard_searching", bool, (G,)),
                   guard_yaw=col("guard_yaw", float, (G,)),
                   guard_sees=col("guard_sees", bool, (G,)),
                   guard_heard=col("guard_heard", bool, (G,)),
                   guard_wp=col("guard_wp", np.int64, (G,)),
                   path_pts=pts, path_len=plen,
                   rng_state=tuple(w.rng_state for w in worlds))

    def select(self, mask, other: "WorldBatch") -> "WorldBatch":
        """Worlds of ``self`` where ``mask`` (B,) is true, else of ``other`` (same shapes)."""
        mask = np.asarray(mask, bool)
        if mask.all():
            return self
        if not mask.any():
            return other
        out = {}
        for f in fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if f.name == "arena":
                continue
            if f.name == "rng_state":
                out[f.name] = tuple(x if m else y for x, y, m in zip(a, b, mask))
            elif f.name == "path_pts" and a.shape != b.shape:
                K = max(a.shape[2], b.shape[2])
                out[f.name] = np.where(mask[:, None, None, None], _pad(a, K), _pad(b, K))
            else:
                out[f.name] = np.where(mask.reshape((-1,) + (1,) * (a.ndim - 1)), a, b)
        return replace(self, **out)

    def take(self, index) -> "WorldBatch":
        """The worlds at ``index`` (an int array or slice) as a new batch."""
        out = {}
        idx = np.arange(len(self))[index]
        for f in fields(self):
            if f.name == "arena":
                continue
            v = getattr(self, f.name)
            out[f.name] = tuple(v[i] for i in idx) if f.name == "rng_state" else v[idx]
        return replace(self, **out)

    @classmethod
    def concat(cls, batches) -> "WorldBatch":
        """Worlds of several batches of one arena, in order."""
        batches = list(batches)
        K = max(b.path_pts.shape[2] for b in batches)
        out = {}
        for f in fields(cls):
            if f.name == "arena":
                continue
            vals = [getattr(b, f.name) for b in batches]
            if f.name == "rng_state":
                out[f.name] = tuple(s for v in vals for s in v)
            elif f.name == "path_pts":
                out[f.name] = np.concatenate([_pad(v, K) for v in vals])
            else:
                out[f.name] = np.concatenate(vals)
        return cls(arena=batches[0].arena, **out)


def _pad(p, K):
    if p.shape[2] >= K:
        return p
    out = np.zeros(p.shape[:2] + (K, 2))
    out[:, :, :p.shape[2]] = p
    return out


# -- construction ---------------------------------------------------------------------
def new_batch(level, seeds) -> WorldBatch:
    """B fresh worlds of one level, one per seed (:func:`game.world.new_world` each).

    Parameters
    ----------
    level : Level or Arena
    seeds : sequence of int
        Each ``0 .. MAX_SEED`` (ValueError otherwise).

    Returns
    -------
    WorldBatch
        Frame 0 everywhere, exposures evaluated under the lights at time 0.
    """
    arena = level if isinstance(level, Arena) else Arena.from_level(level)
    seeds = [check_seed(s) for s in seeds]
    if not seeds:
        raise ValueError("need at least one seed")
    worlds = [World(**new_world_fields(arena, s)) for s in seeds]
    b = WorldBatch.stack(worlds)
    S = sight_of(arena)
    yaw = S.sweep_yaws(b.time, b.guard_sweep)
    apex, _, basis = S.guard_lights(b.guard_pos, b.guard_heading, yaw)
    pts = _sample_points(b.player_pos, b.player_stance, arena.tuning)
    e = S.exposure(pts, apex, basis, b.guard_pos)
    return replace(b, guard_yaw=yaw, point_exposure=e, exposure=e.max(axis=1))


def reset_where(batch: WorldBatch, mask, seeds) -> WorldBatch:
    """``batch`` with the worlds where ``mask`` (B,) holds replaced by fresh worlds of
    ``seeds`` (one per true entry, in order)."""
    mask = np.asarray(mask, bool)
    idx = np.nonzero(mask)[0]
    if not len(idx):
        return batch
    fresh = new_batch(batch.arena, seeds)
    full = np.zeros(len(batch), np.int64)
    full[idx] = np.arange(len(idx))
    spread = fresh.take(full)
    return spread.select(mask, batch)


# -- inputs ---------------------------------------------------------------------------
def check_actions(inputs, B: int) -> np.ndarray:
    """Inputs for B worlds as a (B, 4) float array ``[move_x, move_z, sprint, sneak]``.

    None is no input. Raises ValueError (naming the shape) unless the rows are finite
    and there is one per world.
    """
    if inputs is None:
        return np.zeros((B, 4))
    a = np.asarray(inputs, float)
    if a.ndim == 1 and B == 1:
        a = a[None]
    if a.shape != (B, 4):
        raise ValueError(f"inputs must have shape ({B}, 4), got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError("inputs must be finite")
    return a


def _sample_points(pos, stance, T) -> np.ndarray:
    """(B, 3, 3) sample points: feet, centre, head standing; feet, crouched centre and
    the centre again sneaking (:func:`game.world.player.sample_points`)."""
    B = len(pos)
    sneak = stance == STANCE_SNEAK
    hs = np.where(sneak[:, None], np.array([0.0, 0.5 * T.sneak_height, 0.5 * T.sneak_height]),
                  np.array([0.0, 0.5 * T.player_height, T.player_height - 0.1]))
    out = np.empty((B, 3, 3))
    out[:, :, 0] = pos[:, 0:1]
    out[:, :, 1] = hs
    out[:, :, 2] = pos[:, 1:2]
    return out


# -- the player -----------------------------------------------------------------------
class _Walls:
    """The floor rectangles the player collides with, bucketed in a uniform grid.

    Each cell lists (in index order, padded with a far-away dummy) the rectangles within
    ``reach`` of it, so a disc centre tests only those: every rectangle it could
    overlap is among them, in the same order, so the deepest overlap found (ties to the
    lowest index) is the one the full scan finds. Few rectangles: no grid.
    """

    DENSE_BELOW = 16

    def __init__(self, arena):
        self.rmin, self.rmax = arena.rect_min, arena.rect_max
        R = len(self.rmin)
        self.grid = R >= self.DENSE_BELOW
        if not self.grid:
            return
        reach = arena.tuning.player_radius + 0.05
        lo = np.asarray(arena.level.world_min, float)
        hi = np.asarray(arena.level.world_max, float)
        cell = max(1.0, float(np.max(hi - lo)) / 256.0)
        shape = np.floor((hi - lo) / cell).astype(np.int64) + 1
        self.lo, self.cell, self.shape = lo, cell, shape
        x0, z0 = self._cell(self.rmin - reach)
        x1, z1 = self._cell(self.rmax + reach)
        lists = [[] for _ in range(int(shape[0] * shape[1]))]
        for r in range(R):   # once per level
            for cz in range(z0[r], z1[r] + 1):
                for cx in range(x0[r], x1[r] + 1):
                    lists[cz * shape[0] + cx].append(r)
        width = max(1, max(len(c) for c in lists))
        table = np.full((len(lists), width), R, np.int64)           # R: the dummy
        for c, rs in enumerate(lists):
            table[c, :len(rs)] = rs
        self.table = table
        far = np.full((1, 2), 1e9)
        self.pmin = np.vstack([self.rmin, far])
        self.pmax = np.vstack([self.rmax, far + 1.0])

    def _cell(self, p):
        i = np.floor((np.asarray(p, float) - self.lo) / self.cell).astype(np.int64)
        i = np.minimum(np.maximum(i, 0), self.shape - 1)
        return i[..., 0], i[..., 1]

    def near(self, p):
        """Rectangles (B, K, 2) min / max that a disc centred at p (B, 2) may overlap."""
        if not self.grid:
            return self.rmin[None], self.rmax[None]
        cx, cz = self._cell(p)
        idx = self.table[cz * self.shape[0] + cx]
        return self.pmin[idx], self.pmax[idx]


def _push_out(p, radius, walls: _Walls, iterations: int = 4):
    """:func:`game.world.player.push_out` for B disc centres (B, 2)."""
    if len(walls.rmin) == 0:
        return p
    B = len(p)
    rows = np.arange(B)
    live = np.ones(B, bool)
    for _ in range(iterations):
        rmin, rmax = walls.near(p)                              # (B or 1, K, 2)
        closest = np.minimum(np.maximum(p[:, None, :], rmin), rmax)
        delta = p[:, None, :] - closest
        dist = np.hypot(delta[..., 0], delta[..., 1])
        depth = np.where(dist > 0, radius - dist, np.inf)
        k = np.argmax(depth, axis=1)
        dk = depth[rows, k]
        live &= dk > 1e-12
        if not live.any():
            break
        dd, dist_k = delta[rows, k], dist[rows, k]
        out = dist_k > 0
        with np.errstate(invalid="ignore"):   # inf * 0 where the centre is inside
            pushed = p + dd / np.where(out, dist_k, 1.0)[:, None] * dk[:, None]
        # Centre inside the rectangle (spawned there): leave by the nearest side.
        lo, hi = np.broadcast_to(rmin, (B,) + rmin.shape[1:])[rows, k], \
            np.broadcast_to(rmax, (B,) + rmax.shape[1:])[rows, k]
        gaps = np.stack([p[:, 0] - lo[:, 0], hi[:, 0] - p[:, 0], p[:, 1] - lo[:, 1],
                         hi[:, 1] - p[:, 1]], axis=1)
        side = np.argmin(gaps, axis=1)
        axis, sign = side // 2, np.where(side % 2 == 0, -1.0, 1.0)
        inside = p.copy()
        with np.errstate(invalid="ignore"):
            inside[rows, axis] += sign * (gaps[rows, side] + radius)
        p = np.where(live[:, None], np.where(out[:, None], pushed, inside), p)
    return p


def _move(p0, v, dt, radius, walls, lo, hi):
    """:func:`game.world.player.move` for B discs."""
    dist = np.hypot(v[:, 0], v[:, 1]) * dt
    sub = 0.5 * radius
    n = np.where(dist <= MAX_SUBSTEPS * sub, np.maximum(1, np.ceil(dist / sub)), MAX_SUBSTEPS)
    n = n.astype(np.int64)
    stepv = v * (dt / n)[:, None]
    short = (n == MAX_SUBSTEPS) & (dist > n * sub)
    if short.any():
        stepv = np.where(short[:, None], stepv * (n * sub / np.where(short, dist, 1.0))[:, None], stepv)
    p = p0
    for i in range(int(n.max())):
        q = _push_out(np.minimum(np.maximum(p + stepv, lo), hi), radius, walls)
        p = q if i == 0 else np.where((i < n)[:, None], q, p)
    return p, ((p - p0) / dt if dt > 0 else np.zeros_like(p))


_WALLS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _walls(arena) -> _Walls:
    w = _WALLS.get(arena)
    if w is None:
        w = _WALLS[arena] = _Walls(arena)
    return w


# -- the step -------------------------------------------------------------------------
def step_batch(batch: WorldBatch, inputs=None, dt: float = DT, active=None) -> WorldBatch:
    """Advance every playing world of ``batch`` by ``dt`` under its row of ``inputs``.

    The same update as :func:`game.world.step` (whose docstring gives the order), for
    B worlds at once; worlds no longer playing are returned unchanged. Never mutates
    ``batch``.

    Parameters
    ----------
    batch : WorldBatch
    inputs : array_like, shape (B, 4), optional
        ``[move_x, move_z, sprint, sneak]`` per world (sprint/sneak held when > 0.5);
        None: no input anywhere.
    dt : float
        Seconds, > 0.
    active : array_like of bool, shape (B,), optional
        Step only these worlds (the others are returned unchanged, as finished ones
        are); default all.

    Returns
    -------
    WorldBatch
    """
    B = len(batch)
    inp = check_actions(inputs, B)
    if not dt > 0 or not np.isfinite(dt):
        raise ValueError(f"dt must be finite and > 0, got {dt}")
    playing = batch.status == PLAYING
    if active is not None:
        playing = playing & np.asarray(active, bool)
    if not playing.any():
        return batch
    A, T = batch.arena, batch.arena.tuning
    S = sight_of(A)
    level = A.level
    G = A.n_guards
    time = batch.time + dt

    # -- player ---------------------------------------------------------------------
    sneak, sprint = inp[:, 3] > 0.5, inp[:, 2] > 0.5
    stance = np.where(sneak, STANCE_SNEAK, np.where(sprint, STANCE_SPRINT, STANCE_WALK)).astype(np.int8)
    m = np.minimum(np.maximum(inp[:, :2], -1.0), 1.0)
    mn = np.hypot(m[:, 0], m[:, 1])
    m = np.where((mn > 1.0)[:, None], m / np.where(mn > 1.0, mn, 1.0)[:, None], m)
    speed = np.array([T.walk_speed, T.sneak_speed, T.sprint_speed])[stance]
    want = m * speed[:, None]
    r = T.player_radius
    lo = np.asarray(level.world_min, float) + r
    hi = np.asarray(level.world_max, float) + (-r)
    ppos, pvel = _move(batch.player_pos, want, dt, r, _walls(A), lo, hi)
    noise = (stance == STANCE_SPRINT) & (np.hypot(pvel[:, 0], pvel[:, 1]) > 0.5 * T.walk_speed)

    # -- guards move ----------------------------------------------------------------
    pos, heading = batch.guard_pos, batch.guard_heading
    prog, state = batch.guard_progress, batch.guard_state
    pause, searching = batch.guard_pause, batch.guard_searching
    timer = batch.guard_timer + np.where((state == SUSPICIOUS) & ~searching, 0.0, dt)
    target = batch.guard_target
    path_pts, path_len, wp = batch.path_pts, batch.path_len, batch.guard_wp
    turn_rate, turn_stop = np.radians(T.guard_turn_rate), np.radians(T.guard_turn_stop)

    patrol = state == PATROL
    if patrol.any():
        route_heading = A.routes.heading(prog)
        new_h, err = turn_towards(heading, route_heading, turn_rate * dt)
        prog = np.where(patrol & (err <= turn_stop), prog + A.guard_speed * dt, prog)
        rpos, _ = A.routes.pose(prog)
        pos = np.where(patrol[..., None], rpos, pos)
        heading = np.where(patrol, new_h, heading)

    standing = ((state == SUSPICIOUS) & (pause > 0)) | (state == ALERT)
    if standing.any():
        look = np.where((state == ALERT)[..., None], ppos[:, None, :], target)
        d = look - pos
        far = np.hypot(d[..., 0], d[..., 1]) > 1e-6
        new_h, _ = turn_towards(heading, np.arctan2(d[..., 1], d[..., 0]), turn_rate * dt)
        heading = np.where(standing & far, new_h, heading)
    pause = np.where(state == SUSPICIOUS, np.maximum(pause - dt, 0.0), pause)

    has_wp = wp < path_len
    walking = ((state == RETURNING) | ((state == SUSPICIOUS) & (pause <= 0))) & has_wp
    if walking.any():
        K = path_pts.shape[2]
        bi, gi = np.indices(wp.shape)
        goal = np.where(has_wp[..., None], path_pts[bi, gi, np.minimum(wp, K - 1)], pos)
        gspeed = np.where(state == SUSPICIOUS, T.investigate_speed, A.guard_speed)
        pos, heading, arrived = walk_towards(pos, heading, goal, gspeed, dt, turn_rate,
                                             turn_stop, walking)
        wp = wp + arrived

    ev = _Events(batch, path_pts, path_len)
    ended = (wp >= path_len) & ((state == SUSPICIOUS) | (state == RETURNING)) & playing[:, None]
    if ended.any():
        state, pause, searching, wp = state.copy(), pause.copy(), searching.copy(), wp.copy()
        back = ended & (state == RETURNING)
        state[back] = PATROL
        ev.clear(back)
        wp[ended] = 0
        for b, g in zip(*np.nonzero(ended & (state == SUSPICIOUS) & (pause <= 0))):
            if ev.path_len[b, g]:
                # Got to the spot: stand and look (turning to the target) for a moment.
                pause[b, g] = ev.rng(b).uniform(0.5, 1.5)
                ev.set_path(b, g, None)
            else:
                # Walk to the target, or once there wander to a random spot around it.
                at_target = np.linalg.norm(target[b, g] - pos[b, g]) <= 0.75
                searching[b, g] |= at_target
                spot = (target[b, g] + ev.rng(b).uniform(-1, 1, 2) * T.search_radius
                        if at_target else target[b, g])
                p = A.paths.path(pos[b, g], spot)
                ev.set_path(b, g, p)
                if p is None or not len(p):
                    pause[b, g] = 0.5  # nowhere to go: look again before the next try
                    searching[b, g] = True

    # -- lights and perception ------------------------------------------------------
    sweep_target = np.where((state == PATROL) | (state == RETURNING), 1.0,
                            np.where(state == SUSPICIOUS, 0.5, 0.0))
    sweep = batch.guard_sweep + np.minimum(np.maximum(sweep_target - batch.guard_sweep,
                                                      -_SWEEP_RAMP * dt), _SWEEP_RAMP * dt)
    yaw = S.sweep_yaws(time, sweep)
    apex, axis, basis = S.guard_lights(pos, heading, yaw)
    points = _sample_points(ppos, stance, T)
    e = S.exposure(points, apex, basis, pos)
    vis = np.array([T.walk_visibility, T.sneak_visibility, T.sprint_visibility])[stance]
    perceived, rate = S.perceive(apex, axis, pos, ppos, points, e, vis)
    # Staged alert (detection.update_meters): suspicious guards fill faster and hold.
    meter = detection.update_meters(batch.guard_meter, perceived, rate, dt, T,
                                    suspicious=batch.guard_state == SUSPICIOUS)
    heard = np.zeros((B, G), bool)
    if noise.any() and G:
        dd = pos - ppos[:, None, :]
        heard = noise[:, None] & (np.hypot(dd[..., 0], dd[..., 1]) <= T.noise_radius)

    # -- transitions ----------------------------------------------------------------
    meter = np.where(heard, np.maximum(meter, T.suspicious_at), meter)
    stimulus = (perceived | heard) & (state != ALERT)
    calm = (state == PATROL) | (state == RETURNING)
    becomes = stimulus & calm & ((meter >= T.suspicious_at) | heard)
    refresh = stimulus & ((state == SUSPICIOUS) | becomes)
    if refresh.any():
        target = np.where(refresh[..., None], ppos[:, None, :], target)
        timer = np.where(refresh, 0.0, timer)
        searching = np.where(refresh, False, searching)
    if becomes.any():
        pause = np.where(becomes, T.suspicious_pause, pause)
        ev.clear(becomes & playing[:, None])
        wp = np.where(becomes, 0, wp)
        state = np.where(becomes, SUSPICIOUS, state).astype(np.int8)
    # A suspicious guard walking to an old target gets a path to the new one.
    repath = refresh & ~becomes & (state == SUSPICIOUS) & (pause <= 0) & playing[:, None]
    if repath.any():
        wp = wp.copy()
        for b, g in zip(*np.nonzero(repath)):
            n = ev.path_len[b, g]
            end = ev.path_pts[b, g, n - 1] if n else pos[b, g]
            if np.linalg.norm(end - target[b, g]) > _REPATH_DIST or wp[b, g] >= n:
                ev.set_path(b, g, A.paths.path(pos[b, g], target[b, g]))
                wp[b, g] = 0
    # The search times out: walk back to the nearest point of the route.
    give_up = (state == SUSPICIOUS) & (timer >= T.search_time) & playing[:, None]
    if give_up.any():
        near = A.routes.nearest_progress(pos)
        back, _ = A.routes.pose(near)
        prog, wp = prog.copy(), wp.copy()
        for b, g in zip(*np.nonzero(give_up)):
            prog[b, g] = near[b, g]
            p = A.paths.path(pos[b, g], back[b, g])
            ev.set_path(b, g, np.asarray([back[b, g]]) if p is None or not len(p) else p)
            wp[b, g] = 0
        state = np.where(give_up, RETURNING, state).astype(np.int8)
    state = np.where(meter >= T.alert_at, ALERT, state).astype(np.int8)

    ex_lo, ex_hi = np.asarray(level.exit_min, float), np.asarray(level.exit_max, float)
    escaped = np.all(ppos >= ex_lo, axis=1) & np.all(ppos <= ex_hi, axis=1)
    status = np.where(escaped, ESCAPED, np.where((state == ALERT).any(axis=1), CAUGHT, PLAYING))

    new = WorldBatch(
        arena=A, seed=batch.seed, frame=batch.frame + 1, time=time, status=status.astype(np.int8),
        player_pos=ppos, player_vel=pvel, player_stance=stance, player_noise=noise,
        exposure=e.max(axis=1), point_exposure=e, guard_pos=pos, guard_heading=heading,
        guard_progress=prog, guard_state=state, guard_meter=meter, guard_target=target,
        guard_timer=timer, guard_pause=pause, guard_sweep=sweep, guard_searching=searching,
        guard_yaw=yaw, guard_sees=perceived, guard_heard=heard, guard_wp=wp,
        path_pts=ev.path_pts, path_len=ev.path_len, rng_state=ev.states())
    return new.select(playing, batch)


DRAWS = [0]
"""How many times any step has opened a world's generator to draw (process-wide count).
The seed enters a world only through these draws, so a computation during which the
count did not change would have been the same for every seed (the planner uses this)."""


class _Events:
    """Copy-on-write paths and lazily opened generators for the rare per-guard events."""

    def __init__(self, batch: WorldBatch, path_pts, path_len):
        self.batch = batch
        self.path_pts, self.path_len = path_pts, path_len
        self._own = False
        self._gens: dict[int, np.random.Generator] = {}

    def _mine(self):
        if not self._own:
            self.path_pts, self.path_len = self.path_pts.copy(), self.path_len.copy()
            self._own = True

    def clear(self, mask):
        if mask.any():
            self._mine()
            self.path_len[mask] = 0

    def set_path(self, b, g, p):
        self._mine()
        n = 0 if p is None else len(p)
        K = self.path_pts.shape[2]
        if n > K:
            self.path_pts = _pad(self.path_pts, max(n, 2 * K))
        if n:
            self.path_pts[b, g, :n] = p
        self.path_len[b, g] = n

    def rng(self, b) -> np.random.Generator:
        g = self._gens.get(b)
        if g is None:
            DRAWS[0] += 1
            g = np.random.Generator(np.random.PCG64())
            g.bit_generator.state = self.batch.rng_state[b]
            self._gens[b] = g
        return g

    def states(self) -> tuple:
        if not self._gens:
            return self.batch.rng_state
        st = list(self.batch.rng_state)
        for b, g in self._gens.items():
            st[b] = g.bit_generator.state
        return tuple(st)


def rollout_batch(batch: WorldBatch, inputs, dt: float = DT) -> list[WorldBatch]:
    """Step through (T, B, 4) inputs; one batch per step, stopping once no world plays."""
    out = []
    for inp in inputs:
        batch = step_batch(batch, inp, dt)
        out.append(batch)
        if not batch.playing.any():
            break
    return out

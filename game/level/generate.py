"""Generated levels: rooms with doors, a corridor, crates, lamps and patrolling guards.

:func:`draw_level` turns a :class:`Spec` (seed, size, counts, difficulty) and a sub-seed
into the TOML text of a level, a pure function of its arguments and
:data:`GENERATOR_VERSION` (same arguments, same bytes). Whether the level is *fair*
(``umbra level check --beatable``) is decided by simulation, one layer up
(:func:`umbra.game.sim.generated.generate_fair` redraws rejected levels with the next
sub-seed); this module only draws a level that loads.

The layout: the world is cut into bands of rooms (columns about 6 m wide, rows about
6 m deep); a world at least :data:`CORRIDOR_MIN_DEPTH` m deep gets an east-west corridor
band between two room rows. Doors join the rooms along a random spanning tree of the
room graph plus a few extra doors (loops). The player starts in a corner room, dark and
unwatched; the exit is in the room farthest from it (in doors). Guards patrol the exit
room first, then the corridor, then the rooms on the way, then the others; lamps hang
over the doors on the way (the exit room's first) and then over room centres.
No GL, no simulation here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

GENERATOR_VERSION = 1
"""Bumped whenever the same arguments would draw a different level."""

DIFFICULTIES = ("easy", "normal", "hard")

MIN_SIDE, MAX_SIDE = 8.0, 200.0
"""Smallest and largest world side (m) the generator draws."""

ROOM = 6.0            # m: nominal room width and depth
CORRIDOR = 3.0        # m: corridor depth
CORRIDOR_MIN_DEPTH = 14.0
WALL = 0.3            # m: wall thickness
HEIGHT = 3.0          # m: wall height
DOOR = (2.0, 3.0)     # m: door width range
# What every generated box and lamp shares, as the file writes it (the direct level
# parses the same text, so both forms hold the same floats).
WALL_COLOUR, CRATE_COLOUR = "0.42, 0.42, 0.46", "0.55, 0.38, 0.2"
LAMP_DIRECTION, LAMP_INTENSITY, LAMP_COLOUR = "0.0, -1.0, 0.0", "8.0", "1.0, 0.88, 0.65"
AMBIENT = "0.06"
DESCRIPTION = "A generated level: reach the exit unseen."
MAX_GUARDS_PER_LEVEL = 256
MAX_LAMPS_PER_LEVEL = 256

# Per difficulty: default size, guards, lamps; guard speed range; guard light; tuning.
PRESETS = {
    "easy": dict(size=(16.0, 12.0), guards=1, lamps=1, speed=(0.8, 1.0),
                 light=dict(outer_angle=20.0, inner_angle=12.0, range=7.0, intensity=14.0),
                 tuning=dict(see_threshold=0.18, fill_rate=1.2)),
    "normal": dict(size=(24.0, 16.0), guards=2, lamps=2, speed=(0.9, 1.2),
                   light=dict(outer_angle=22.0, inner_angle=14.0, range=8.0, intensity=16.0),
                   tuning=dict(see_threshold=0.15, fill_rate=1.5)),
    "hard": dict(size=(32.0, 20.0), guards=4, lamps=4, speed=(1.1, 1.4),
                 light=dict(outer_angle=24.0, inner_angle=16.0, range=9.0, intensity=18.0),
                 tuning=dict(see_threshold=0.15, fill_rate=1.8)),
}


class GenerateError(ValueError):
    """A bad generator argument; the message is one line naming the option."""


@dataclass(frozen=True)
class Spec:
    """What to generate, every default resolved (see :func:`spec`)."""

    seed: int
    size: tuple[float, float]
    guards: int
    lamps: int
    difficulty: str

    def args(self) -> str:
        """The command-line arguments that draw this spec."""
        return (f"--seed {self.seed} --size {self.size[0]:g} {self.size[1]:g} "
                f"--guards {self.guards} --lamps {self.lamps} --difficulty {self.difficulty}")


@dataclass(frozen=True)
class Layout:
    """The band and column grid of a world size (no randomness: it fixes the capacity)."""

    xs: tuple[float, ...]          # column boundaries, 0 .. W
    zs: tuple[float, ...]          # band boundaries, 0 .. H
    corridor: int                  # index of the corridor band, -1 when none

    @classmethod
    def of(cls, size) -> "Layout":
        W, H = size
        nc = max(1, int(W // ROOM))
        corridor = H >= CORRIDOR_MIN_DEPTH
        rows = max(1, int((H - CORRIDOR * corridor) // ROOM))
        if corridor and rows < 2:
            rows = 2
        depth = (H - CORRIDOR * corridor) / rows
        zs, band = [0.0], -1
        for r in range(rows):
            if corridor and r == (rows + 1) // 2:
                band = len(zs) - 1
                zs.append(zs[-1] + CORRIDOR)
            zs.append(zs[-1] + depth)
        zs[-1] = H
        xs = tuple(W * k / nc for k in range(nc + 1))
        return cls(xs=xs, zs=tuple(zs), corridor=band)

    @property
    def rooms(self) -> list:
        """Regions: ('room', band, column) for each room, ('corridor', band, -1)."""
        out = []
        for r in range(len(self.zs) - 1):
            if r == self.corridor:
                out.append(("corridor", r, -1))
            else:
                out.extend(("room", r, c) for c in range(len(self.xs) - 1))
        return out

    @property
    def capacity(self) -> int:
        """Guards the layout has places for: one per region but the start room."""
        return len(self.rooms) - 1


def spec(seed: int, size=None, guards=None, lamps=None, switches=0,
         difficulty: str = "normal") -> Spec:
    """Check the generator's arguments and resolve their defaults.

    Raises
    ------
    GenerateError
        One line naming the option: negative counts, an unknown difficulty, a size out
        of range or too small for the guards, switches (not in the level format yet).
    """
    if difficulty not in PRESETS:
        raise GenerateError(f"--difficulty: unknown difficulty {difficulty!r}; expected one of "
                            f"{', '.join(DIFFICULTIES)}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**63:
        raise GenerateError(f"--seed must be an integer in 0..2**63-1, got {seed!r}")
    for name, v in (("guards", guards), ("lamps", lamps), ("switches", switches)):
        if v is not None and v < 0:
            raise GenerateError(f"--{name} must be >= 0, got {v}")
    if switches:
        raise GenerateError(f"--switches {switches}: not supported until switchable lamps land "
                            f"in the level format")
    preset = PRESETS[difficulty]
    size = tuple(float(v) for v in (size if size is not None else preset["size"]))
    if len(size) != 2 or not all(np.isfinite(size)) or \
            not all(MIN_SIDE <= v <= MAX_SIDE for v in size):
        raise GenerateError(f"--size {' '.join(f'{v:g}' for v in size)}: each side must be in "
                            f"{MIN_SIDE:g}..{MAX_SIDE:g} m")
    size = tuple(round(v * 20) / 20 for v in size)   # the file's 5 cm steps
    cap = min(Layout.of(size).capacity, MAX_GUARDS_PER_LEVEL)
    if guards is None:
        guards = min(preset["guards"], cap)
    elif guards > cap:
        raise GenerateError(f"--guards {guards}: a {size[0]:g} x {size[1]:g} m level has room "
                            f"for at most {cap} guard{'s' * (cap != 1)} (one per room or "
                            f"corridor, none in the start room); use a larger --size")
    lamps = preset["lamps"] if lamps is None else lamps
    if lamps > MAX_LAMPS_PER_LEVEL:
        raise GenerateError(f"--lamps must be <= {MAX_LAMPS_PER_LEVEL}, got {lamps}")
    return Spec(seed=int(seed), size=size, guards=int(guards), lamps=int(lamps),
                difficulty=difficulty)


def _rng(s: Spec, sub: int) -> np.random.Generator:
    key = [GENERATOR_VERSION, s.seed % 2**32, s.seed // 2**32, int(sub),
           int(round(s.size[0] * 20)), int(round(s.size[1] * 20)), s.guards, s.lamps,
           DIFFICULTIES.index(s.difficulty)]
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(key)))


def _q(v: float) -> float:
    """Round to the file's 5 cm grid (so the text is the level, to the bit)."""
    return round(float(v) * 20.0) / 20.0


def draw_level(s: Spec, sub: int = 0) -> str:
    """The TOML text of the level of ``s`` and sub-seed ``sub`` (it loads; fairness unchecked).

    Parameters
    ----------
    s : Spec
    sub : int
        Which draw: :func:`umbra.game.sim.generated.generate_fair` tries 0, 1, 2, ...

    Returns
    -------
    str
        A level file's text, the same bytes for the same arguments and
        :data:`GENERATOR_VERSION`.
    """
    return draw(s, sub).toml()


def draw(s: Spec, sub: int = 0) -> "Plan":
    """One draw of ``s`` and ``sub``, before it is written anywhere: its :meth:`Plan.toml`
    is :func:`draw_level`'s text, its :meth:`Plan.level` the same level built directly
    (no text, no parse: :func:`generated_level`)."""
    rng = _rng(s, sub)
    plan = Plan(Layout.of(s.size), s, rng, sub)
    plan.doors()
    plan.ends()
    plan.place_guards()
    plan.place_lamps()
    plan.place_crates()
    return plan


def generated_level(s: Spec, sub: int = 0, path=None, check: bool = True):
    """The :class:`~umbra.game.level.model.Level` of :func:`draw_level`'s text, built
    from the draw directly: equal, field by field, to ``load_level_text(draw_level(s,
    sub), path)`` (``tests/test_level_generate_direct.py``) at a fraction of its cost.

    Parameters
    ----------
    s : Spec
    sub : int
    path : str or os.PathLike, optional
        The level's ``path`` (default ``generated/<difficulty>-<seed>.toml``).
    check : bool
        Run the loader's geometric checks on it (:func:`check_geometry`) and raise
        their :class:`~umbra.game.level.checker.LevelError` (never seen: the generator
        only draws levels that load). The loader's structural checks (types, ranges,
        names) are not run: the draw writes only values they accept (the tests load the
        text of many seeds and compare).
    """
    if path is None:
        path = f"generated/{s.difficulty}-{s.seed}.toml"
    return draw(s, sub).level(path, check)


class Plan:
    """One draw's rooms, doors, boxes, lamps and guards (built in :func:`draw_level`'s order)."""

    def __init__(self, L: Layout, s: Spec, rng, sub: int = 0):
        self.L, self.s, self.rng, self.sub = L, s, rng, int(sub)
        self.regions = L.rooms
        self.index = {(r, c): i for i, (_, r, c) in enumerate(self.regions)}
        self.boxes, self.lamps, self.guards, self.segments = [], [], [], []
        self.door_at = {}          # frozenset of two regions -> door centre (x, z)
        self.door_w = {}           # ... -> door width (m)
        self._samples = None       # points along the patrols (_patrol_samples)

    # -- geometry of regions ------------------------------------------------------
    def region_of(self, r: int, c: int) -> int:
        return self.index[(r, -1)] if r == self.L.corridor else self.index[(r, c)]

    def rect(self, i: int):
        _, r, c = self.regions[i]
        x0, x1 = (self.L.xs[0], self.L.xs[-1]) if c < 0 else (self.L.xs[c], self.L.xs[c + 1])
        return np.array([x0, self.L.zs[r]]), np.array([x1, self.L.zs[r + 1]])

    def _edges(self):
        """Walls between regions: (a, b, orientation, fixed coordinate, span lo, span hi)."""
        xs, zs, out = self.L.xs, self.L.zs, []
        for r in range(len(zs) - 1):
            if r != self.L.corridor:
                for k in range(1, len(xs) - 1):
                    out.append((self.region_of(r, k - 1), self.region_of(r, k), "x", xs[k],
                                zs[r], zs[r + 1]))
        for r in range(1, len(zs) - 1):
            for c in range(len(xs) - 1):
                out.append((self.region_of(r - 1, c), self.region_of(r, c), "z", zs[r],
                            xs[c], xs[c + 1]))
        return out

    def doors(self) -> None:
        """A random spanning tree of doors plus extra ones; the walls around them."""
        edges = self._edges()
        order = self.rng.permutation(len(edges))
        parent = list(range(len(self.regions)))

        def root(i):
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        chosen = set()
        for e in order:
            a, b = root(edges[e][0]), root(edges[e][1])
            if a != b:
                parent[a] = b
                chosen.add(int(e))
            elif self.rng.random() < 0.2:
                chosen.add(int(e))
        self.adj = {i: set() for i in range(len(self.regions))}
        gaps = {}
        for e, (a, b, axis, at, lo, hi) in enumerate(edges):
            if e in chosen:
                w = min(self.rng.uniform(*DOOR), hi - lo - 1.2)
                mid = _q(self.rng.uniform(lo + 0.6 + w / 2, hi - 0.6 - w / 2))
                self.adj[a].add(b)
                self.adj[b].add(a)
                centre = (at, mid) if axis == "x" else (mid, at)
                self.door_at[frozenset((a, b))] = np.array(centre, float)
                self.door_w[frozenset((a, b))] = w
                gaps.setdefault((axis, at), []).append((_q(mid - w / 2), _q(mid + w / 2)))
        self._walls(gaps)

    def _walls(self, gaps) -> None:
        W, H = self.s.size
        t = WALL
        self.boxes += [("wall-north", (-t, 0, -t), (W + t, HEIGHT, 0)),
                       ("wall-south", (-t, 0, H), (W + t, HEIGHT, H + t)),
                       ("wall-west", (-t, 0, 0), (0, HEIGHT, H)),
                       ("wall-east", (W, 0, 0), (W + t, HEIGHT, H))]
        lines = {}
        for (_, _, axis, at, lo, hi) in self._edges():
            lines.setdefault((axis, at), []).append((lo, hi))
        n = 0
        for (axis, at), spans in sorted(lines.items()):
            holes = sorted(gaps.get((axis, at), []))
            for lo, hi in sorted(spans):
                cuts = [(a, b) for a, b in holes if a >= lo and b <= hi]
                pos = lo
                for a, b in cuts + [(hi, hi)]:
                    if a - pos > 0.05:
                        n += 1
                        if axis == "x":
                            self.boxes.append((f"wall-{n}", (_q(at - t / 2), 0, _q(pos)),
                                               (_q(at + t / 2), HEIGHT, _q(a))))
                        else:
                            self.boxes.append((f"wall-{n}", (_q(pos), 0, _q(at - t / 2)),
                                               (_q(a), HEIGHT, _q(at + t / 2))))
                    pos = b

    # -- start, exit, route -------------------------------------------------------
    def _bfs(self, src: int) -> dict:
        dist, prev, todo = {src: 0}, {src: None}, [src]
        for i in todo:
            for j in sorted(self.adj[i]):
                if j not in dist:
                    dist[j], prev[j] = dist[i] + 1, i
                    todo.append(j)
        self.prev = prev
        return dist

    def ends(self) -> None:
        """Start in a corner room, the exit in the room farthest from it; the route between."""
        rooms = [i for i, (k, _, _) in enumerate(self.regions) if k == "room"]
        corners = []
        for i in rooms:
            (x0, z0), (x1, z1) = self.rect(i)
            if x0 == 0 or x1 == self.s.size[0]:
                if z0 == 0 or z1 == self.s.size[1]:
                    corners.append(i)
        self.start_room = int(corners[self.rng.integers(len(corners))]) if corners else rooms[0]
        dist = self._bfs(self.start_room)
        far = max(dist.values())
        cands = [i for i in sorted(dist) if dist[i] == far and self.regions[i][0] == "room"] or \
            [i for i in sorted(dist) if dist[i] == far]
        self.exit_room = int(cands[self.rng.integers(len(cands))])
        route, i = [], self.exit_room
        while i is not None:
            route.append(i)
            i = self.prev[i]
        self.route = route[::-1]       # start room .. exit room
        (x0, z0), (x1, z1) = self.rect(self.start_room)
        self.start = np.array([_q(self.rng.uniform(x0 + 1.0, x1 - 1.0)),
                               _q(self.rng.uniform(z0 + 1.0, z1 - 1.0))])
        (x0, z0), (x1, z1) = self.rect(self.exit_room)
        corners = [(x, z) for x in (x0 + 0.45, x1 - 0.45 - 1.6) for z in (z0 + 0.45, z1 - 0.45 - 1.6)]
        if len(self.route) > 1:   # the corner farthest from the way in
            door = self.door_at[frozenset((self.route[-2], self.exit_room))]
            far = [np.linalg.norm(np.add(c, 0.8) - door) for c in corners]
            ex, ez = corners[int(np.argmax(far))]
        else:
            ex, ez = corners[int(self.rng.integers(4))]
        self.exit = (np.array([_q(ex), _q(ez)]), np.array([_q(ex + 1.6), _q(ez + 1.6)]))

    # -- guards and lamps ---------------------------------------------------------
    def _guard_order(self) -> list:
        rest = [i for i in range(len(self.regions)) if i not in self.route]
        self.rng.shuffle(rest)
        corridor = [i for i in self.route if self.regions[i][0] == "corridor"]
        way = [i for i in self.route[::-1] if i not in corridor]   # exit room first
        order = way[:1] + corridor + way[1:] + [int(i) for i in rest]
        return [i for i in order if i != self.start_room]

    def place_guards(self) -> None:
        P = PRESETS[self.s.difficulty]
        for k, i in enumerate(self._guard_order()[:self.s.guards]):
            (x0, z0), (x1, z1) = self.rect(i)
            inset = 1.0
            a0, b0, a1, b1 = x0 + inset, z0 + inset, x1 - inset, z1 - inset
            if i == self.exit_room and len(self.route) > 1:
                pts, mode = self._exit_watch(), "pingpong"
            elif self.regions[i][0] == "corridor":
                zc = _q((z0 + z1) / 2)
                pts, mode = [(_q(a0), zc), (_q(a1), zc)], "pingpong"
            elif self.rng.random() < 0.5:
                pts = [(_q(a0), _q(b0)), (_q(a1), _q(b0)), (_q(a1), _q(b1)), (_q(a0), _q(b1))]
                k0 = int(self.rng.integers(4))
                pts, mode = pts[k0:] + pts[:k0], "loop"
            else:
                if self.rng.random() < 0.5:
                    zc = _q(self.rng.uniform(b0, b1))
                    pts = [(_q(a0), zc), (_q(a1), zc)]
                else:
                    xc = _q(self.rng.uniform(a0, a1))
                    pts = [(xc, _q(b0)), (xc, _q(b1))]
                mode = "pingpong"
            speed = _q(self.rng.uniform(*P["speed"]))
            self.guards.append((f"guard-{k + 1}", pts, mode, speed))
            self.segments += [(pts[j], pts[(j + 1) % len(pts)]) for j in
                              range(len(pts) if mode == "loop" else len(pts) - 1)]

    def _exit_watch(self) -> list:
        """The exit room's guard paces across its way in, a few metres inside the door:
        whoever walks straight in crosses its beat."""
        lo, hi = self.rect(self.exit_room)
        door = self.door_at[frozenset((self.route[-2], self.exit_room))]
        # np.isclose's test (rtol 1e-5, atol 1e-8), written out: a tenth of its cost.
        near_lo = np.abs(door - lo) <= 1e-8 + 1e-5 * np.abs(lo)
        near_hi = np.abs(door - hi) <= 1e-8 + 1e-5 * np.abs(hi)
        inward = np.where(near_lo, 1.0, np.where(near_hi, -1.0, 0.0))
        side = np.abs(inward[::-1]) * self.rng.uniform(2.0, 3.5)
        a = np.clip(door + self.rng.uniform(1.5, 2.5) * inward, lo + 1.0, hi - 1.0)
        p, q = np.clip(a - side, lo + 1.0, hi - 1.0), np.clip(a + side, lo + 1.0, hi - 1.0)
        return [(_q(p[0]), _q(p[1])), (_q(q[0]), _q(q[1]))]

    def place_lamps(self) -> None:
        spots = []
        way = self.route[::-1]
        for a, b in zip(way, way[1:]):
            if self.start_room not in (a, b):
                # Over one side of the door, so its other side stays dark (a way through).
                key = frozenset((a, b))
                door = self.door_at[key]
                along = np.array([0.0, 1.0]) if door[0] in self.L.xs else np.array([1.0, 0.0])
                spots.append(door + along * self.rng.choice([-1.0, 1.0]) * 0.4 * self.door_w[key])
        others = [i for i in range(len(self.regions)) if i != self.start_room]
        self.rng.shuffle(others)
        for i in others:
            lo, hi = self.rect(i)
            spots.append((lo + hi) / 2)
        k = 0
        while len(spots) < self.s.lamps and others:
            lo, hi = self.rect(others[k % len(others)])
            spots.append(lo + 1.0 + self.rng.random(2) * np.maximum(hi - lo - 2.0, 0.0))
            k += 1
        for n, p in enumerate(spots[:self.s.lamps]):
            self.lamps.append((f"lamp-{n + 1}", (_q(p[0]), 2.9, _q(p[1])),
                               _q(self.rng.uniform(28.0, 34.0)), _q(self.rng.uniform(4.5, 5.5))))

    # -- crates -------------------------------------------------------------------
    def _clear(self, lo, hi, margin: float) -> bool:
        """Whether the rectangle lo-hi keeps ``margin`` from the start, exit and patrols."""
        # Plain floats: the same comparisons as on (2,) arrays, without numpy's overhead.
        lx, lz = float(lo[0]) - margin, float(lo[1]) - margin
        hx, hz = float(hi[0]) + margin, float(hi[1]) + margin
        sx, sz = (float(v) for v in self.start)
        if lx < sx < hx and lz < sz < hz:
            return False
        (e0x, e0z), (e1x, e1z) = ((float(a), float(b)) for a, b in self.exit)
        if e1x > lx and e1z > lz and e0x < hx and e0z < hz:
            return False
        x, z = self._patrol_samples().T
        return not ((x > lx) & (x < hx) & (z > lz) & (z < hz)).any()

    def _patrol_samples(self) -> np.ndarray:
        """(64 S, 2) points along the patrols' S segments (64 a segment, both ends), the
        same floats for each segment as ``a + t (b - a)`` of it alone."""
        if self._samples is None:
            t = np.linspace(0.0, 1.0, 64)[None, :, None]
            a = np.array([a for a, _ in self.segments], float).reshape(-1, 1, 2)
            b = np.array([b for _, b in self.segments], float).reshape(-1, 1, 2)
            self._samples = (a + t * (b - a)).reshape(-1, 2)
        return self._samples

    def place_crates(self) -> None:
        n = 0
        for i, (kind, _, _) in enumerate(self.regions):
            if kind != "room":
                continue
            lo, hi = self.rect(i)
            placed = []
            for _ in range(int(self.rng.integers(0, 3))):
                size = self.rng.uniform(0.8, 1.6, 2)
                room = hi - lo - 2.0 - size
                if np.any(room <= 0):
                    continue
                c0 = np.array([_q(v) for v in lo + 1.0 + self.rng.random(2) * room])
                c1 = np.array([_q(v) for v in c0 + size])
                if not self._clear(c0, c1, 0.6) or any(
                        np.all(c1 + 0.8 > p0) and np.all(c0 - 0.8 < p1) for p0, p1 in placed):
                    continue
                placed.append((c0, c1))
                n += 1
                h = _q(self.rng.uniform(1.0, 1.5))
                self.boxes.append((f"crate-{n}", (c0[0], 0.0, c0[1]), (c1[0], h, c1[1])))

    # -- the file -----------------------------------------------------------------
    def toml(self) -> str:
        """The level file's text (:func:`draw_level`)."""
        s, P, sub = self.s, PRESETS[self.s.difficulty], self.sub
        W, H = s.size
        f = _fmt
        out = [f"# Generated by `umbra level generate {s.args()}`",
               f"# (generator version {GENERATOR_VERSION}, draw {sub}).", "",
               "[level]", f'name = "Generated {s.difficulty} {s.seed}"',
               f'description = "{DESCRIPTION}"',
               f"ambient = {AMBIENT}", "", "[world]", "min = [0.0, 0.0]", f"max = [{f(W)}, {f(H)}]",
               "", "[player]", f"start = [{f(self.start[0])}, {f(self.start[1])}]", "",
               "[exit]", f"min = [{f(self.exit[0][0])}, {f(self.exit[0][1])}]",
               f"max = [{f(self.exit[1][0])}, {f(self.exit[1][1])}]"]
        for name, lo, hi in self.boxes:
            colour = CRATE_COLOUR if name.startswith("crate") else WALL_COLOUR
            out += ["", "[[box]]", f'name = "{name}"', f"min = [{', '.join(f(v) for v in lo)}]",
                    f"max = [{', '.join(f(v) for v in hi)}]", f"color = [{colour}]"]
        for name, pos, outer, rng in self.lamps:
            out += ["", "[[lamp]]", f'name = "{name}"', f"position = [{', '.join(f(v) for v in pos)}]",
                    f"direction = [{LAMP_DIRECTION}]", f"outer_angle = {f(outer)}",
                    f"inner_angle = {f(_q(outer * 0.7))}", f"range = {f(rng)}",
                    f"intensity = {LAMP_INTENSITY}", f"color = [{LAMP_COLOUR}]"]
        for name, pts, mode, speed in self.guards:
            out += ["", "[[guard]]", f'name = "{name}"',
                    f"patrol = [{', '.join(f'[{f(x)}, {f(z)}]' for x, z in pts)}]",
                    f'mode = "{mode}"', f"speed = {f(speed)}", "", "[guard.light]"]
            out += [f"{k} = {f(v)}" for k, v in P["light"].items()]
        out += ["", "[tuning]"] + [f"{k} = {f(v)}" for k, v in P["tuning"].items()]
        return "\n".join(out) + "\n"

    def level(self, path, check: bool = True):
        """The :class:`~umbra.game.level.model.Level` the loader makes of :meth:`toml`'s
        text (:func:`generated_level`): each value is the float its text parses to, each
        element built as :mod:`umbra.game.level.sections` builds it."""
        from pathlib import Path

        from umbra.engine.cone import Spotlight
        from umbra.game.level.limits import DEFAULT_FLOOR_COLOR, GUARD_LIGHT_DEFAULTS
        from umbra.game.level.model import Box, Guard, GuardLight, Lamp, Level, read_only
        from umbra.game.level.tuning import Tuning

        s, P, n = self.s, PRESETS[self.s.difficulty], _num
        colours = {c: read_only(_floats(c)) for c in (WALL_COLOUR, CRATE_COLOUR)}
        # One read-only array of every box's corners; each box holds its rows (views).
        corners = read_only([[n(v) for v in lo] + [n(v) for v in hi]
                             for _, lo, hi in self.boxes]).reshape(-1, 2, 3)
        boxes = tuple(Box(name=name, min=corners[k, 0], max=corners[k, 1],
                          color=colours[CRATE_COLOUR if name.startswith("crate") else WALL_COLOUR])
                      for k, (name, _, _) in enumerate(self.boxes))
        down, lamp_colour = tuple(_floats(LAMP_DIRECTION)), tuple(_floats(LAMP_COLOUR))
        lamps = tuple(Lamp(name=name, light=Spotlight(
            position=tuple(n(v) for v in pos), direction=down,
            outer_angle=math.radians(n(outer)), inner_angle=math.radians(n(_q(outer * 0.7))),
            range=n(rng), intensity=float(LAMP_INTENSITY), color=lamp_colour))
            for name, pos, outer, rng in self.lamps)
        d = GUARD_LIGHT_DEFAULTS
        light = {k: n(v) for k, v in P["light"].items()}
        carried = GuardLight(
            outer_angle=math.radians(light["outer_angle"]),
            inner_angle=math.radians(light["inner_angle"]), range=light["range"],
            intensity=light["intensity"], color=read_only(d["color"]), height=d["height"],
            pitch=math.radians(d["pitch"]), sweep_angle=math.radians(d["sweep_angle"]),
            sweep_period=d["sweep_period"])
        guards = tuple(Guard(name=name, patrol=read_only([[n(x), n(z)] for x, z in pts]),
                             mode=mode, speed=n(speed), light=carried)
                       for name, pts, mode, speed in self.guards)
        tuning = Tuning(**{k: n(v) for k, v in P["tuning"].items()})
        path = Path(path)
        wmin, wmax = read_only([0.0, 0.0]), read_only([n(s.size[0]), n(s.size[1])])
        start = read_only([n(self.start[0]), n(self.start[1])])
        emin, emax = (read_only([n(v) for v in e]) for e in self.exit)
        if check:
            _check(path, wmin, wmax, start, emin, emax, boxes, lamps, guards, tuning)
        return Level(path=path, name=f"Generated {s.difficulty} {s.seed}",
                     description=DESCRIPTION, world_min=wmin, world_max=wmax,
                     floor_color=read_only(DEFAULT_FLOOR_COLOR), ambient=float(AMBIENT),
                     boxes=boxes, meshes=(), lamps=lamps, player_start=start, exit_min=emin,
                     exit_max=emax, guards=guards, tuning=tuning)


def _check(path, wmin, wmax, start, emin, emax, boxes, lamps, guards, tuning) -> None:
    """The loader's geometric checks of a directly built level; LevelError on a problem."""
    from umbra.game.level.checker import Checker, LevelError
    from umbra.game.level.geometry import check_geometry

    ck = Checker(str(path))
    check_geometry(ck, wmin, wmax, start, emin, emax, boxes, (), lamps, guards,
                   tuning.player_radius, use_radius=tuning.use_radius)
    if ck.errors:
        raise LevelError(ck.errors, path, ck.places)


def _num(v) -> float:
    """A number as the file holds it: the float its text (:func:`_fmt`) parses to.

    ``round(v, 2)`` is that float: Python rounds the exact binary value to two decimals
    as ``f"{v:.2f}"`` does and returns the nearest double, which is what parsing the
    text gives (the trailing zeros :func:`_fmt` strips change nothing)."""
    return round(float(v), 2)


def _floats(text: str) -> list:
    """The floats of a comma-separated list of the file's literals."""
    return [float(v) for v in text.split(", ")]


def _fmt(v) -> str:
    """A number as the file writes it: at most two decimals, always a float literal."""
    text = f"{float(v):.2f}".rstrip("0")
    return text + "0" if text.endswith(".") else text

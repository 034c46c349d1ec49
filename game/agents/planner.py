"""A stop-and-go planner that wins (or loses) a level by searching the pure world.

:func:`plan_escape` follows a dark grid path to the exit and, before each short move,
forks the world (:func:`umbra.game.world.step` never mutates its argument, so forking is free)
and looks ahead: it advances if no guard would perceive the player in the next
``lookahead`` steps of that move, otherwise it waits, otherwise it backs off along the
way it came; a decision point with no safe move left is abandoned and the search backs
up to the previous one (depth first). :func:`plan_capture` does the opposite: it walks
straight at the nearest guard. Both return a :class:`Plan` whose inputs replay to the
same outcome, because the step is deterministic.

Two things make the search cheap without changing a single decision it takes:

* **Look-ahead reuse.** The look-ahead of a move already computes the worlds the move
  then really goes through, so the decision's ``decide`` steps are taken from it, not
  stepped again; and when the next decision tries the same move, its look-ahead
  overlaps the previous one in all but the last ``decide`` steps, so only those are
  simulated. A run of advances costs ``decide`` steps per decision instead of
  ``decide + lookahead``.
* **Out-of-range skip.** A guard can only perceive the player within
  ``max(view_distance, close_radius)`` of it (:func:`umbra.game.world.detection.perceive`); when
  every guard is farther than that plus the distance both could close during the
  look-ahead (fastest guard and fastest player stance) plus a margin, the look-ahead
  is known to be unseen and is not simulated at all.

No GL here: numpy, scipy and the pure game modules only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from umbra.game.agents.darkpath import dark_path
from umbra.game.world.arena import Arena
from umbra.game.world.lamps import BUSY_EPS
from umbra.game.world.player import INPUT_COLUMNS, Inputs
from umbra.game.world.state import DT, World
from umbra.game.world.switches import switch_in_reach
from umbra.game.world.update import new_world
from umbra.game.world.update import rollout, step

DECIDE = 10
"""Steps per decision of :func:`plan_escape` (1/6 s at 60 Hz)."""

LOOKAHEAD = 90
"""Steps :func:`plan_escape` simulates ahead of each move (1.5 s at 60 Hz)."""

SWITCH_AFTER = 300
"""Decisions the plain search of a level with lamp switches gets before the switches are
tried (the full budget again after them, if none helps)."""

MOVES = (1, 0, -1)
"""The planner's moves, in the order tried: advance, wait, back off."""

_SKIP_MARGIN = 2.0  # m: slack in the out-of-range test (path ends snapped to cell centres)


@dataclass(frozen=True, eq=False)
class Plan:
    """A planned input sequence and where it leads.

    Attributes
    ----------
    inputs : (T, 5) float array
        One row ``[move_x, move_z, sprint, sneak, use]`` per 60 Hz step
        (:meth:`umbra.game.world.player.Inputs.from_array`); replaying them from
        ``new_world(arena, seed)`` reproduces :attr:`world` exactly.
    world : World
        The world after the last input.
    seed : int
        Seed of the world the plan was made (and must be replayed) in.
    expansions : int
        Search decisions tried (0 for :func:`plan_capture`).
    steps_simulated : int
        Game steps the planner computed in total (search cost).
    switched : tuple of str
        Names of the lamps the plan puts out at their switches (empty: none).
    """

    inputs: np.ndarray
    world: World
    seed: int
    expansions: int = 0
    steps_simulated: int = 0
    switched: tuple = ()

    @property
    def status(self) -> str:
        """Outcome: 'escaped', 'caught' or 'playing' (the search gave up)."""
        return self.world.status

    @property
    def won(self) -> bool:
        return self.world.status == "escaped"

    @property
    def steps(self) -> int:
        return len(self.inputs)

    @property
    def time(self) -> float:
        """Game time of the plan (s)."""
        return self.world.time

    def replay(self, level=None) -> World:
        """Step the inputs from a fresh world; returns the final world.

        Parameters
        ----------
        level : Level or Arena, optional
            Defaults to the arena the plan was made in.
        """
        w = new_world(self.world.arena if level is None else level, seed=self.seed)
        out = rollout(w, self.inputs)
        return out[-1] if out else w


def _arena(level) -> Arena:
    return level if isinstance(level, Arena) else Arena.from_level(level)


def towards(pos, goal, sneak: bool = False) -> Inputs:
    """Inputs that walk from floor point ``pos`` to ``goal`` (slowing within 0.1 m)."""
    d = np.asarray(goal, float) - np.asarray(pos, float)
    n = float(np.hypot(*d))
    if n < 1e-6:
        return Inputs(sneak=sneak)
    s = min(1.0, n / 0.1)
    return Inputs(d[0] / n * s, d[1] / n * s, sneak=sneak)


class PathFollower:
    """Walks a waypoint list forwards or backwards: the planner's three moves.

    The follower's only state is the index ``k`` of the waypoint it heads for, so it
    is copied with each forked world.

    Parameters
    ----------
    waypoints : (K, 2) array
    reach : float
        A waypoint closer than this (m) counts as reached.
    """

    def __init__(self, waypoints, reach: float = 0.1):
        self.wps = np.asarray(waypoints, float)
        self.reach = reach
        self.k = 0

    def copy(self) -> "PathFollower":
        f = PathFollower.__new__(PathFollower)
        f.wps, f.reach, f.k = self.wps, self.reach, self.k
        return f

    def _dist(self, i: int, pos) -> float:
        d = self.wps[i] - pos
        return float(np.hypot(d[0], d[1]))

    def inputs(self, world: World, move: int, sneak: bool) -> Inputs:
        """This step's inputs for ``move`` (+1 advance, 0 wait, -1 back off)."""
        pos = world.player_pos
        if move == 0:
            return Inputs(sneak=sneak)
        if move > 0:
            while self.k < len(self.wps) - 1 and self._dist(self.k, pos) < self.reach:
                self.k += 1
            return towards(pos, self.wps[self.k], sneak)
        back = max(self.k - 1, 0)
        if self.k > 0 and self._dist(back, pos) < self.reach:
            self.k -= 1
        return towards(pos, self.wps[max(self.k - 1, 0)], sneak)


def exit_centre(level) -> np.ndarray:
    """Centre (2,) of a level's exit rectangle."""
    level = level.level if isinstance(level, Arena) else level
    return (np.asarray(level.exit_min, float) + np.asarray(level.exit_max, float)) / 2


class _Tail:
    """The part of a move's look-ahead that lies beyond the child it created.

    ``chunks`` are consecutive blocks of ``decide`` steps, each ``(world, follower,
    inputs)`` at its end; ``partial`` the inputs of an unfinished block; ``world`` and
    ``follower`` the state after the last verified step; ``verified`` the steps checked
    unseen past the child; ``escaped`` whether the look-ahead reached the exit.
    """

    __slots__ = ("move", "chunks", "partial", "world", "follower", "verified", "escaped")

    def __init__(self, move, chunks, partial, world, follower, verified, escaped):
        self.move, self.chunks, self.partial = move, chunks, partial
        self.world, self.follower, self.verified, self.escaped = world, follower, verified, escaped


class _Lookahead:
    """Forks the world for one move and says whether it stays unseen.

    A node keeps the tail of the look-ahead that created it (:class:`_Tail`), so that
    trying the same move again only simulates the steps not yet seen, and its child is
    read from the recorded blocks instead of being stepped again.
    """

    def __init__(self, arena: Arena, lookahead: int, decide: int, sneak: bool):
        T = arena.tuning
        self.lookahead, self.decide, self.sneak = lookahead, decide, sneak
        self.reach = max(T.view_distance, T.close_radius)
        v_guard = max([T.investigate_speed, *np.asarray(arena.guard_speed, float).tolist()])
        v_player = max(T.walk_speed, T.sneak_speed, T.sprint_speed)
        self.closing = (v_guard + v_player) * DT  # m per step, at most
        self.steps = 0      # game steps simulated
        self.skipped = 0    # look-aheads skipped as out of range
        self.expansions = 0  # search decisions tried, over every search

    def out_of_range(self, world: World, n: int) -> bool:
        """No guard can get within perception range during ``n`` steps."""
        if len(world.guard_pos) == 0:
            return True
        d = np.hypot(*(world.guard_pos - world.player_pos).T).min()
        return bool(d > self.reach + self.closing * (n + 1) + _SKIP_MARGIN)

    def run(self, world: World, follower: PathFollower, move: int, tail: "_Tail | None"):
        """Look ahead of ``move`` from ``world``.

        Returns
        -------
        child : tuple (world, follower, inputs) or None
            The world ``decide`` steps into the move (sooner if it escaped), the
            follower there and the inputs that led there; None when the move is not safe.
        tail : _Tail or None
            What the child may continue its own look-ahead of the same move from.
        """
        n, dec, sneak = self.lookahead, self.decide, self.sneak
        if self.out_of_range(world, n):
            self.skipped += 1
            f, w, used = follower.copy(), world, []
            for _ in range(dec):
                inp = f.inputs(w, move, sneak)
                used.append(inp)
                w = step(w, inp)
                self.steps += 1
                if w.status != "playing":
                    break
            return (w, f, used), None
        if tail is not None and tail.move == move:
            chunks, cur, w, f = list(tail.chunks), list(tail.partial), tail.world, tail.follower.copy()
            verified, escaped = tail.verified, tail.escaped
        else:
            chunks, cur, w, f, verified, escaped = [], [], world, follower.copy(), 0, False
        while verified < n and not escaped:
            inp = f.inputs(w, move, sneak)
            cur.append(inp)
            w = step(w, inp)
            verified += 1
            self.steps += 1
            if w.status == "escaped":
                escaped = True
            elif w.status != "playing" or w.guard_sees.any():
                return None, None
            if len(cur) == dec or escaped:
                chunks.append((w, f.copy(), cur))
                cur = []
        child = chunks[0]
        rest = _Tail(move, chunks[1:], cur, w, f, verified - len(child[2]), escaped)
        return child, rest


def plan_escape(level, seed: int = 0, max_expansions: int = 1500, *, lookahead: int = LOOKAHEAD,
                decide: int = DECIDE, sneak: bool = True, path=None,
                switches: bool = True) -> Plan:
    """Depth-first stop-and-go search from the player start to the exit.

    Each search node is a world at a decision point; its moves are tried in the order
    advance, wait, back off (:data:`MOVES`), each only if a look-ahead of ``lookahead``
    steps of that move is unseen by every guard; the chosen move is then taken for
    ``decide`` steps. A node with no safe move left is abandoned and the search backs
    up to the previous decision.

    When that finds no way out and the level has lamp switches, the search is tried
    again over lamp states (:func:`_via_switch`): to each lit lamp's switch first (in
    file order), put the lamp out there, and on to the exit along the dark path of the
    lamp states after it, knowing from its own look-ahead that a guard may come to
    light it again.

    Parameters
    ----------
    level : Level or Arena
        Pass the arena to share it with later replays and episodes.
    seed : int
        World seed (the searching guards' wandering).
    max_expansions : int
        Decisions tried before giving up (per search: the one to the exit, then each
        leg through a switch; with switches the plain search first gets
        :data:`SWITCH_AFTER`, and the rest only if no switch helps).
    lookahead, decide : int
        Steps of look-ahead per move and steps per decision (``lookahead >= decide``).
    sneak : bool
        Sneak the whole way (slower, much harder to see).
    path : (K, 2) array, optional
        Waypoints to follow; defaults to :func:`dark_path` to the exit's centre.
    switches : bool
        Whether to try the lamp switches when the plain search fails.

    Returns
    -------
    Plan
        ``plan.won`` tells whether the exit was reached; otherwise the plan ends at the
        deepest decision still on the search stack of the plain search (the start if
        none). ``plan.switched`` names the lamps it put out.

    Examples
    --------
    >>> from umbra.game.level import load_level                      # doctest: +SKIP
    >>> plan = plan_escape(load_level("levels/tutorial.toml"))  # doctest: +SKIP
    >>> plan.won, plan.replay().status                          # doctest: +SKIP
    (True, 'escaped')
    """
    if lookahead < decide or decide < 1:
        raise ValueError(f"need lookahead >= decide >= 1, got {lookahead}, {decide}")
    arena = _arena(level)
    if path is None:
        path = dark_path(arena, exit_centre(arena))
    start = new_world(arena, seed=seed)
    look = _Lookahead(arena, lookahead, decide, sneak)
    # With switches to try, the plain search first gets a short budget: a win within it
    # is the very plan the full budget finds (the search is deterministic), and a level
    # that needs a lamp put out does not pay the whole plain search first.
    lamps = [int(k) for k in arena.level.switch_lamps if start.lamps_on[k]] if switches else []
    quick = min(max_expansions, SWITCH_AFTER) if lamps else max_expansions
    plain = _search(look, start, path, _escaped, quick)
    out = plain
    if not plain.reached and lamps:
        for lamp in lamps:
            got = _via_switch(arena, look, start, lamp, max_expansions)
            if got is not None:
                out = got
                break
        if not out.reached and quick < max_expansions:
            out = _search(look, start, path, _escaped, max_expansions)
    rows = np.array([inp.to_array() for chunk in out.chunks for inp in chunk], float)
    return Plan(inputs=rows.reshape(-1, INPUT_COLUMNS), world=out.world, seed=int(seed),
                expansions=look.expansions, steps_simulated=look.steps,
                switched=tuple(arena.level.lamps[k].name for k in out.switched))


@dataclass
class _Found:
    """A search's end: the world, the input chunks that led there, whether it reached
    its goal, and the lamps switched on the way."""

    world: World
    chunks: list
    reached: bool
    switched: tuple = ()


def _escaped(world: World) -> bool:
    return world.status == "escaped"


def _search(look: "_Lookahead", start: World, path, goal, max_expansions: int) -> _Found:
    """The stop-and-go search from ``start`` along ``path`` until ``goal(world)``."""
    first = PathFollower(np.vstack([np.asarray(start.player_pos, float), path]))
    # Stack entries: [world, follower, moves left to try, inputs that led here (a list of
    # chunks), tail of the look-ahead that created it].
    stack = [[start, first, list(MOVES), [], None]]
    expansions = 0
    while stack and expansions < max_expansions:
        expansions += 1
        look.expansions += 1
        node = stack[-1]
        world, follower, moves, used, tail = node
        if goal(world):
            return _Found(world, used, True)
        if not moves:
            stack.pop()
            continue
        move = moves.pop(0)
        if tail is not None and tail.move == move:
            node[4] = None  # a tail serves one try; free its worlds
        child, new_tail = look.run(world, follower, move, tail)
        if child is None:
            continue
        w, f, inputs = child
        if w.status == "caught":
            continue
        stack.append([w, f, list(MOVES), used + [inputs], new_tail])
    if stack:
        return _Found(stack[-1][0], stack[-1][3], False)
    return _Found(start, [], False)


def _via_switch(arena: Arena, look: "_Lookahead", start: World, lamp: int,
                max_expansions: int) -> "_Found | None":
    """Sneak to ``lamp``'s switch, put it out, then escape; None if any leg fails.

    The press is one step of use; the player then stands while the switch is worked
    (``use_seconds``), and that wait must go unseen too."""
    sw = np.asarray(arena.level.lamps[lamp].switch, float)
    to = _search(look, start, dark_path(arena, sw, start=start.player_pos),
                 lambda w: switch_in_reach(w.level, w.player_pos) == lamp, max_expansions)
    if not to.reached:
        return None
    w, used = to.world, [Inputs(sneak=look.sneak, use=True)]
    w = step(w, used[0])
    while w.status == "playing" and w.player_busy > BUSY_EPS and not w.guard_sees.any():
        used.append(Inputs(sneak=look.sneak))
        w = step(w, used[-1])
    look.steps += len(used)
    if w.status != "playing" or w.guard_sees.any() or w.lamps_on[lamp]:
        return None
    path = dark_path(arena, exit_centre(arena), lamps_on=w.lamps_on, start=w.player_pos)
    on = _search(look, w, path, _escaped, max_expansions)
    if not on.reached:
        return None
    return _Found(on.world, to.chunks + [used] + on.chunks, True, (lamp,))


def plan_capture(level, seed: int = 0, max_steps: int = 60 * 90, *, repath_every: int = 20) -> Plan:
    """Walk (not sneak) straight at the nearest guard until caught.

    The grid path to the nearest guard is re-planned every ``repath_every`` steps, as
    the guard moves.

    Parameters
    ----------
    level : Level or Arena
    seed : int
    max_steps : int
        Give up after this many steps (the plan's status is then 'playing').

    Returns
    -------
    Plan
    """
    arena = _arena(level)
    pf = arena.paths
    world = new_world(arena, seed=seed)
    rows = []
    path, k, g = None, 0, 0
    for i in range(max_steps):
        if world.status != "playing" or not arena.n_guards:
            break
        if i % repath_every == 0:
            g = int(np.argmin(np.hypot(*(world.guard_pos - world.player_pos).T)))
            path = pf.path(world.player_pos, world.guard_pos[g])
            k = 0
        if path is None or not len(path):
            inp = towards(world.player_pos, world.guard_pos[g])
        else:
            while k < len(path) - 1 and np.hypot(*(path[k] - world.player_pos)) < 0.2:
                k += 1
            inp = towards(world.player_pos, path[k])
        rows.append(inp.to_array())
        world = step(world, inp)
    return Plan(inputs=np.array(rows, float).reshape(-1, INPUT_COLUMNS), world=world,
                seed=int(seed), steps_simulated=len(rows))

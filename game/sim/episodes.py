"""One headless episode: a level, a policy, a seed -> :class:`EpisodeResult`.

Everything is deterministic: the world is seeded (:func:`umbra.game.world.new_world`) and the
random walk draws from its own generator seeded from the episode seed. No GL here.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from umbra.game.agents.scripted import POLICIES, make_policy
from umbra.game.world.arena import Arena
from umbra.game.world.player import INPUT_COLUMNS
from umbra.game.world.state import DT, check_seed
from umbra.game.world.update import new_world
from umbra.game.world.update import step

OUTCOMES = ("escaped", "caught", "timeout")


@dataclass(frozen=True)
class EpisodeResult:
    """What happened in one headless episode (plain values: picklable, JSON-friendly).

    Attributes
    ----------
    level : str
        Level name.
    policy : str
    seed : int
    status : str
        'escaped', 'caught', or 'timeout' (still playing after ``max_seconds``).
    time : float
        Game seconds played.
    steps : int
        60 Hz steps played.
    max_exposure : float
        Highest light meter reading (:attr:`umbra.game.world.World.exposure`) of the episode.
    times_seen : int
        Sightings: how many times a guard started perceiving the player (a guard that
        keeps perceiving it for several steps counts once).
    seen_steps : int
        Steps on which at least one guard perceived the player.
    player_pos : tuple of float
        Final player floor position (x, z).
    guard_pos : tuple of tuple of float
        Final guard floor positions, in level order.
    caught_by : tuple of str
        Names of the guards that raised the alarm (ALERT at the end); empty unless
        caught.
    switches : int
        Times the player worked a lamp switch.
    inputs : (steps, 5) float array or None
        The input rows ``[move_x, move_z, sprint, sneak, use]`` played, one per step, when
        the episode was run with ``record_inputs=True`` (else None). Not part of
        equality, ``repr`` or :meth:`to_dict`.
    """

    level: str
    policy: str
    seed: int
    status: str
    time: float
    steps: int
    max_exposure: float
    times_seen: int
    seen_steps: int
    player_pos: tuple
    guard_pos: tuple
    caught_by: tuple = ()
    switches: int = 0
    inputs: np.ndarray | None = field(default=None, compare=False, repr=False)

    @property
    def won(self) -> bool:
        return self.status == "escaped"

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("inputs", None)
        d["player_pos"] = list(self.player_pos)
        d["guard_pos"] = [list(p) for p in self.guard_pos]
        d["caught_by"] = list(self.caught_by)
        return d


# -- episodes -------------------------------------------------------------------------
_ARENAS: dict[str, Arena] = {}


def forget_arena(path) -> None:
    """Drop the arena of the level file ``path`` from :func:`load_arena`'s cache (a
    temporary file whose path may be reused for other content)."""
    _ARENAS.pop(str(Path(path).resolve()), None)


def load_arena(level) -> Arena:
    """An :class:`Arena` from a level path, a :class:`Level` or an arena (returned as is).

    A file's arena is built once per process and reused (a worker runs many episodes
    of one level). Raises :class:`umbra.game.level.LevelError` for a missing or broken
    level file, naming the path as given.
    """
    if isinstance(level, Arena):
        return level
    if isinstance(level, (str, Path)):
        from umbra.game.level.loader import load_level

        key = str(Path(level).resolve())
        if key not in _ARENAS:
            if len(_ARENAS) >= 8:
                _ARENAS.clear()
            _ARENAS[key] = Arena.from_level(load_level(level))
        return _ARENAS[key]
    return Arena.from_level(level)


def run_episode(level_path, policy: str = "planner", seed: int = 0,
                max_seconds: float = 120.0, record_inputs: bool = False) -> EpisodeResult:
    """Play one episode headless.

    Parameters
    ----------
    level_path : str, Path, Level or Arena
        A level file (an arena is built once per file per process and reused), or a
        loaded level or arena.
    policy : str
        One of :data:`POLICIES`.
    seed : int
        World seed (and the policy's), ``0 .. 2**63 - 1`` (ValueError otherwise).
    max_seconds : float
        Game time after which a still running episode ends as 'timeout'.
    record_inputs : bool
        Keep the input rows played in :attr:`EpisodeResult.inputs`.

    Returns
    -------
    EpisodeResult
    """
    if policy not in POLICIES:
        raise ValueError(f"unknown policy {policy!r}; expected one of {', '.join(POLICIES)}")
    if not max_seconds > 0:
        raise ValueError(f"max_seconds must be > 0, got {max_seconds}")
    seed = check_seed(seed)
    arena = load_arena(level_path)
    act = make_policy(policy, arena, seed)
    world = new_world(arena, seed=seed)
    max_steps = int(round(max_seconds / DT))
    max_e = float(world.exposure)
    sightings = seen_steps = switches = 0
    before = np.zeros(arena.n_guards, bool)
    rows = [] if record_inputs else None
    while world.status == "playing" and world.frame < max_steps:
        inp = act(world)
        if rows is not None:
            rows.append(inp.to_array())
        world = step(world, inp)
        max_e = max(max_e, float(world.exposure))
        sees = world.guard_sees
        sightings += int((sees & ~before).sum())
        seen_steps += bool(sees.any())
        switches += bool(world.player_switched)
        before = sees
    return EpisodeResult(
        level=arena.level.name, policy=policy, seed=int(seed),
        status="timeout" if world.status == "playing" else world.status,
        time=round(float(world.time), 9), steps=int(world.frame), max_exposure=max_e,
        times_seen=sightings, seen_steps=seen_steps,
        player_pos=tuple(float(v) for v in world.player_pos),
        guard_pos=tuple(tuple(float(v) for v in p) for p in world.guard_pos),
        caught_by=caught_by(arena, world.status, world.guard_state), switches=switches,
        inputs=None if rows is None else np.array(rows, float).reshape(-1, INPUT_COLUMNS))


def caught_by(arena: Arena, status: str, guard_state) -> tuple:
    """Names of the guards in ALERT when an episode ended caught (else empty)."""
    from umbra.game.world.guards import ALERT

    if status != "caught":
        return ()
    return tuple(g.name for g, s in zip(arena.level.guards, guard_state) if s == ALERT)


def wilson_interval(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score interval (95 % for the default z) of a rate of k in n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, float(mid - half)), min(1.0, float(mid + half)))


def summarize(results: list[EpisodeResult]) -> dict:
    """Counts per outcome, the win rate with its 95 % Wilson interval, mean and median
    game times (of all episodes and of the won ones; None if none) and how many
    episodes each guard ended by raising the alarm (guards that never did are absent)."""
    won = [r for r in results if r.won]
    catches: dict[str, int] = {}
    for r in results:
        for name in r.caught_by:
            catches[name] = catches.get(name, 0) + 1
    lo, hi = wilson_interval(len(won), len(results))
    return {"episodes": len(results), "won": len(won),
            "caught": sum(r.status == "caught" for r in results),
            "timeout": sum(r.status == "timeout" for r in results),
            "mean_time_won": (sum(r.time for r in won) / len(won)) if won else None,
            "mean_time": (sum(r.time for r in results) / len(results)) if results else None,
            "win_rate": len(won) / len(results) if results else None,
            "win_rate_ci95": [lo, hi],
            "median_time": float(np.median([r.time for r in results])) if results else None,
            "median_time_won": float(np.median([r.time for r in won])) if won else None,
            "catches_per_guard": catches}

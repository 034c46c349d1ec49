"""Where worlds start and step: :func:`new_world` / :func:`new_batch`, :func:`step` /
:func:`step_batch`, :func:`rollout`, :func:`reset_where`.

Everything that steps worlds (the window, ``umbra sim``, the Gymnasium environments,
``umbra level check --beatable``) comes through here, and here runs the compiled step
(:mod:`umbra.game.world.compiled.step`). ``UMBRA_STEP=reference`` runs the readable
reference (:mod:`umbra.game.world.reference`, one world at a time, about a hundred times
slower) instead: the same bits, with no compiler involved.

:func:`step` never mutates its argument and returns a new
:class:`~umbra.game.world.state.World`, so a rollout can be replayed, forked or compared.
"""

from __future__ import annotations

import os
import numpy as np

from umbra.game.world import reference
from umbra.game.world.arena import Arena, per_arena
from umbra.game.world.batch import WorldBatch, check_actions, pad_paths
from umbra.game.world.compiled import step as compiled
from umbra.game.world.player import Inputs
from umbra.game.world.state import DT, MAX_SEED, World, check_seed, new_world_fields

STEPS = ("compiled", "reference")
"""The two forms of the step: the fast compiled one and the readable reference."""

_ASKED = os.environ.get("UMBRA_STEP", "compiled")
STEP = "reference" if _ASKED == "numpy" else _ASKED
"""The form that runs (environment variable ``UMBRA_STEP``, default ``compiled``; the old
``numpy``, whose numpy program is gone, selects the reference)."""


def _form(which: str | None) -> str:
    which = STEP if which is None else which
    if which not in STEPS:
        raise ValueError(f"step must be one of {', '.join(STEPS)}, got {which!r}")
    return which


def step_batch(batch: WorldBatch, inputs=None, dt: float = DT, active=None,
               form: str | None = None) -> WorldBatch:
    """Advance every playing world of ``batch`` by ``dt`` under its row of ``inputs``.

    :func:`umbra.game.world.compiled.step.step_batch` (whose docstring gives the
    parameters), or with ``form="reference"`` (default :data:`STEP`) the reference step
    of each world in turn: the same bits.
    """
    if _form(form) == "compiled":
        return compiled.step_batch(batch, inputs, dt, active)
    if hasattr(batch.arena, "lv"):
        raise ValueError("step_batch: a mixed batch (worlds on different levels) steps in the "
                         "compiled form only; step its worlds one by one for the reference")
    inp = check_actions(inputs, len(batch))
    if not dt > 0 or not np.isfinite(dt):
        raise ValueError(f"dt must be finite and > 0, got {dt}")
    on = np.ones(len(batch), bool) if active is None else np.asarray(active, bool)
    worlds = [reference.step_reference(w, inp[i], dt) if on[i] else w
              for i, w in enumerate(batch.worlds())]
    return WorldBatch.stack(worlds)


def step(world: World, inputs: Inputs | np.ndarray | None = None, dt: float = DT,
         form: str | None = None) -> World:
    """Advance ``world`` by ``dt`` seconds under ``inputs``; returns a new world.

    Order: the player moves (with collision) -> guards move by their state -> lights
    are placed at the new poses -> exposure and perception -> meters -> state
    transitions -> episode status (the four stages of
    :mod:`umbra.game.world.reference`). A world that is no longer 'playing' is returned
    unchanged.

    Parameters
    ----------
    world : World
        Not modified.
    inputs : Inputs or array_like, shape (5,) or (4,), optional
        ``[move_x, move_z, sprint, sneak, use]`` rows (sprint/sneak/use held when > 0.5;
        no ``use`` column: not held); None
        means no input (stand still, walking stance).
    dt : float
        Step length in seconds, default :data:`DT` (1/60 s).
    form : {"compiled", "reference"}, optional
        Default :data:`STEP`; the same bits either way.

    Returns
    -------
    World
        The next world: frame + 1, time + dt, and status ``"playing"``, ``"escaped"``
        or ``"caught"``.
    """
    if world.status != "playing":
        return world
    if isinstance(inputs, Inputs):
        inputs = inputs.to_array()
    if _form(form) == "reference":
        return reference.step_reference(world, inputs, dt)
    row = None if inputs is None else np.asarray(inputs, float).reshape(1, -1)
    return compiled.step_batch(WorldBatch.stack([world]), row, dt).world(0)


def rollout(world: World, inputs, dt: float = DT) -> list[World]:
    """Step through a sequence of inputs, stopping early when the episode ends.

    Parameters
    ----------
    world : World
        The starting world (not included in the result).
    inputs : iterable
        Each an :class:`Inputs` or a (4,) array row ``[move_x, move_z, sprint,
        sneak]``, e.g. an (N, 4) array.
    dt : float
        Step length in seconds, default :data:`DT`.

    Returns
    -------
    list of World
        One world per step taken: ``len(inputs)`` worlds, or fewer when a step ends
        the episode (that world is the last one).
    """
    out = []
    for inp in inputs:
        world = step(world, inp, dt)
        out.append(world)
        if world.status != "playing":
            break
    return out


def rollout_batch(batch: WorldBatch, inputs, dt: float = DT) -> list[WorldBatch]:
    """Step through (T, B, 4) inputs; one batch per step, stopping once no world plays."""
    out = []
    for inp in inputs:
        batch = step_batch(batch, inp, dt)
        out.append(batch)
        if not batch.playing.any():
            break
    return out


def new_batch(level, seeds) -> WorldBatch:
    """B fresh worlds of one level, one per seed (:func:`new_world` each).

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
    if STEP == "reference":
        return WorldBatch.stack([reference.new_world_reference(arena, s) for s in seeds])
    return compiled.fresh_lights(WorldBatch.stack([World(**new_world_fields(arena, s))
                                                   for s in seeds]))


def new_world(level, seed: int = 0) -> World:
    """The world at the start of an episode: player at the start, guards at route start.

    Parameters
    ----------
    level : Level or Arena
        A Level is turned into an :class:`Arena` first (occluders, path finder,
        route table); pass an Arena to reuse those across episodes.
    seed : int
        Seeds the world's PCG64 generator (its state is stored in ``rng_state``);
        ``0 <= seed <= MAX_SEED``, else ValueError.

    Returns
    -------
    World
        Frame 0, time 0, status ``"playing"``, walking stance, guards patrolling at
        arc length 0 with zero meters, and the player's point exposures already
        evaluated under the lights at time 0.
    """
    return new_batch(level, [seed]).world(0)


def reset_where(batch: WorldBatch, mask, seeds, made_from: WorldBatch | None = None) -> WorldBatch:
    """``batch`` with the worlds where ``mask`` (B,) holds replaced by fresh worlds of
    ``seeds`` (one per true entry, in order).

    ``made_from``: the batch ``batch`` was just stepped from, by a caller that has
    shown ``batch`` to no one yet (a vector env's autoreset): every array of ``batch``
    that is not one of ``made_from``'s was made by that step, and is written in place
    instead of copied (the copies were most of an autoreset's cost).

    A fresh world of an arena depends on its seed only through ``seed`` and
    ``rng_state`` (:func:`~umbra.game.world.state.new_world_fields`), so the rows are
    written from one fresh world per arena (:func:`start_rows`, built once) and each
    seed's generator state: no :class:`World` is built. Should an arena's fresh worlds
    ever differ by seed in another field, :func:`start_rows` is empty and the worlds are
    built as :func:`new_batch` builds them. Either way the same bits as ``new_batch``.
    """
    mask = np.asarray(mask, bool)
    idx = np.nonzero(mask)[0]
    if not len(idx):
        return batch
    seeds = [check_seed(s) for s in seeds]
    if len(seeds) != len(idx):
        raise ValueError(f"{len(idx)} worlds to reset but {len(seeds)} seeds")
    start = start_rows(batch.arena)
    if not start:
        fresh = new_batch(batch.arena, seeds)
        full = np.zeros(len(batch), np.int64)
        full[idx] = np.arange(len(idx))
        return fresh.take(full).select(mask, batch)
    out, rows = {}, idx.tolist()
    shared = None if made_from is None else {id(v) for v in made_from.__dict__.values()}
    for name, v in batch.__dict__.items():
        if name in ("arena", "rng_state", "seed"):
            continue
        row = start[name]
        if name == "path_pts" and row.shape[1] > v.shape[1]:
            v = pad_paths(v, row.shape[1])
        # A batch's arrays are shared with others: never written in place, unless the
        # caller says which were just made.
        a = v if shared is not None and id(v) not in shared else v.copy()
        fresh = row if name != "path_pts" else 0.0    # a fresh world has no path
        for i in rows:     # a few rows: plain indexing costs less than a fancy index
            a[i] = fresh
        out[name] = a
    out["seed"] = batch.seed.copy()
    out["seed"][idx] = seeds
    states = list(batch.rng_state)
    for i, s in zip(idx, seeds):
        states[i] = np.random.PCG64(s).state   # new_world_fields' generator, as it starts
    return WorldBatch.of(arena=batch.arena, rng_state=tuple(states), **out)


def _start_rows(arena: Arena) -> dict:
    """One fresh world's fields as batch rows (``path_pts`` (G, K, 2) all unused), or
    an empty dict when two seeds' fresh worlds differ in a field besides ``seed`` and
    ``rng_state``, or start with a path (then :func:`reset_where` builds worlds)."""
    two = new_batch(arena, [0, MAX_SEED])
    rows = {}
    for name, v in two.__dict__.items():
        if name in ("arena", "rng_state", "seed"):
            continue
        if not np.array_equal(v[0], v[1]) or (name == "path_len" and v.any()):
            return {}
        rows[name] = v[0]
    return rows


start_rows = per_arena(_start_rows)


def new_mixed_batch(stack, slots, seeds) -> WorldBatch:
    """B fresh worlds on different levels: world b on the level in ``slots[b]`` of
    ``stack`` (a :class:`~umbra.game.world.compiled.stack.LevelStack`), seeded
    ``seeds[b]``. Each world is the one :func:`new_batch` makes of its level and seed,
    bit for bit; the batch steps in one call (:func:`step_batch`, compiled form only)."""
    from umbra.game.world.compiled.stack import Mix

    slots = np.asarray(slots, np.int64).reshape(-1)
    seeds = [check_seed(s) for s in seeds]
    if len(seeds) != len(slots) or not len(seeds):
        raise ValueError(f"need one seed per slot, got {len(seeds)} seeds and {len(slots)} slots")
    mix = Mix(stack, slots)
    worlds = [World(**new_world_fields(mix.at(i), s)) for i, s in enumerate(seeds)]
    ones = [WorldBatch.stack([w]) for w in worlds]
    K = max(o.path_pts.shape[2] for o in ones)
    out = {}
    for name in ones[0].__dict__:
        if name == "arena":
            continue
        vals = [getattr(o, name) for o in ones]
        if name == "rng_state":
            out[name] = tuple(v[0] for v in vals)
        elif name == "path_pts":
            out[name] = np.concatenate([pad_paths(v, K) for v in vals])
        else:
            out[name] = np.concatenate(vals)
    # Every world's lights at time 0 in one call (new_batch's fresh_lights, per world).
    return compiled.fresh_lights(WorldBatch.of(arena=mix, **out))


def reset_mixed(batch: WorldBatch, mask, slots, seeds, made_from: WorldBatch | None = None
                ) -> WorldBatch:
    """A mixed ``batch`` with the worlds where ``mask`` (B,) holds replaced by fresh
    worlds on the levels of ``slots`` seeded ``seeds`` (one each per true entry, in
    order): :func:`reset_where` for a batch of many levels (``made_from`` as there). The
    fresh worlds are made together (:func:`new_mixed_batch`): a level seen once costs no
    :func:`start_rows`."""
    mask = np.asarray(mask, bool)
    idx = np.nonzero(mask)[0]
    if not len(idx):
        return batch
    slots = np.asarray(slots, np.int64).reshape(-1)
    if not len(seeds) == len(slots) == len(idx):
        raise ValueError(f"{len(idx)} worlds to reset but {len(seeds)} seeds, {len(slots)} slots")
    fresh = new_mixed_batch(batch.arena.stack, slots, seeds)
    K = fresh.path_pts.shape[2]
    shared = None if made_from is None else {id(v) for v in made_from.__dict__.values()}
    out = {}
    for name, v in batch.__dict__.items():
        if name in ("arena", "rng_state"):
            continue
        if name == "path_pts" and K > v.shape[2]:
            v = pad_paths(v, K)
        # Written in place only where the caller says the array was just made.
        a = v if shared is not None and id(v) not in shared else v.copy()
        f = getattr(fresh, name)
        if name == "path_pts":
            a[idx] = 0.0
            a[idx, :, :K] = f
        else:
            a[idx] = f
        out[name] = a
    states = list(batch.rng_state)
    for j, i in enumerate(idx.tolist()):
        states[i] = fresh.rng_state[j]
    return WorldBatch.of(arena=batch.arena.with_slots(idx, slots), rng_state=tuple(states),
                         **out)

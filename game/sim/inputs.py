"""Saved input rows: what an episode played, as a (T, 5) ``.npy`` file.

:func:`save_inputs` / :func:`load_inputs` write and check them; :func:`replay_inputs`
steps them again from a fresh world, bit-identically (``umbra sim --save-inputs``,
``umbra play --replay``). No GL here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from umbra.game.sim.episodes import load_arena
from umbra.game.world.player import INPUT_COLUMNS, input_rows
from umbra.game.world.state import World
from umbra.game.world.update import new_world
from umbra.game.world.update import step


# -- input files ----------------------------------------------------------------------
def check_inputs(rows, what: str = "inputs") -> np.ndarray:
    """``rows`` as a (T, 5) float64 array of finite ``[move_x, move_z, sprint, sneak, use]``.

    Rows of 4 (files saved before the use column) get use = 0.

    Raises
    ------
    ValueError
        With a one-line message naming ``what`` when the shape is not (T, 5) or (T, 4), the
        values are not numbers, or any is NaN or infinite.
    """
    try:
        a = np.asarray(rows)
    except Exception as exc:  # ragged lists and the like
        raise ValueError(f"{what}: not an array ({type(exc).__name__})") from None
    if a.dtype == object or not (np.issubdtype(a.dtype, np.number) or a.dtype == bool):
        raise ValueError(f"{what}: expected numbers, got dtype {a.dtype}")
    if a.ndim != 2 or a.shape[1] not in (INPUT_COLUMNS - 1, INPUT_COLUMNS):
        raise ValueError(f"{what}: expected shape (T, 5) rows [move_x, move_z, sprint, sneak, "
                         f"use] (or (T, 4), without use), "
                         f"got {a.shape}")
    if np.iscomplexobj(a):
        raise ValueError(f"{what}: expected real numbers, got dtype {a.dtype}")
    a = a.astype(float)
    bad = ~np.isfinite(a)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise ValueError(f"{what}: row {r} column {c} is {a[r, c]} (values must be finite)")
    return input_rows(a)


def save_inputs(path, rows) -> Path:
    """Write input rows as a ``.npy`` file (checked with :func:`check_inputs`); returns the path."""
    p = Path(path)
    np.save(p, check_inputs(rows), allow_pickle=False)
    return p


def load_inputs(path) -> np.ndarray:
    """Read and check a ``.npy`` file of input rows.

    Raises
    ------
    ValueError
        One line: the file is missing or unreadable, is not a ``.npy`` array (pickled
        objects are refused), or fails :func:`check_inputs`.
    """
    p = Path(path)
    try:
        a = np.load(p, allow_pickle=False)
    except FileNotFoundError:
        raise ValueError(f"{p}: no such file") from None
    except IsADirectoryError:
        raise ValueError(f"{p}: is a folder, not a .npy file") from None
    except OSError as exc:
        raise ValueError(f"{p}: cannot read: {exc.strerror or exc}") from None
    except (ValueError, EOFError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(f"{p}: not a .npy array of input rows ({msg})") from None
    if not isinstance(a, np.ndarray):   # an .npz archive
        raise ValueError(f"{p}: not a .npy array of input rows (an .npz archive)")
    return check_inputs(a, str(p))


def replay_inputs(level, rows, seed: int = 0) -> World:
    """Step ``rows`` from ``new_world(level, seed)``, one per 60 Hz step, stopping when the
    episode ends; returns the last world (the window's ``--replay`` does the same steps)."""
    world = new_world(load_arena(level), seed=seed)
    for r in check_inputs(rows):
        if world.status != "playing":
            break
        world = step(world, r)
    return world

"""Generated levels for ``Umbra-Procgen-v0``, built once per (difficulty, seed) and cached.

:func:`generated_arena` returns the :class:`~umbra.game.world.arena.Arena` of a generated
level. Plain draws (``fair=False``: the level loads, its fairness is not played) take
a few milliseconds, built from the draw directly
(:func:`umbra.game.level.generate.generated_level`: no text, no parse, no geometric
checks, which every draw passes), and are kept in memory; fair levels (``fair=True``: the first draw that
passes :func:`umbra.game.sim.generated.generate_fair`) take seconds to minutes, so their
text is also written to a disk cache (``$UMBRA_CACHE_DIR`` or ``~/.cache/umbra``,
``generated/v<GENERATOR_VERSION>/``) and read back by later processes.
"""

from __future__ import annotations

import os
from collections import OrderedDict
from pathlib import Path

from umbra.game.level.generate import GENERATOR_VERSION, draw_level, generated_level, spec
from umbra.game.level.loader import load_level_text
from umbra.game.world.arena import Arena
from umbra.paths import cache_dir as umbra_cache

MEMORY_LEVELS = 128
"""Arenas kept in memory (least recently used dropped first); each holds its level's
path trees too (easy levels: ~12 KB per tree)."""

_CACHE: "OrderedDict[tuple, Arena]" = OrderedDict()


def cache_dir() -> Path:
    """Where fair generated levels are kept between processes."""
    return umbra_cache() / "generated" / f"v{GENERATOR_VERSION}"


def level_text(difficulty: str, seed: int, fair: bool = False) -> str:
    """The TOML text of generated level ``seed`` of ``difficulty`` (defaults of
    :func:`umbra.game.level.generate.spec`); with ``fair`` the first fair draw (disk-cached).

    Raises
    ------
    RuntimeError
        ``fair`` and no fair draw within the generator's bound.
    """
    s = spec(int(seed), difficulty=difficulty)
    if not fair:
        return draw_level(s, 0)
    path = cache_dir() / f"{difficulty}-{int(seed)}.toml"
    if path.is_file():
        return path.read_text(encoding="utf-8")
    from umbra.game.sim.generated import generate_fair

    got = generate_fair(s, tries=30, seeds=5)
    if not got.ok:
        raise RuntimeError(f"generated level {difficulty} {seed}: no fair draw in {got.tried}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(got.text, encoding="utf-8")
        tmp.replace(path)   # atomic: parallel workers never read half a file
    except OSError:
        pass                # an unwritable cache only costs the next process the search
    return got.text


def generated_arena(difficulty: str, seed: int, fair: bool = False) -> Arena:
    """The arena of :func:`level_text`'s level, built once per process (LRU of
    :data:`MEMORY_LEVELS`)."""
    key = (difficulty, int(seed), bool(fair))
    arena = _CACHE.get(key)
    if arena is not None:
        _CACHE.move_to_end(key)
        return arena
    path = Path(f"generated/{difficulty}-{int(seed)}.toml")
    if fair:
        level = load_level_text(level_text(difficulty, seed, fair), path)
    else:   # the text's level, without writing or parsing it, nor the loader's
        # geometric checks, a third of a new level's cost: every draw passes them
        # (tests/test_level_generate_direct.py loads the text of 60 draws with every check)
        level = generated_level(spec(int(seed), difficulty=difficulty), 0, path, check=False)
    # No patrol trees on disk for generated levels: an unbounded pool would fill the
    # disk with one file per level (paths are still cached in memory per level). The
    # path finder itself is built at a world's first path request.
    arena = _CACHE[key] = Arena.from_level(level, patrol_trees=False)
    if len(_CACHE) > MEMORY_LEVELS:
        _CACHE.popitem(last=False)
    return arena

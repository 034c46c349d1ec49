"""A generated level built directly (no text, no parse) is the level its text loads to."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from umbra.engine.cone import Spotlight
from umbra.game.level import load_level_text
from umbra.game.level.generate import draw_level, generated_level, spec
from umbra.game.level.model import read_only
from umbra.game.level.tuning import Tuning


def differences(a, b, where: str = "level") -> list:
    """Every place where two level values differ: type, dtype, shape, writeability or
    value (floats to the bit); dataclasses field by field, sequences item by item."""
    if type(a) is not type(b):
        return [f"{where}: {type(a).__name__} != {type(b).__name__}"]
    if isinstance(a, np.ndarray):
        if a.dtype != b.dtype or a.shape != b.shape or a.flags.writeable != b.flags.writeable:
            return [f"{where}: {a.dtype}{a.shape} w={a.flags.writeable} != "
                    f"{b.dtype}{b.shape} w={b.flags.writeable}"]
        return [] if np.array_equal(a, b) and a.tobytes() == b.tobytes() else [f"{where}: {a} != {b}"]
    if dataclasses.is_dataclass(a):
        out = []
        for f in dataclasses.fields(a):
            out += differences(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
        return out
    if isinstance(a, (tuple, list)):
        if len(a) != len(b):
            return [f"{where}: {len(a)} items != {len(b)}"]
        return [d for k, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, f"{where}[{k}]")]
    return [] if a == b else [f"{where}: {a!r} != {b!r}"]


@pytest.mark.parametrize("difficulty", ["easy", "normal", "hard"])
def test_the_direct_level_equals_the_loaded_text_field_by_field(difficulty):
    for seed in range(20):
        s = spec(seed, difficulty=difficulty)
        path = Path(f"generated/{difficulty}-{seed}.toml")
        loaded = load_level_text(draw_level(s, 0), path)
        direct = generated_level(s, 0, path)
        assert differences(direct, loaded) == [], (difficulty, seed)


def test_the_direct_level_equals_the_loaded_text_for_other_sizes_and_draws():
    for s, sub in ((spec(3, size=(60, 40), guards=9, lamps=12, difficulty="hard"), 0),
                   (spec(7, lamps=0, guards=0, difficulty="easy"), 2),
                   (spec(11, size=(8.03, 31.9), difficulty="normal"), 1)):
        path = Path("x/y.toml")
        assert differences(generated_level(s, sub, path), load_level_text(draw_level(s, sub), path)) == []


def test_differences_sees_a_changed_float_a_dtype_and_a_lamp():
    s = spec(1, difficulty="easy")
    lv = generated_level(s)
    moved = dataclasses.replace(lv, player_start=read_only(np.nextafter(lv.player_start, 99.0)))
    assert differences(moved, lv) == [f"level.player_start: {moved.player_start} != {lv.player_start}"]
    ints = read_only(lv.world_min, np.int64)
    assert len(differences(dataclasses.replace(lv, world_min=ints), lv)) == 1
    lamp = lv.lamps[0]
    other = dataclasses.replace(lamp, light=Spotlight(
        position=lamp.light.position, direction=lamp.light.direction,
        outer_angle=lamp.light.outer_angle, inner_angle=lamp.light.inner_angle,
        range=lamp.light.range, intensity=lamp.light.intensity + 1e-12,
        color=lamp.light.color))
    diff = differences(dataclasses.replace(lv, lamps=(other,) + lv.lamps[1:]), lv)
    assert len(diff) == 1 and diff[0].startswith("level.lamps[0].light.intensity")
    assert differences(dataclasses.replace(lv, tuning=Tuning()), lv) != []


def test_the_direct_level_default_path_names_the_difficulty_and_seed():
    assert generated_level(spec(4, difficulty="hard")).path == Path("generated/hard-4.toml")


def test_the_direct_level_runs_the_loaders_geometric_checks():
    from umbra.game.level.checker import LevelError
    from umbra.game.level.generate import draw

    plan = draw(spec(2, difficulty="normal"))
    name, lo, hi = plan.boxes[4]                        # the first inner wall
    plan.start = np.array([(lo[0] + hi[0]) / 2, (lo[2] + hi[2]) / 2])   # inside a wall
    with pytest.raises(LevelError) as err:
        plan.level("generated/normal-2.toml")
    lines = str(err.value).splitlines()
    assert any(line.startswith("generated/normal-2.toml: player.start: point ")
               and f"is inside box '{name}'" in line for line in lines)
    assert plan.level("x.toml", check=False).player_start[0] == plan.start[0]

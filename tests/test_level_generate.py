"""Generated levels: ``umbra level generate`` and :mod:`umbra.game.level.generate` (few seeds)."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.cli import main
from umbra.game.level import load_level, load_level_text
from umbra.game.level.generate import GenerateError, Layout, draw_level, spec


def test_same_arguments_draw_the_same_bytes_and_others_differ():
    s = spec(5, difficulty="normal")
    assert draw_level(s, 0) == draw_level(spec(5, difficulty="normal"), 0)
    assert draw_level(s, 0) != draw_level(s, 1)
    assert draw_level(s, 0) != draw_level(spec(6, difficulty="normal"), 0)


@pytest.mark.parametrize("difficulty", ["easy", "normal", "hard"])
def test_drawn_levels_load_with_the_counts_asked_for(tmp_path, difficulty):
    for seed in range(3):
        s = spec(seed, difficulty=difficulty, lamps=3)
        lv = load_level_text(draw_level(s, 0), tmp_path / "x.toml")
        assert len(lv.guards) == s.guards and len(lv.lamps) == 3
        assert tuple(lv.world_max - lv.world_min) == s.size
        assert sum(b.name.startswith("wall") for b in lv.boxes) > 4   # inner walls, not only the rim
    big = spec(1, size=(60, 40), guards=12, difficulty="hard")
    lv = load_level_text(draw_level(big, 0), tmp_path / "big.toml")
    assert len(lv.guards) == 12


def test_layout_has_a_corridor_only_in_deep_worlds():
    assert Layout.of((24.0, 16.0)).corridor >= 0
    assert Layout.of((16.0, 12.0)).corridor == -1
    assert Layout.of((16.0, 12.0)).capacity == 3      # 2 x 2 rooms less the start room


@pytest.mark.parametrize("args, message", [
    (["--size", "8", "8", "--guards", "3"], "--guards 3: a 8 x 8 m level has room for at most 0 guards"),
    (["--guards", "-1"], "--guards must be >= 0, got -1"),
    (["--lamps", "-2"], "--lamps must be >= 0, got -2"),
    (["--difficulty", "brutal"], "--difficulty: unknown difficulty 'brutal'"),
    (["--switches", "2"], "--switches 2: not supported until switchable lamps land"),
    (["--size", "4", "30"], "--size 4 30: each side must be in 8..200 m"),
])
def test_bad_generator_arguments_are_one_line_errors(tmp_path, capsys, args, message):
    assert main(["level", "generate", *args, "--out", str(tmp_path / "x.toml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    with pytest.raises(GenerateError):
        spec(0, **{"guards": -1})


def test_unwritable_output_folders_are_one_line_errors(tmp_path, capsys):
    f = tmp_path / "file.txt"
    f.write_text("x")
    assert main(["level", "generate", "--out", str(f / "x.toml")]) == 2
    assert "folder does not exist" in capsys.readouterr().err
    assert main(["level", "generate", "--count", "2", "--out-dir", str(f / "d")]) == 2
    assert "--out-dir" in capsys.readouterr().err
    assert main(["level", "generate", "--out", str(tmp_path / "x.png")]) == 2
    assert "--out must end in .toml" in capsys.readouterr().err


def test_generate_writes_the_first_fair_draw(tmp_path, capsys):
    out = tmp_path / "easy.toml"
    assert main(["level", "generate", "--seed", "0", "--difficulty", "easy", "--check-seeds", "1",
                 "--out", str(out)]) == 0
    line = capsys.readouterr().out
    assert "fair on draw 0 (1 draw tried)" in line and "rush caught 1/1" in line
    assert out.read_bytes() == draw_level(spec(0, difficulty="easy"), 0).encode()
    lv = load_level(out)
    assert np.all(lv.exit_max > lv.exit_min) and len(lv.guards) == 1


def test_no_fair_level_within_the_bound_exits_1(tmp_path, capsys):
    # Without guards nothing catches the rush: every draw is unfair.
    assert main(["level", "generate", "--guards", "0", "--tries", "2", "--count", "2",
                 "--out-dir", str(tmp_path / "d"), "--difficulty", "easy"]) == 1
    err = capsys.readouterr().err
    assert err.count("no fair level in 2 draws") == 2 and "0 of 2 levels written" in err
    assert list((tmp_path / "d").iterdir()) == []

"""The batched runner behind run_many and umbra sim: chunks, summary statistics, heatmap."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.game.sim import run_episode, run_many, summarize
from umbra.game.sim.batched import Coverage, LightField, run_batch
from umbra.game.sim.episodes import load_arena, wilson_interval
from umbra.cli import main
from umbra.paths import level_dir

TUTORIAL = level_dir() / "tutorial.toml"
WAREHOUSE = level_dir() / "warehouse.toml"


def test_wilson_interval_known_values():
    # 8 of 10: the textbook Wilson 95 % interval is 0.490 .. 0.943.
    lo, hi = wilson_interval(8, 10)
    assert lo == pytest.approx(0.4902, abs=1e-3) and hi == pytest.approx(0.9433, abs=1e-3)
    assert wilson_interval(0, 20)[0] == 0.0 and 0.15 < wilson_interval(0, 20)[1] < 0.17
    assert wilson_interval(5, 5)[1] == 1.0


def test_chunking_never_changes_results():
    seeds = [3, 1, 4, 1, 5]
    ref = [run_episode(WAREHOUSE, "random", s, 2.0) for s in seeds]
    for bs in (1, 2, 5):
        assert run_many(WAREHOUSE, "random", seeds, max_seconds=2.0, batch_size=bs) == ref


def test_summary_counts_catches_per_guard_and_medians():
    rs = run_many(WAREHOUSE, "capture", [0, 1, 2], max_seconds=20.0)
    s = summarize(rs)
    assert s["caught"] == 3 and sum(s["catches_per_guard"].values()) >= 3
    names = {g.name for g in load_arena(WAREHOUSE).level.guards}
    assert set(s["catches_per_guard"]) <= names
    assert s["median_time"] == pytest.approx(float(np.median([r.time for r in rs])))
    assert s["win_rate"] == 0.0 and s["win_rate_ci95"][0] == 0.0


def test_coverage_and_light_field():
    A = load_arena(WAREHOUSE)
    cov, light = Coverage(A.level), LightField(A, cell=1.0, every=10)
    rs = run_batch(A, "random", [0, 1], max_seconds=1.0, coverage=cov, light=light)
    assert cov.counts.sum() == sum(r.steps for r in rs)
    assert light.samples == 6
    field = light.mean
    assert field.shape == (16, 24) and field.min() >= A.level.ambient - 1e-12
    assert field.max() > A.tuning.see_threshold     # the lamps light part of the floor


def test_cli_heatmap_writes_a_png(tmp_path, capsys):
    import matplotlib.image as mpimg

    out = tmp_path / "heat.png"
    assert main(["sim", "warehouse", "--policy", "capture", "--episodes", "3", "--seconds", "20",
                 "--heatmap", str(out)]) == 0
    text = capsys.readouterr().out
    assert f"heatmap: {out}" in text and "catches per guard:" in text
    img = mpimg.imread(out)
    assert img.ndim == 3 and img.shape[0] > 300 and img.shape[1] > 600
    rgb = img[..., :3]
    red = (rgb[..., 0] > 0.9) & (rgb[..., 1] < 0.25) & (rgb[..., 2] < 0.25)
    assert red.sum() > 20                              # the capture crosses are drawn
    assert rgb.std() > 0.1                             # not a blank canvas


@pytest.mark.parametrize("argv, message", [
    (["--heatmap", "x.jpg"], "--heatmap must end in .png"),
    (["--heatmap", "/no/such/dir/h.png"], "does not exist"),
    (["--heatmap", "h.png", "--workers", "2"], "--workers 1"),
])
def test_cli_heatmap_bad_arguments_are_one_line(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["sim", "tutorial", "--episodes", "2", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_cli_progress_bar_on_stderr(capsys, monkeypatch):
    import umbra.commands.sim as sim_cmd

    monkeypatch.setattr(sim_cmd, "PROGRESS_DELAY", 0.0)
    assert main(["sim", "tutorial", "--policy", "random", "--episodes", "4", "--seconds", "1"]) == 0
    captured = capsys.readouterr()
    assert "4/4" in captured.err and "4/4" not in captured.out


def test_cli_heatmap_without_matplotlib_says_what_to_install(capsys, tmp_path, monkeypatch):
    # matplotlib is an extra (umbra[plot]); without it --heatmap is one line naming the
    # extra, before anything runs.
    import sys

    monkeypatch.chdir(tmp_path)
    monkeypatch.setitem(sys.modules, "matplotlib", None)    # makes `import matplotlib` fail
    assert main(["sim", "tutorial", "--episodes", "2", "--heatmap", "h.png"]) == 2
    err = capsys.readouterr().err
    assert "--heatmap needs matplotlib: pip install 'umbra[plot]'" in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "h.png").exists()

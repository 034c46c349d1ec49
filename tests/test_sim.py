"""Headless episodes (umbra.game.sim) and the ``umbra sim`` command."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from umbra.game.agents import POLICIES
from umbra.game.sim import OUTCOMES, EpisodeResult, load_arena, run_episode, run_many
from umbra.cli import main
from umbra.paths import level_dir

ROOT = Path(__file__).resolve().parent.parent
TUTORIAL = level_dir() / "tutorial.toml"
WAREHOUSE = level_dir() / "warehouse.toml"


@pytest.mark.parametrize("policy", POLICIES)
def test_episode_is_reproducible(policy):
    a = run_episode(TUTORIAL, policy, seed=3, max_seconds=4)
    b = run_episode(TUTORIAL, policy, seed=3, max_seconds=4)
    assert isinstance(a, EpisodeResult) and a == b
    assert a.status in OUTCOMES and a.policy == policy and a.seed == 3
    assert a.steps <= 240 and a.time == pytest.approx(a.steps / 60)
    assert a.max_exposure >= load_arena(TUTORIAL).level.ambient
    assert len(a.player_pos) == 2 and len(a.guard_pos) == load_arena(TUTORIAL).n_guards


def test_idle_times_out_at_the_start():
    r = run_episode(WAREHOUSE, "idle", seed=0, max_seconds=2)
    assert r.status == "timeout" and r.steps == 120 and r.time == pytest.approx(2.0)
    assert np.allclose(r.player_pos, load_arena(WAREHOUSE).level.player_start)


def test_an_episode_lasts_umbra_sims_default_120_seconds_unless_told():
    """run_episode's default episode is 120 game seconds (7200 steps), the default of
    ``umbra sim --seconds``: an idle player in the warehouse, never found, times out
    there. (An operator mutation run found the default untested: 120.0 could become
    240.0.)"""
    from umbra.commands.sim import DEFAULT_SECONDS

    r = run_episode(WAREHOUSE, "idle", seed=0)
    assert DEFAULT_SECONDS == 120.0
    assert r.status == "timeout" and r.steps == 7200 and r.time == pytest.approx(120.0)


def test_a_guard_seeing_the_player_from_the_first_step_is_one_sighting(tmp_path):
    """A sighting is a guard starting to see the player; one that sees the player from
    the episode's first step on counts once, and every step it sees counts as seen.
    (Found by a semantic mutation run: no guard counted as seeing before the start.)"""
    from test_game_support import guard_toml, toml_level

    level = toml_level(tmp_path, guard_toml([(5.0, 5.0), (5.001, 5.0)], speed=0.0001),
                       start=(8.0, 5.0))      # 3 m in front of the guard, in its beam
    r = run_episode(level.path, "idle", seed=0, max_seconds=5)
    assert r.status == "caught" and r.caught_by == ("g",)
    assert r.times_seen == 1 and r.seen_steps == r.steps == 32


def test_random_walk_depends_on_the_seed():
    runs = {run_episode(WAREHOUSE, "random", seed=s, max_seconds=3).player_pos for s in range(3)}
    assert len(runs) == 3


def test_planner_episode_escapes_and_matches_its_plan():
    from umbra.game.agents import plan_escape

    r = run_episode(TUTORIAL, "planner", seed=0, max_seconds=60)
    plan = plan_escape(load_arena(TUTORIAL), seed=0)
    assert r.status == "escaped" and r.steps == plan.steps
    assert np.array_equal(r.player_pos, plan.world.player_pos)


def test_run_many_is_identical_for_any_worker_count():
    seeds = [5, 0, 2, 7]
    seen = []
    one = run_many(WAREHOUSE, "random", seeds, workers=1, max_seconds=3)
    two = run_many(WAREHOUSE, "random", seeds, workers=2, max_seconds=3,
                   progress=lambda done, total, r: seen.append((done, total, r.seed)))
    assert one == two
    assert [r.seed for r in two] == seeds
    assert sorted(s for _, _, s in seen) == sorted(seeds)
    assert [d for d, _, _ in seen] == [1, 2, 3, 4] and {t for _, t, _ in seen} == {4}
    assert one[1] == run_episode(WAREHOUSE, "random", 0, 3)


def test_run_many_rejects_bad_arguments():
    from umbra.game.level import LevelError

    with pytest.raises(ValueError, match="policy"):
        run_many(TUTORIAL, "dance", [0])
    with pytest.raises(ValueError, match="workers"):
        run_many(TUTORIAL, "idle", [0], workers=0)
    with pytest.raises(LevelError):
        run_many(ROOT / "tests" / "levels" / "bad" / "exit_blocked.toml", "idle", [0], workers=2)


# -- the command ----------------------------------------------------------------------
def test_cli_prints_a_table_and_a_summary(capsys, tmp_path):
    out_json = tmp_path / "runs.json"
    rc = main(["sim", "tutorial", "--policy", "random", "--episodes", "3", "--seed", "1",
               "--seconds", "2", "--json", str(out_json)])
    out, err = capsys.readouterr()
    assert rc == 0
    lines = out.strip().splitlines()
    assert lines[0].startswith("Tutorial (tutorial.toml), policy random, 3 episodes")
    assert lines[1].split() == ["seed", "outcome", "time", "(s)", "steps", "max", "light", "seen"]
    rows = [l.split() for l in lines[2:5]]
    assert [r[0] for r in rows] == ["1", "2", "3"]
    assert all(r[1] in OUTCOMES for r in rows)
    assert lines[5].startswith("won ") and "/3 " in lines[5] and "mean time" in lines[5]
    assert lines[6].startswith("win rate ") and "95 % Wilson interval" in lines[6]
    assert lines[7].startswith("catches per guard: ")
    assert "Traceback" not in err
    doc = json.loads(out_json.read_text())
    assert [e["seed"] for e in doc["episodes"]] == [1, 2, 3]
    assert doc["summary"]["episodes"] == 3
    ref = run_episode(TUTORIAL, "random", 2, 2)
    assert doc["episodes"][1] == json.loads(json.dumps(ref.to_dict()))


def test_cli_same_table_with_two_workers(capsys):
    args = ["sim", "warehouse", "--policy", "random", "--episodes", "2", "--seconds", "2"]
    assert main(args) == 0
    one = capsys.readouterr().out
    assert main(args + ["--workers", "2"]) == 0
    assert capsys.readouterr().out == one


def test_cli_policy_names_match_game_sim():
    from umbra.commands.sim import POLICY_NAMES

    assert POLICY_NAMES == POLICIES


def test_cli_planner_wins_the_tutorial(capsys):
    assert main(["sim", "tutorial"]) == 0
    out = capsys.readouterr().out
    assert "policy planner" in out and " escaped " in out
    assert "won 1/1 " in out


@pytest.mark.parametrize("argv, message", [
    (["sim", "no-such-level"], "no-such-level: no such level file"),
    (["sim", "tests/levels/bad/exit_blocked.toml"], "exit_blocked.toml: exit:"),
    (["sim", "tutorial", "--policy", "dance"], "--policy must be one of planner, idle, random, rush"),
    (["sim", "tutorial", "--episodes", "0"], "--episodes must be >= 1"),
    (["sim", "tutorial", "--workers", "0"], "--workers must be >= 1"),
    (["sim", "tutorial", "--seconds", "-1"], "--seconds must be a positive number"),
    (["sim", "tutorial", "--json", "no/such/dir/x.json"], "does not exist"),
    (["sim", "tutorial", "--seed=-1"], "--seed must be >= 0, got -1"),
    (["sim", "tutorial", "--seed", str(2**63)], "must be <= 9223372036854775807"),
    (["sim", "tutorial", "--seed", str(2**63 - 1), "--episodes", "2"], "must be <= 9223372036854775807"),
    (["sim", "tutorial", "--policy", "random", "--episodes", "3", "--json", "tests"], "--json tests: is a folder"),
    (["sim", "tutorial", "--json", "/proc/x.json"], "--json /proc/x.json: cannot write"),
    (["sim", "tests/levels/bad/tuning_speed_huge.toml", "--policy", "rush"],
     "tuning.walk_speed: must be <= 20, got 99999"),
    (["sim", "tests/levels/bad/tuning_radius_tiny.toml", "--policy", "rush"],
     "tuning.player_radius: must be >= 0.05, got 0.0001"),
])
def test_cli_bad_input_is_one_line(argv, message, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert len(err.strip().splitlines()) == 1 and err.startswith("umbra sim: ")
    assert message in err


@pytest.mark.parametrize("seed, message", [(-1, "seed must be >= 0, got -1"),
                                           (2**63, "seed must be <= 9223372036854775807"),
                                           (1.5, "seed must be an integer")])
def test_negative_or_huge_seed_is_a_value_error(seed, message):
    from umbra.game.world import new_world

    with pytest.raises(ValueError, match=message):
        run_episode(TUTORIAL, "random", seed=seed, max_seconds=1)
    with pytest.raises(ValueError, match=message):
        new_world(load_arena(TUTORIAL), seed=seed)


def test_largest_seed_is_accepted():
    r = run_episode(TUTORIAL, "random", seed=2**63 - 1, max_seconds=0.5)
    assert r.seed == 2**63 - 1 and r.status in OUTCOMES


def test_cli_json_existing_file_is_kept_until_written(tmp_path, capsys):
    out = tmp_path / "runs.json"
    out.write_text("old")
    assert main(["sim", "tutorial", "--policy", "idle", "--seconds", "0.5", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["summary"]["episodes"] == 1
    fresh = tmp_path / "fresh.json"
    assert main(["sim", "no-such-level", "--json", str(fresh)]) == 2   # fails after the check
    assert not fresh.exists()   # the write check leaves nothing behind


def test_cli_negative_seed_subprocess_has_no_traceback():
    r = subprocess.run([sys.executable, "-m", "umbra.cli", "sim", "tutorial", "--seed=-1"],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip() == "umbra sim: --seed must be >= 0, got -1"


def test_headless_episode_imports_no_gl():
    code = (
        "import sys\n"
        "from umbra.game.sim import run_episode\n"
        "from umbra.cli import main\n"
        "r = run_episode('levels/tutorial.toml', 'rush', 0, 3)\n"
        "p = run_episode('levels/tutorial.toml', 'planner', 0, 3)\n"
        "assert main(['sim', 'tutorial', '--policy', 'random', '--seconds', '1']) == 0\n"
        "bad = [m for m in ('moderngl', 'pygame', 'umbra.engine.gl', 'glcontext') if m in sys.modules]\n"
        "print('GL:', bad, r.steps, p.steps)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "GL: [] 180 180" in res.stdout


# -- recorded inputs (--save-inputs) --------------------------------------------------
@pytest.mark.parametrize("policy", ["rush", "random", "capture"])
def test_recorded_inputs_replay_to_the_same_end(policy):
    from umbra.game.sim import replay_inputs

    r = run_episode(TUTORIAL, policy, seed=1, max_seconds=8, record_inputs=True)
    assert r.inputs.shape == (r.steps, 5) and r == run_episode(TUTORIAL, policy, seed=1, max_seconds=8)
    assert "inputs" not in r.to_dict()
    w = replay_inputs(TUTORIAL, r.inputs, seed=1)
    assert w.frame == r.steps and (w.status if w.status != "playing" else "timeout") == r.status
    assert tuple(float(v) for v in w.player_pos) == r.player_pos


def test_cli_save_inputs_writes_what_the_episode_played(tmp_path, capsys):
    from umbra.game.agents import plan_escape
    from umbra.game.sim import load_inputs

    out = tmp_path / "win.npy"
    assert main(["sim", "tutorial", "--save-inputs", str(out)]) == 0
    assert "replay with `umbra play tutorial --replay" in capsys.readouterr().out
    assert np.array_equal(load_inputs(out), plan_escape(load_arena(TUTORIAL), seed=0).inputs)
    pattern = str(tmp_path / "r-{seed}.npy")
    assert main(["sim", "tutorial", "--policy", "rush", "--episodes", "2", "--seed", "4",
                 "--seconds", "2", "--workers", "2", "--save-inputs", pattern]) == 0
    for s in (4, 5):
        rows = load_inputs(tmp_path / f"r-{s}.npy")
        assert np.array_equal(rows, run_episode(TUTORIAL, "rush", s, 2, record_inputs=True).inputs)


@pytest.mark.parametrize("argv, message", [
    (["--episodes", "2", "--save-inputs", "x.npy"], "must contain {seed}"),
    (["--save-inputs", "no/such/dir/x.npy"], "does not exist"),
])
def test_cli_save_inputs_bad_paths(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["sim", "tutorial", "--seconds", "1", *argv]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and message in err


def test_check_inputs_rejects_bad_rows():
    from umbra.game.sim import check_inputs

    assert check_inputs([[0, 1, 0, 1]]).dtype == np.float64
    assert check_inputs([[0, 1, 0, 1]]).tolist() == [[0, 1, 0, 1, 0]]   # no use column: 0
    for bad, words in [(np.zeros((3, 6)), "shape"), (np.zeros((3, 3)), "shape"),
                       (np.zeros(4), "shape"),
                       (np.array([[0, np.inf, 0, 0]]), "finite"), (np.array([["a"] * 4]), "numbers")]:
        with pytest.raises(ValueError, match=words):
            check_inputs(bad)


def test_game_sim_works_without_ray():
    # Ray is an optional extra: umbra.game.sim must not import it, the process backend must
    # work when it is missing, and backend='ray' must say how to install it.
    code = (
        "import sys\n"
        "sys.modules['ray'] = None   # as if not installed: import ray raises ImportError\n"
        "from umbra.game.sim import run_many\n"
        "from umbra.cli import main\n"
        "rs = run_many('levels/tutorial.toml', 'rush', [0, 1], workers=1, max_seconds=2, backend='process')\n"
        "try:\n"
        "    run_many('levels/tutorial.toml', 'rush', [0], backend='ray')\n"
        "except ImportError as exc:\n"
        "    print('ERR:', exc)\n"
        "rc = main(['sim', 'tutorial', '--policy', 'rush', '--seconds', '1', '--backend', 'ray'])\n"
        "print('RC:', rc, [r.steps for r in rs])\n"
    )
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "ERR: backend='ray' needs Ray, which is not installed: pip install 'umbra[ray]'" in res.stdout
    assert "RC: 2 [120, 120]" in res.stdout
    assert res.stderr.strip().splitlines()[-1] == (
        "umbra sim: --backend ray needs Ray, which is not installed: pip install 'umbra[ray]'")


@pytest.mark.parametrize("argv, message", [
    (["--backend", "dask"], "--backend must be one of process, ray, got 'dask'"),
    (["--ray-address", "auto"], "--ray-address needs --backend ray"),
    (["--backend", "ray", "--ray-address", " "], "--ray-address must not be empty"),
])
def test_cli_bad_backend_is_one_line(argv, message, capsys):
    assert main(["sim", "tutorial", "--seconds", "1", *argv]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1 and message in err

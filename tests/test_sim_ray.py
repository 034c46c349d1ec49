"""``run_many(..., backend="ray")`` and ``umbra sim --backend ray`` (needs the ``ray`` extra).

One local Ray (2 CPUs) for the whole module: run_many and the CLI join it instead of
starting their own, so the file pays Ray's start-up once.
"""

from __future__ import annotations

import pytest

import ray  # noqa: E402  (in the test extra: imported, never skipped)

from umbra.game.sim import run_episode, run_many  # noqa: E402
from umbra.cli import main  # noqa: E402
from umbra.paths import level_dir  # noqa: E402

TUTORIAL = level_dir() / "tutorial.toml"
SEEDS = [0, 1, 2]


@pytest.fixture(scope="module")
def local_ray():
    if ray.is_initialized():
        pytest.skip("a Ray started elsewhere in this process")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


@pytest.mark.parametrize("policy, seconds", [("rush", 30), ("random", 4)])
def test_ray_backend_matches_the_process_backend(local_ray, policy, seconds):
    seen = []
    ref = run_many(TUTORIAL, policy, SEEDS, workers=1, max_seconds=seconds)
    got = run_many(TUTORIAL, policy, SEEDS, workers=2, max_seconds=seconds, backend="ray",
                   progress=lambda done, total, r: seen.append((done, total, r.seed)))
    assert [r.to_dict() for r in got] == [r.to_dict() for r in ref]
    assert got == ref and [r.seed for r in got] == SEEDS
    assert [d for d, _, _ in seen] == [1, 2, 3] and sorted(s for _, _, s in seen) == SEEDS
    assert ray.is_initialized()   # joined the fixture's Ray, so left it running


def test_ray_backend_records_inputs(local_ray):
    import numpy as np

    got = run_many(TUTORIAL, "rush", [4], max_seconds=30, backend="ray", record_inputs=True)
    want = run_episode(TUTORIAL, "rush", 4, 30, record_inputs=True)
    assert np.array_equal(got[0].inputs, want.inputs) and got[0].inputs.flags.writeable


def test_cli_ray_table_matches_the_process_table(local_ray, capsys, monkeypatch):
    import umbra.commands.sim as sim_cmd

    monkeypatch.setattr(sim_cmd, "PROGRESS_DELAY", 0.0)   # show the bar at once
    args = ["sim", "tutorial", "--policy", "rush", "--episodes", "2"]
    assert main(args) == 0
    process = capsys.readouterr().out
    assert main(args + ["--backend", "ray"]) == 0
    out, err = capsys.readouterr()
    assert out == process and "2/2" in err


def test_one_ray_task_runs_a_batch_of_episodes(local_ray):
    # Five seeds on two workers: two tasks (chunks of 2 and 3), same results as local.
    from umbra.game.sim.runner import _chunks

    seeds = [0, 1, 2, 3, 4]
    assert _chunks(seeds, 256, 2) == [[0, 1], [2, 3, 4]]
    ref = run_many(TUTORIAL, "random", seeds, max_seconds=2)
    assert run_many(TUTORIAL, "random", seeds, workers=2, max_seconds=2, backend="ray") == ref


def test_tasks_carry_the_level_content_not_its_path(tmp_path):
    # A level with a mesh, copied, packed, then deleted: the task still plays it.
    import shutil

    from umbra.game.sim.batched import run_batch
    from umbra.game.sim.runner import _remote_job, level_package

    src = level_dir()
    dst = tmp_path / "copy"
    shutil.copytree(src, dst)
    pkg = level_package(dst / "courtyard.toml")
    assert pkg["files"] and all(isinstance(v, bytes) for v in pkg["files"].values())
    shutil.rmtree(dst)
    got = _remote_job(pkg, "random", [0, 1], 1.0)
    assert got == run_batch(src / "courtyard.toml", "random", [0, 1], 1.0)


def test_run_many_ray_rejects_bad_arguments():
    with pytest.raises(ValueError, match="backend"):
        run_many(TUTORIAL, "rush", [0], backend="dask")
    with pytest.raises(ValueError, match="ray_address"):
        run_many(TUTORIAL, "rush", [0], ray_address="auto")

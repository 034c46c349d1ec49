"""``run_many(..., backend="ray")`` and ``umbra sim --backend ray`` (needs the ``ray`` extra).

One local Ray (2 CPUs) for the whole module: run_many and the CLI join it instead of
starting their own, so the file pays Ray's start-up once.
"""

from __future__ import annotations

import pytest

import ray  # noqa: E402  (in the test extra: imported, never skipped)

from game.sim import run_episode, run_many  # noqa: E402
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


def test_cli_ray_table_matches_the_process_table(local_ray, capsys):
    args = ["sim", "tutorial", "--policy", "rush", "--episodes", "2"]
    assert main(args) == 0
    process = capsys.readouterr().out
    assert main(args + ["--backend", "ray"]) == 0
    out, err = capsys.readouterr()
    assert out == process and "[2/2]" in err


def test_run_many_ray_rejects_bad_arguments():
    with pytest.raises(ValueError, match="backend"):
        run_many(TUTORIAL, "rush", [0], backend="dask")
    with pytest.raises(ValueError, match="ray_address"):
        run_many(TUTORIAL, "rush", [0], ray_address="auto")

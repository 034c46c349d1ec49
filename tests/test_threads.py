"""How a batch is cut for the kernels' threads (umbra.game.world.compiled.threads): runs
that cover it in order, at least MIN_PART worlds each, a mixed batch cut only between
its levels' runs; the UMBRA_THREADS setting. That the threaded steps give the bits of
one call is checked in test_gym_fused.py and test_mixed_batch.py."""

import numpy as np
import pytest

from umbra.game.world.compiled import threads


def test_parts_cover_the_batch_in_order_with_at_least_min_part_worlds():
    B = 5 * threads.MIN_PART + 3
    for n in (1, 2, 3, 8):
        parts = threads.parts_of(B, n)
        assert len(parts) == min(n, 5)
        assert parts[0].start == 0 and parts[-1].stop == B
        assert [p.start for p in parts[1:]] == [p.stop for p in parts[:-1]]
        assert min(p.stop - p.start for p in parts) >= threads.MIN_PART
    assert threads.parts_of(threads.MIN_PART - 1, 4) == [slice(0, threads.MIN_PART - 1)]


def test_a_mixed_batch_is_cut_between_runs_into_parts_of_about_equal_worlds(monkeypatch):
    monkeypatch.setattr(threads, "MIN_PART", 4)
    runs = np.array([0, 3, 5, 6, 10, 11, 16, 20, 24], np.int64)   # 8 runs, 24 worlds
    slots = np.arange(8, dtype=np.int64) % 3
    for n in (1, 2, 3, 4):
        parts = threads.split_runs(runs, slots, n)
        assert 1 <= len(parts) <= n
        # every run in exactly one part, in order; each part's runs end where the next begin
        assert np.array_equal(np.concatenate([s for _, s in parts]), slots)
        assert [int(r[0]) for r, _ in parts] == [0] + [int(r[-1]) for r, _ in parts[:-1]]
        assert int(parts[-1][0][-1]) == 24
        assert all(len(r) == len(s) + 1 for r, s in parts)
    sizes = [int(r[-1] - r[0]) for r, _ in threads.split_runs(runs, slots, 2)]
    assert sizes == [11, 13]   # cut at the run boundary nearest half of the worlds
    one = np.array([0, 24], np.int64)   # one run cannot be cut
    assert len(threads.split_runs(one, slots[:1], 4)) == 1


def test_run_parts_returns_every_result_in_order():
    got = threads.run_parts(lambda a, b: a * b, [(i, 10) for i in range(5)])
    assert got == [0, 10, 20, 30, 40]


def test_threads_setting_is_read_and_a_bad_one_refused_by_name(monkeypatch):
    monkeypatch.setenv("UMBRA_THREADS", "4")
    assert threads.threads() == 4
    monkeypatch.delenv("UMBRA_THREADS")
    assert threads.threads() >= 1
    for bad in ("0", "two", "-1", ""):
        monkeypatch.setenv("UMBRA_THREADS", bad)
        with pytest.raises(ValueError, match="UMBRA_THREADS"):
            threads.threads()


def test_a_forked_child_runs_parts_in_threads_of_its_own():
    """A process forked after the pool was made (a simulation worker) makes its own:
    the parent's threads are not in the child."""
    import multiprocessing as mp

    threads.run_parts(abs, [(-1,), (-2,)])   # the parent's pool: one thread, started
    ctx = mp.get_context("fork")
    with ctx.Pool(1) as pool:
        got = pool.apply_async(threads.run_parts, (abs, [(-3,), (-4,)])).get(timeout=20)
    assert got == [3, 4]

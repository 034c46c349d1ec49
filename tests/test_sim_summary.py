"""The summary statistics ``umbra sim`` prints, by value, from hand-made episodes.

The suite ran ``umbra sim`` and checked that a summary appeared, and its episodes were
all caught (or all won), where a mean over the wrong episodes, a median of the won
times for all of them, caught and timeout counts swapped or the Wilson interval's
bounds exchanged print plausible numbers (issue 19). Here the episodes are chosen so
that every statistic differs from every other one it could be confused with."""

from __future__ import annotations

import pytest

from umbra.commands.sim import format_summary, format_table
from umbra.game.sim.episodes import EpisodeResult, summarize, wilson_interval


def ep(seed, status, time, caught_by=(), steps=None, max_e=0.5, seen=0):
    return EpisodeResult(level="l", policy="p", seed=seed, status=status, time=time,
                         steps=round(time * 60) if steps is None else steps, max_exposure=max_e,
                         times_seen=seen, seen_steps=seen, player_pos=(0.0, 0.0), guard_pos=(),
                         caught_by=tuple(caught_by))


# Won in 10, 20 and 60 s; caught at 5 s (by a and b) and 7 s (by b); one timeout at 90 s.
RESULTS = [ep(0, "escaped", 10.0), ep(1, "caught", 5.0, ("a", "b")), ep(2, "escaped", 20.0),
           ep(3, "timeout", 90.0), ep(4, "caught", 7.0, ("b",)), ep(5, "escaped", 60.0)]


def test_summary_of_mixed_episodes_by_value():
    s = summarize(RESULTS)
    lo, hi = wilson_interval(3, 6)
    assert s == {"episodes": 6, "won": 3, "caught": 2, "timeout": 1,
                 "mean_time_won": 30.0, "mean_time": 32.0, "win_rate": 0.5,
                 "win_rate_ci95": [lo, hi], "median_time": 15.0, "median_time_won": 20.0,
                 "catches_per_guard": {"a": 1, "b": 2}}


def test_summary_of_no_episodes_and_of_no_wins():
    assert summarize([]) == {"episodes": 0, "won": 0, "caught": 0, "timeout": 0,
                             "mean_time_won": None, "mean_time": None, "win_rate": None,
                             "win_rate_ci95": [0.0, 1.0], "median_time": None,
                             "median_time_won": None, "catches_per_guard": {}}
    s = summarize(RESULTS[1:2] + RESULTS[3:5])
    assert (s["won"], s["mean_time_won"], s["median_time_won"], s["win_rate"]) == (0, None, None, 0.0)
    assert s["median_time"] == 7.0 and s["mean_time"] == pytest.approx(34.0)


@pytest.mark.parametrize("k, n, lo, hi", [
    (3, 6, 0.1876, 0.8124),      # textbook values of the Wilson score interval (z = 1.96)
    (8, 10, 0.4902, 0.9433),
    (1, 40, 0.0044, 0.1288),
    (0, 20, 0.0, 0.1611),
    (5, 5, 0.5655, 1.0),
    (0, 1, 0.0, 0.7935),
])
def test_wilson_interval_known_values_and_its_ends(k, n, lo, hi):
    got = wilson_interval(k, n)
    assert got == (pytest.approx(lo, abs=1e-4), pytest.approx(hi, abs=1e-4))
    assert 0.0 <= got[0] <= k / n <= got[1] <= 1.0


def test_the_printed_summary_lines():
    text = format_summary(summarize(RESULTS), ["c", "b", "a"])
    lo, hi = wilson_interval(3, 6)
    assert text.splitlines() == [
        "won 3/6 (caught 2, timeout 1), mean time to escape 30.00 s",
        f"win rate 50.0 % (95 % Wilson interval {100 * lo:.1f}-{100 * hi:.1f} %), median time "
        "15.00 s, median time to escape 20.00 s",
        "catches per guard: c 0, b 2, a 1"]
    assert f"{100 * lo:.1f}-{100 * hi:.1f}" == "18.8-81.2"
    no_win = format_summary(summarize(RESULTS[1:2]), ["a", "b"])
    assert no_win.splitlines()[0] == "won 0/1 (caught 1, timeout 0), mean time to escape -"
    assert no_win.splitlines()[1].endswith("median time 5.00 s, median time to escape -")
    assert format_summary(summarize([])) == "won 0/0 (caught 0, timeout 0), mean time to escape -"


def test_the_printed_table_rows():
    rows = format_table([ep(12, "escaped", 10.25, max_e=1.23456, seen=3),
                         ep(7, "caught", 5.0, steps=300)]).splitlines()
    assert rows == ["  seed  outcome   time (s)   steps  max light  seen",
                    "    12  escaped      10.25     615      1.235     3",
                    "     7  caught        5.00     300      0.500     0"]

"""Fair levels: ``umbra level check --beatable`` and the detection numbers behind it.

The 20-seed rates of every shipped level are in docs/gameplay.md ("Fair levels"); the
suite plays one seed per policy (the planner, rush and idle outcomes do not depend on
the seed unless a guard starts searching).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
from test_game_support import guard_toml, toml_level

from umbra.game.level.tuning import Tuning
from umbra.game.sim.fairness import Fairness
from umbra.game.world import Inputs, new_world, step
from umbra.game.world.guards import SUSPICIOUS

ROOT = Path(__file__).resolve().parent.parent


def test_shipped_levels_are_beatable(capsys):
    from umbra.cli import main

    levels = [str(ROOT / "levels" / f"{n}.toml") for n in ("tutorial", "warehouse", "courtyard", "stress")]
    assert main(["level", "check", *levels, "--beatable", "--seeds", "1", "--workers", "2",
                 "--seconds", "90"]) == 0   # the stress planner escapes at 86 s
    out = capsys.readouterr()
    rates = [l for l in out.out.splitlines() if "planner escapes" in l]
    assert len(rates) == 4
    for line in rates:
        assert "planner escapes 1/1, rush caught 1/1, idle caught 0/1 in 60 s, random escapes 0/1" in line
    assert "FAIL" not in out.err and "warning" not in out.err


def test_a_level_that_rushing_beats_fails(tmp_path, capsys):
    from umbra.cli import main

    lv = toml_level(tmp_path, "", world=(12.0, 6.0), start=(1.0, 1.0),
                    exit_=((10.0, 4.0), (11.5, 5.5)), name="open")
    assert main(["level", "check", str(lv.path), "--beatable", "--seeds", "1", "--seconds", "20"]) == 1
    out = capsys.readouterr()
    assert "rush caught 0/1" in out.out
    err = [l for l in out.err.splitlines() if "FAIL" in l]
    assert len(err) == 1 and "rushing to the exit escapes 1/1" in err[0]


def test_beatable_options_are_checked(capsys):
    from umbra.cli import main

    assert main(["level", "check", "tutorial", "--beatable", "--seeds", "0"]) == 2
    assert "--seeds must be in 1..1000" in capsys.readouterr().err


def test_fairness_rules():
    ok = Fairness("x", 20, planner_escaped=19, rush_caught=20, idle_caught=0, random_escaped=1)
    assert ok.fair and ok.beatable
    bad = Fairness("x", 20, planner_escaped=18, rush_caught=19, idle_caught=1, random_escaped=2)
    assert not bad.beatable and len(bad.failures) == 4


def test_walking_in_full_light_at_8_m_is_suspicious_in_about_half_a_second():
    T = Tuning()
    rate = T.fill_rate * T.walk_visibility * 1.0 / (1 + (8.0 / T.falloff_distance) ** 2)
    assert 0.4 <= T.suspicious_at / rate <= 0.6


def _beam_level(tmp_path):
    # One guard standing at (2, 5) facing +x with a strong, nearly level beam.
    return toml_level(tmp_path, guard_toml([(2.0, 5.0), (2.01, 5.0)], speed=0.001, pitch=6.0,
                                           intensity=120.0, rng=14.0, outer=20.0, inner=14.0),
                      world=(20.0, 10.0), start=(8.0, 0.6))


def test_standing_in_full_light_at_8_m(tmp_path):
    lv = _beam_level(tmp_path)
    w = replace(new_world(lv), player_pos=np.array([10.0, 5.0]))
    t_susp = None
    for _ in range(120):
        w = step(w, Inputs())
        if t_susp is None and w.guard_state[0] == SUSPICIOUS:
            t_susp = w.time
    assert w.exposure > 1.0 + lv.tuning.see_threshold     # full light
    assert t_susp is not None and 0.3 <= t_susp <= 0.7
    assert w.status == "caught"                             # staged alert: it does not let go


def test_sprinting_through_a_beam_within_6_m_is_caught(tmp_path):
    lv = _beam_level(tmp_path)
    w = new_world(lv)                                       # player at (8, 0.6), 6 m off
    lit = 0
    while w.status == "playing" and w.player_pos[1] < 9.3:
        w = step(w, Inputs(move_z=1.0, sprint=True))
        lit += w.exposure > 1.0
    assert w.status == "caught"
    assert lit / 60 < 1.2                                  # in full light for about a second

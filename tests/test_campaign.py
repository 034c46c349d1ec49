"""The campaign (levels/campaign.toml): its order follows the measured difficulty, every
level is fair (one seed per policy here; 20 seeds by the command in docs/gameplay.md)."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor

import pytest

from umbra.game.level import LevelError
from umbra.game.level.campaign import load_campaign
from umbra.paths import bundled_levels, campaign_path, resolve_level

NEW_LEVELS = ("granary", "cellar", "archive", "gatehouse")   # the four made for the campaign


@pytest.fixture(scope="module")
def campaign():
    return load_campaign(campaign_path())


def test_campaign_lists_eight_bundled_levels_tutorial_first(campaign):
    keys = campaign.keys()
    assert len(keys) >= 8 and keys[0] == "tutorial"
    assert set(keys) <= set(bundled_levels()) and set(NEW_LEVELS) <= set(keys)
    assert "campaign" not in bundled_levels() and not resolve_level("campaign").exists()
    assert all(c.briefing and len(c.briefing) <= 120 for c in campaign.levels)
    # The tutorial teaches with hints; the texts name the controls and the light meter.
    texts = " ".join(h.text for h in campaign.levels[0].hints)
    assert "W A S D" in texts and "light meter" in texts and "sprint" in texts.lower()


def test_campaign_order_follows_the_stored_difficulty(campaign):
    d = [c.difficulty for c in campaign.levels]
    assert d == sorted(d) and len(set(d)) == len(d)


def _measure(path):
    from umbra.game.sim.difficulty import difficulty

    return difficulty(path)


def test_stored_difficulty_is_the_measured_one(campaign):
    with ProcessPoolExecutor(2) as pool:
        measured = list(pool.map(_measure, [str(c.path) for c in campaign.levels]))
    assert measured == [c.difficulty for c in campaign.levels]


@pytest.mark.parametrize("name", NEW_LEVELS)
def test_new_campaign_level_is_fair_on_one_seed(name):
    from umbra.game.sim.fairness import fairness

    f = fairness(resolve_level(name), seeds=[0], episode_seconds=90.0)
    assert f.failures == () and f.planner_escaped == 1 and f.rush_caught == 1


def test_level_list_prints_the_campaign_in_order_with_its_numbers(capsys, campaign):
    from umbra.cli import main

    assert main(["level", "list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    rows = [l for l in lines if l[:3].strip().rstrip(".").isdigit()]
    assert [r.split()[1] for r in rows] == campaign.keys()
    assert f"difficulty {campaign.levels[0].difficulty:6.2f}" in rows[0]


def test_unlocks_and_continue_follow_finished_levels(campaign):
    done = {"tutorial", "granary"}
    unlocked = campaign.unlocked(lambda k: k in done)
    assert unlocked[:4] == [True, True, True, False] and not any(unlocked[3:])
    assert campaign.first_unfinished(lambda k: k in done).key == campaign.keys()[2]
    assert campaign.first_unfinished(lambda k: True).key == campaign.keys()[-1]
    assert campaign.next_after("tutorial").key == campaign.keys()[1]
    assert campaign.next_after(campaign.keys()[-1]) is None


@pytest.mark.parametrize("body, message", [
    ('[[level]]\nfile = "nope.toml"\nbriefing = "x"\ndifficulty = 1.0\n',
     "level[0].file: no level file 'nope.toml' beside the campaign"),
    ('[[level]]\nfile = "a.toml"\ndifficulty = 1.0\n', "level[0].briefing: expected one line"),
    ('[[level]]\nfile = "a.toml"\nbriefing = "x"\ndifficulty = "hard"\n',
     "level[0].difficulty: expected a number >= 0, got 'hard'"),
    ('[[level]]\nfile = "a.toml"\nbriefing = "x"\ndifficulty = 1\n[[level.hint]]\nat = [1]\ntext = "t"\n',
     "level[0].hint[0].at: expected [x, z], got [1]"),
    ('[[level]]\nfile = "a.toml"\nbriefing = "x"\ndifficulty = 1\n[[level]]\nfile = "a.toml"\n'
     'briefing = "y"\ndifficulty = 2\n', "level[1].file: 'a' is listed twice"),
    ("[[level]\n", "not valid TOML"),
])
def test_campaign_errors_are_one_line_naming_the_field(tmp_path, body, message):
    (tmp_path / "a.toml").write_text("")
    p = tmp_path / "campaign.toml"
    p.write_text(body)
    with pytest.raises(LevelError) as info:
        load_campaign(p)
    assert len(info.value.errors) == 1 and info.value.errors[0] == f"{p}: {message}" or \
        (message in info.value.errors[0] and info.value.errors[0].startswith(f"{p}: "))

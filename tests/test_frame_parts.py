"""The play loop's per-part timing (umbra.game.view.frame_parts): what it records, when it finishes GL."""

import pytest

from umbra.game.view.frame_parts import FrameParts, parts_mode


def test_sync_mode_finishes_only_after_drawing_parts():
    calls = []
    parts = FrameParts(finish=lambda: calls.append(1), mode="sync")
    parts.start()
    parts.mark("step")
    parts.mark("render", gl=True)
    parts.mark("hud paint")
    parts.mark("flip", gl=True)
    assert len(calls) == 2
    entry = parts.entry()
    assert list(entry["wall"]) == ["step", "render", "hud paint", "flip"]
    assert list(entry["cpu"]) == list(entry["wall"])
    assert all(v >= 0.0 for v in entry["wall"].values())


@pytest.mark.parametrize("mode", ["wall", "cpu"])
def test_other_modes_never_finish_and_wall_records_no_cpu_clock(mode):
    calls = []
    parts = FrameParts(finish=lambda: calls.append(1), mode=mode)
    parts.start()
    parts.mark("render", gl=True)
    assert calls == []
    assert ("cpu" in parts.entry()) == (mode == "cpu")


def test_a_part_marked_twice_adds_up_and_start_forgets_the_last_frame():
    parts = FrameParts(mode="wall")
    parts.start()
    parts.wall["render"] = 2.0          # as if 2 ms were already spent in it
    parts.mark("render")
    assert parts.entry()["wall"]["render"] >= 2.0
    parts.start()
    assert parts.entry() == {"wall": {}}


def test_mode_comes_from_the_environment_and_unknown_values_mean_wall(monkeypatch):
    monkeypatch.setenv("UMBRA_PLAY_PARTS", "sync")
    assert parts_mode() == "sync" and FrameParts().sync
    monkeypatch.setenv("UMBRA_PLAY_PARTS", "fast")
    assert parts_mode() == "wall"
    with pytest.raises(ValueError, match="mode must be one of"):
        FrameParts(mode="fast")

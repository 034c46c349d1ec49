"""The loader's checks on the exit zone's own geometry and on where the player may start.

Each check is pinned on its own, by its whole message, in a world whose origin is not
(0, 0) and whose two axes differ (so a swapped index, a dropped half of a condition, an
``all`` for an ``any`` or a bound made strict each changes a message): the zone's size
on each axis, each of its corners outside the world, the start on and just off each edge
of the zone, and the start's clearance from each edge of the world and from a box.
These were among the one-line bugs the suite let through (issue 19)."""

from __future__ import annotations

import pytest

from umbra.game.level import LevelError, load_level_text

WMIN, WMAX = (-6.0, 3.0), (14.0, 11.0)     # 20 m x 8 m, not at the origin


def level(start=(-4.0, 5.0), emin=(10.0, 8.0), emax=(12.0, 10.0), extra="") -> str:
    return (f'[level]\nname = "se"\n[world]\nmin = {list(WMIN)}\nmax = {list(WMAX)}\n'
            f"[player]\nstart = {list(start)}\n[exit]\nmin = {list(emin)}\nmax = {list(emax)}\n"
            + extra)


def errors(text, tmp_path) -> list[str]:
    p = tmp_path / "se.toml"
    with pytest.raises(LevelError) as info:
        load_level_text(text, p)
    return [e.removeprefix(f"{p}: ") for e in info.value.errors]


def test_the_reference_level_loads(tmp_path):
    lv = load_level_text(level(), tmp_path / "se.toml")
    assert tuple(lv.exit_min) == (10.0, 8.0) and tuple(lv.exit_max) == (12.0, 10.0)


# -- the zone's own size: positive on both axes, each axis on its own ------------------
@pytest.mark.parametrize("emin, emax", [
    ((10.0, 8.0), (10.0, 10.0)),     # zero width on x only
    ((10.0, 8.0), (12.0, 8.0)),      # zero depth on z only
    ((10.0, 8.0), (9.0, 10.0)),      # inverted on x only
    ((10.0, 8.0), (12.0, 7.5)),      # inverted on z only
])
def test_an_exit_of_no_size_on_either_axis_alone_is_rejected(tmp_path, emin, emax):
    from umbra.game.level.checker import point_str

    assert errors(level(emin=emin, emax=emax), tmp_path) == [
        f"exit: max {point_str(emax)} must be greater than min {point_str(emin)} on both axes"]


def test_an_exit_one_millimetre_wide_on_each_axis_loads(tmp_path):
    # Any positive size passes the size check (a zone the player's centre can enter).
    lv = load_level_text(level(emin=(10.0, 8.0), emax=(10.001, 8.001)), tmp_path / "se.toml")
    assert tuple(lv.exit_max) == (10.001, 8.001)


# -- the zone inside the world: each corner and each axis on its own -----------------
@pytest.mark.parametrize("emin, emax", [
    ((-6.5, 8.0), (-5.0, 10.0)),     # min corner past the world's min x
    ((10.0, 2.5), (12.0, 4.0)),      # min corner past the world's min z
    ((13.0, 8.0), (14.5, 10.0)),     # max corner past the world's max x
    ((10.0, 9.0), (12.0, 11.5)),     # max corner past the world's max z
])
def test_an_exit_with_one_corner_outside_the_world_on_one_axis_is_rejected(tmp_path, emin, emax):
    from umbra.game.level.checker import point_str

    assert errors(level(emin=emin, emax=emax), tmp_path) == [
        f"exit: exit zone {point_str(emin)}-{point_str(emax)} extends outside the world "
        f"(-6.0, 3.0)-(14.0, 11.0)"]


def test_an_exit_touching_the_world_edges_from_inside_loads(tmp_path):
    # The zone's corners exactly on the world's bounds are inside (closed bounds).
    lv = load_level_text(level(emin=(12.0, 9.0), emax=WMAX), tmp_path / "se.toml")
    assert tuple(lv.exit_max) == WMAX
    lv = load_level_text(level(start=(10.0, 9.0), emin=WMIN, emax=(-3.0, 6.0)),
                         tmp_path / "se.toml")
    assert tuple(lv.exit_min) == WMIN


# -- the start: not in the zone (closed), every other placement judged by each axis --
@pytest.mark.parametrize("start", [(11.0, 9.0), (10.0, 8.0), (12.0, 10.0), (10.0, 10.0),
                                   (12.0, 8.0), (11.0, 8.0), (12.0, 9.0)])
def test_a_start_inside_or_on_the_edge_of_the_exit_zone_is_rejected(tmp_path, start):
    assert errors(level(start=start), tmp_path) == [
        f"player.start: point ({start[0]:.1f}, {start[1]:.1f}) is inside the exit zone"]


@pytest.mark.parametrize("start", [(11.0, 7.0), (11.0, 10.5), (9.0, 9.0), (12.5, 9.0),
                                   (9.0, 7.0)])
def test_a_start_beside_the_exit_zone_on_one_axis_loads(tmp_path, start):
    # Inside the zone's span on one axis only (or on neither): not in the zone.
    lv = load_level_text(level(start=start), tmp_path / "se.toml")
    assert tuple(lv.player_start) == start


@pytest.mark.parametrize("start, edge", [((-5.8, 5.0), 0.2), ((-4.0, 3.1), 0.1),
                                         ((13.75, 5.0), 0.25), ((-4.0, 10.85), 0.15)])
def test_a_start_too_close_to_each_edge_of_the_world_is_rejected(tmp_path, start, edge):
    from umbra.game.level.checker import point_str

    assert errors(level(start=start), tmp_path) == [
        f"player.start: point {point_str(start)} is {edge:.2f} m from the edge of "
        f"the world; the player needs 0.30 m of clearance"]


@pytest.mark.parametrize("start", [(-5.7, 5.0), (-4.0, 3.3), (13.7, 5.0), (-4.0, 10.7)])
def test_a_start_exactly_the_player_radius_from_an_edge_loads(tmp_path, start):
    lv = load_level_text(level(start=start), tmp_path / "se.toml")
    assert tuple(lv.player_start) == start


@pytest.mark.parametrize("start, where", [((-6.5, 5.0), "-6.5, 5.0"), ((-4.0, 2.0), "-4.0, 2.0"),
                                          ((15.0, 5.0), "15.0, 5.0"), ((-4.0, 12.0), "-4.0, 12.0")])
def test_a_start_outside_the_world_on_one_axis_is_rejected(tmp_path, start, where):
    assert errors(level(start=start), tmp_path) == [
        f"player.start: point ({where}) is outside the world (-6.0, 3.0)-(14.0, 11.0)"]


def test_a_start_near_a_box_needs_the_player_radius_of_clearance(tmp_path):
    crate = '[[box]]\nname = "crate"\nmin = [0.0, 0.0, 4.0]\nmax = [2.0, 1.0, 6.0]\n'
    assert errors(level(start=(2.1, 5.0), extra=crate), tmp_path) == [
        "player.start: point (2.1, 5.0) is 0.10 m from box 'crate'; the player needs 0.30 m of "
        "clearance"]
    lv = load_level_text(level(start=(2.3, 5.0), extra=crate), tmp_path / "se.toml")
    assert tuple(lv.player_start) == (2.3, 5.0)


def test_a_start_with_too_little_clearance_skips_the_reachability_check(tmp_path):
    # A bad start is reported alone: no reachability verdict on a start that is invalid,
    # even with the exit closed off by a wall.
    wall = '[[box]]\nname = "wall"\nmin = [8.0, 0.0, 3.0]\nmax = [8.5, 2.0, 11.0]\n'
    assert errors(level(start=(-5.9, 5.0), extra=wall), tmp_path) == [
        "player.start: point (-5.9, 5.0) is 0.10 m from the edge of the world; the player needs "
        "0.30 m of clearance"]
    errs = errors(level(extra=wall), tmp_path)
    assert len(errs) == 1 and errs[0].startswith("exit: exit zone (10.0, 8.0)-(12.0, 10.0) cannot "
                                                 "be reached on foot from the player start (-4.0, 5.0)")


def test_an_exit_with_no_point_to_stand_names_a_box_inside_it_that_touches_no_edge(tmp_path):
    # Four thin walls line the zone's edges and a box 'a' sits in its middle, 0.5 m from
    # each wall: nowhere is the player's centre 0.3 m clear. 'a' is 0.6 m from every edge
    # of the zone, so only the "entirely inside the zone" rule names it (first: it is
    # the first box, the walls are the "4 more" beyond the message's four names).
    def box(name, lo, hi):
        return f'[[box]]\nname = "{name}"\nmin = [{lo[0]}, 0.0, {lo[1]}]\nmax = [{hi[0]}, 1.0, {hi[1]}]\n'

    boxes = (box("a", (10.6, 7.6), (11.4, 8.4)) + box("w1", (10.0, 7.0), (10.1, 9.0))
             + box("w2", (11.9, 7.0), (12.0, 9.0)) + box("w3", (10.1, 7.0), (11.9, 7.1))
             + box("w4", (10.1, 8.9), (11.9, 9.0)))
    errs = errors(level(emin=(10.0, 7.0), emax=(12.0, 9.0), extra=boxes), tmp_path)
    assert errs == ["exit: exit zone (10.0, 7.0)-(12.0, 9.0) has no point where the player "
                    "(radius 0.3 m) can stand: all of it is closer than 0.3 m to box 'a', box 'w1', "
                    "box 'w2', box 'w3' and 1 more"]

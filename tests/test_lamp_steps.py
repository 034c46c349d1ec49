"""The lamp rules in both forms of the step: the same bits, and the behaviour they say.

A guard at the east end of a room watches the lit floor under a lamp whose switch is
at the west end. The player puts the lamp out; the guard notices, walks to the switch,
stands ``relight_seconds`` and lights it, and returns to its patrol. Every tick of every
scenario is stepped by the reference and the compiled step and compared field by field
(``tests/test_step_backends.py``'s ``assert_same``); random states with random lamp
states, claims and work left are compared stage by stage.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_game_support import SWITCH_LAMP as LAMP
from test_game_support import box_toml, guard_toml, toml_level
from test_step_backends import _same_row, assert_same, random_states

from umbra.game.world import reference, update
from umbra.game.world.arena import Arena
from umbra.game.world.batch import WorldBatch, check_actions
from umbra.game.world.compiled import step as compiled
from umbra.game.world.guards import PATROL, RETURNING, SUSPICIOUS
from umbra.game.world.lamps import NO_LAMP
from umbra.game.world.player import Inputs
from umbra.game.world.update import new_batch, step_batch

UNDER = np.array([10.0, 5.0])     # the lamp's lit spot: lit only by it
AT_SWITCH = np.array([4.4, 5.0])
HIDE = np.array([1.0, 9.0])       # a dark corner the guard's beam does not reach


def _arena(tmp_path, extra="", guards=None, tuning="", name="room",
           exit_=((18.5, 8.5), (19.8, 9.8))):
    guards = guard_toml([(16.0, 5.0), (15.0, 5.0)], speed=0.01) if guards is None else guards
    return Arena.from_level(toml_level(tmp_path, LAMP + extra + guards, start=(1.0, 1.0),
                                       tuning=tuning, name=name, exit_=exit_))


def _both(A, rows_of, ticks, start_pos=AT_SWITCH, B=1):
    """Step B worlds ``ticks`` times in both forms (``rows_of(t, batch)`` gives the rows),
    comparing every tick; returns the compiled batches of every tick."""
    a = b = dataclasses.replace(new_batch(A, range(B)), player_pos=np.tile(start_pos, (B, 1)))
    out = []
    for t in range(ticks):
        rows = rows_of(t, b)
        a = step_batch(a, rows, form="reference")
        b = step_batch(b, rows)
        assert_same(a, b, f"tick {t}")
        out.append(b)
    return out


def _press_then_hide(t, b):
    """Use at tick 0 (at the switch), then sneak to the dark corner and stay."""
    if t == 0:
        return np.array([[0.0, 0.0, 0.0, 0.0, 1.0]])
    d = HIDE - b.player_pos[0]
    n = np.hypot(*d)
    move = d / n if n > 0.1 else np.zeros(2)
    return np.array([[move[0], move[1], 0.0, 1.0, 0.0]])


def test_a_guard_relights_the_lamp_the_player_put_out(tmp_path):
    A = _arena(tmp_path)
    T = A.tuning
    run = _both(A, _press_then_hide, 60 * 22)
    on = np.array([b.lamps_on[0, 0] for b in run])
    gl = np.array([b.guard_lamp[0, 0] for b in run])
    state = np.array([b.guard_state[0, 0] for b in run])
    assert not on[0] and run[0].player_switched[0]
    assert (gl == 0).any()
    noticed = int(np.argmax(gl == 0))        # at once: the dark spot is in its view
    assert state[noticed] == SUSPICIOUS
    assert np.allclose(run[noticed].guard_target[0, 0], [4.0, 5.0])
    relit = int(np.argmax(on[1:])) + 1
    assert relit > noticed and on[relit:].all()
    assert state[relit] == RETURNING and gl[relit] == NO_LAMP
    # It stood relight_seconds at the switch, within use_radius, before the lamp lit.
    near = np.hypot(*(np.array([b.guard_pos[0, 0] for b in run]) - [4.0, 5.0]).T) <= T.use_radius
    waited = relit - int(np.argmax(near))
    assert waited >= round(T.relight_seconds * 60)
    # Walking back to its route (at its own patrol speed, 0.01 m/s here), never alert.
    back = run[relit]
    n = back.path_len[0, 0]
    assert n and back.path_pts[0, 0, n - 1, 0] >= 15.0
    assert state[-1] == RETURNING and run[-1].guard_pos[0, 0, 0] > back.guard_pos[0, 0, 0]
    assert (state != 2).all()
    assert all(b.status[0] == 0 for b in run)


def test_the_meter_is_the_ambient_term_where_only_the_dark_lamp_shone(tmp_path):
    # The switch under the lamp; the guard far off, looking away.
    A = Arena.from_level(toml_level(
        tmp_path, LAMP.replace("switch = [4.0, 5.0]", "switch = [9.6, 5.0]")
        + guard_toml([(18.0, 1.0), (19.0, 1.0)], speed=0.01), start=(1.0, 1.0)))
    rows = lambda t, b: np.array([[0.0, 0.0, 0.0, 0.0, float(t == 1)]])   # noqa: E731
    run = _both(A, rows, 3, start_pos=UNDER)
    assert run[0].exposure[0] > A.level.ambient + 0.5         # under the lamp, lit
    assert not run[1].lamps_on[0, 0]
    assert (run[1].point_exposure[0] == A.level.ambient).all()   # exactly the ambient term
    assert run[2].exposure[0] == A.level.ambient


def test_holding_use_toggles_once_and_the_player_stands_while_working(tmp_path):
    A = _arena(tmp_path)
    held = lambda t, b: np.array([[1.0, 0.0, 0.0, 0.0, 1.0]])   # noqa: E731
    run = _both(A, held, 40)
    assert [b.lamps_on[0, 0] for b in run[:3]] == [False, False, False]
    assert all(not b.lamps_on[0, 0] for b in run)             # held all along: once
    frozen = [bool((b.player_vel[0] == 0).all()) for b in run]
    n = round(A.tuning.use_seconds * 60)
    assert all(frozen[:n]) and not frozen[n]                  # then it walks on


def test_use_with_no_switch_in_reach_does_nothing_and_is_silent(tmp_path):
    A = _arena(tmp_path, guards=guard_toml([(3.0, 8.0), (3.5, 8.0)], speed=0.01))
    use = lambda t, b: np.array([[0.0, 0.0, 0.0, 0.0, float(t % 2 == 0)]])   # noqa: E731
    run = _both(A, use, 6, start_pos=np.array([2.0, 5.0]))    # 2 m from the switch
    assert all(b.lamps_on[0, 0] and not b.player_switched[0] for b in run)
    assert not any(b.guard_heard[0, 0] for b in run)


@pytest.mark.parametrize("far", [False, True])
def test_a_switch_is_heard_within_switch_noise(tmp_path, far):
    # a guard 2 m from the switch (heard), or 4 m (not: switch_noise is 3 m)
    gx = 4.0 + (4.0 if far else 2.0)
    A = _arena(tmp_path, guards=guard_toml([(gx, 5.6), (gx + 0.5, 5.6)], speed=0.01))
    run = _both(A, lambda t, b: np.array([[0, 0, 0, 0, 1.0]]), 2,
                start_pos=np.array([4.0, 5.6]))
    assert run[0].player_switched[0]
    assert bool(run[0].guard_heard[0, 0]) is (not far)
    # heard: its meter jumps to suspicious_at (far: it may only notice the dark lamp)
    assert bool(run[0].guard_meter[0, 0] >= A.tuning.suspicious_at) is (not far)


def test_a_blocked_guard_gives_up_and_leaves_the_lamp_dark_until_it_is_switched(tmp_path):
    # A glass-like gap: the guard sees the lamp over a low wall but cannot walk round.
    wall = box_toml("low-wall", (12.5, 0.0, -1.0), (12.9, 0.6, 11.0))
    A = _arena(tmp_path, extra=wall, tuning="search_time = 2.0\n",
               exit_=((6.0, 8.5), (7.0, 9.6)))
    run = _both(A, _press_then_hide, 60 * 6)
    gl = np.array([b.guard_lamp[0, 0] for b in run])
    assert (gl == 0).any()
    noticed = int(np.argmax(gl == 0))
    gave_up = noticed + int(np.argmax(gl[noticed:] == NO_LAMP))
    assert gave_up > noticed and run[gave_up].lamps_abandoned[0, 0]
    assert run[gave_up].guard_state[0, 0] == RETURNING
    assert (gave_up - noticed) / 60 <= A.tuning.suspicious_pause + A.tuning.search_time + 0.6
    assert not any(b.lamps_on[0, 0] for b in run[gave_up:])   # nobody comes for it
    assert (gl[gave_up:] == NO_LAMP).all()


def test_a_lamp_the_player_lights_first_sends_its_guard_back(tmp_path):
    A = _arena(tmp_path)
    marks = {}

    def rows(t, b):
        gl = b.guard_lamp[0, 0] if t else NO_LAMP
        if t == 0:
            return np.array([[0.0, 0.0, 0.0, 0.0, 1.0]])
        if gl == 0 and "claimed" not in marks:
            marks["claimed"] = t
        if "claimed" in marks and t == marks["claimed"] + 90:
            return np.array([[0.0, 0.0, 0.0, 0.0, 1.0]])      # light it again
        return np.zeros((1, 5))

    run = _both(A, rows, 60 * 5)
    t0 = marks["claimed"] + 90
    assert run[t0].lamps_on[0, 0] and run[t0].guard_lamp[0, 0] == NO_LAMP
    assert run[t0].guard_state[0, 0] == RETURNING


def test_the_first_guard_claims_the_lamp_and_the_second_stays_on_patrol(tmp_path):
    guards = guard_toml([(16.0, 5.0), (15.0, 5.0)], speed=0.01, name="a") + \
        guard_toml([(16.0, 3.0), (15.0, 3.0)], speed=0.01, name="b")
    A = _arena(tmp_path, guards=guards)
    run = _both(A, _press_then_hide, 90)
    claims = np.array([b.guard_lamp[0] for b in run])
    first = int(np.argmax((claims >= 0).any(axis=1)))
    assert claims[first].tolist() == [0, NO_LAMP]
    assert (claims[first:, 1] == NO_LAMP).all() and run[-1].guard_state[0, 1] == PATROL


def test_rows_of_four_columns_still_step(tmp_path):
    A = _arena(tmp_path)
    four = np.array([[1.0, 0.0, 0.0, 1.0]])
    assert check_actions(four, 1).tolist() == [[1.0, 0.0, 0.0, 1.0, 0.0]]
    b4 = step_batch(new_batch(A, [0]), four)
    b5 = step_batch(new_batch(A, [0]), np.array([[1.0, 0.0, 0.0, 1.0, 0.0]]))
    assert_same(b4, b5, "four against five columns")
    assert Inputs.from_array([0, 0, 0, 0]).use is False
    assert Inputs.from_array([0, 0, 0, 0, 1]).use is True


def test_random_lamp_states_give_the_same_bits_stage_by_stage(tmp_path):
    guards = guard_toml([(16.0, 5.0), (15.0, 5.0)], speed=0.8, name="a") + \
        guard_toml([(12.0, 2.0), (12.0, 8.0)], speed=1.0, name="b")
    second = LAMP.replace('name = "lamp"', 'name = "lamp-b"').replace(
        "position = [10.0, 2.9, 5.0]", "position = [14.0, 2.9, 8.0]").replace(
        "switch = [4.0, 5.0]", "switch = [14.0, 9.2]")
    A = _arena(tmp_path, extra=second, guards=guards)
    B, L, G = 60, 2, 2
    rng = np.random.default_rng(5)
    start = random_states(A, B, seed=11)
    near = rng.random(B) < 0.5
    sw = A.level.switch_points[rng.integers(0, L, B)] + rng.uniform(-0.8, 0.8, (B, 2))
    claim = np.where(start.guard_state == SUSPICIOUS, rng.integers(-1, L, (B, G)), NO_LAMP)
    start = dataclasses.replace(
        start, player_pos=np.where(near[:, None], sw, start.player_pos),
        lamps_on=rng.random((B, L)) < 0.5, lamps_abandoned=rng.random((B, L)) < 0.2,
        guard_lamp=claim, player_busy=np.where(rng.random(B) < 0.2, 0.1, 0.0),
        player_use_held=rng.random(B) < 0.3)
    rows = np.concatenate([rng.uniform(-1.2, 1.2, (B, 2)), rng.random((B, 3)) < 0.5], axis=1)
    dt, playing, time = update.DT, np.ones(B, bool), start.time + update.DT
    cm = compiled.move(start, rows, dt, playing)
    cl = compiled.lights(start, cm, time, dt, playing)
    cp = compiled.perceive(start, cm, cl, dt, playing)
    out = compiled.events(start, cm, cl, cp, time, dt, playing)
    worlds = []
    for i, w in enumerate(start.worlds()):
        m = reference.move(w, Inputs.from_array(rows[i]), dt)
        for f in ("player_pos", "player_vel", "guard_state", "guard_pause", "guard_timer",
                  "lamps_on", "lamps_abandoned", "player_busy", "player_switched", "guard_lamp"):
            _same_row(getattr(cm, f)[i], getattr(m, f), f"move {f} world {i}")
        lit = reference.lights(w, m, w.time + dt, dt)
        P = len(lit.points)
        _same_row(cl.point_exposure[i, :P], lit.point_exposure, f"lights exposure world {i}")
        sensed = reference.perceive(w, m, lit, dt)
        for f in ("guard_sees", "guard_heard", "guard_meter"):
            _same_row(getattr(cp, f)[i], getattr(sensed, f), f"perceive {f} world {i}")
        worlds.append(reference.events(w, m, lit, sensed, w.time + dt))
    assert_same(WorldBatch.stack(worlds), out, "lamp events")
    # not vacuous: switches were worked, lamps were dark, claims changed
    assert cm.player_switched.any() and (~cm.lamps_on).any()
    assert (out.guard_lamp != start.guard_lamp).any()


def test_a_lamp_off_at_the_start_lights_nothing_in_the_first_worlds_of_both_forms(tmp_path):
    # new_batch evaluates the fresh worlds' lights through the compiled lights stage,
    # which darkens off lamps only when told a lamp may be off: a lamp with on = false
    guards = guard_toml([(19.0, 1.0), (19.0, 2.0)], speed=0.01)   # its light points away
    A = Arena.from_level(toml_level(tmp_path, LAMP + "on = false\n" + guards, start=tuple(UNDER)))
    lit = Arena.from_level(toml_level(tmp_path, LAMP + guards, start=tuple(UNDER), name="lit"))
    b = new_batch(A, range(2))
    assert_same(WorldBatch.stack([reference.new_world_reference(A, s) for s in range(2)]), b,
                "start")
    assert (b.exposure == A.level.ambient).all()
    assert (new_batch(lit, range(2)).exposure > A.level.ambient).all()


def test_a_relighting_guard_in_a_later_world_reads_its_own_world(tmp_path):
    """Two worlds stepped as one batch: the player of world 1 puts the lamp out and its
    guard relights it, while world 0's player stands still; the compiled step's relight
    (whose per-(world, guard) loop must read world 1's guard, not world 0's) agrees with
    the reference every tick. (A semantic mutation run found the batch index untested.)"""
    A = _arena(tmp_path)

    def rows(t, b):
        one = _press_then_hide(t, dataclasses.replace(b, player_pos=b.player_pos[1:]))
        return np.vstack([np.zeros((1, 5)), one])

    run = _both(A, rows, 60 * 22, B=2)
    on = np.array([b.lamps_on[1, 0] for b in run])
    assert not on[0] and on[-1]                      # world 1: out, then relit
    assert all(b.lamps_on[0, 0] for b in run)        # world 0 never touched its lamp

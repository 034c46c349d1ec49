"""The compiled step (numba kernels) and the reference step give the same bits.

Every field of every world, every tick, on every shipped level (boxes through the grid
and densely, the courtyard's mesh, lamps and carried lights), with worlds finishing at
different moments, a subset of worlds stepped, another step length, a player pushed out
of a box it stands in, a move longer than the substep cap, the policies' episodes, and
random states with both tunings; and stage by stage (move, lights, perceive, events).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest

from umbra.game.agents import planner
from umbra.game.level import load_level
from umbra.game.sim.batched import run_batch
from umbra.game.world import reference, update
from umbra.game.world.arena import Arena
from umbra.game.world.batch import PLAYING, WorldBatch
from umbra.game.world.compiled import step as compiled
from umbra.game.world.player import Inputs
from umbra.game.world.update import STEPS, new_batch, step_batch
from umbra.paths import bundled_levels, resolve_level

LEVELS = ("tutorial", "warehouse", "courtyard", "stress", "archive", "cellar", "gatehouse",
          "granary", "gallery", "decoy")
"""Every bundled level (``test_every_bundled_level_is_compared_every_tick`` keeps it so)."""


@functools.lru_cache(maxsize=None)
def arena(name: str) -> Arena:
    return Arena.from_level(load_level(resolve_level(name)))


def held_inputs(B: int, ticks: int, seed: int) -> np.ndarray:
    """(T, B, 4) random held moves: new direction, sprint and sneak every 30 ticks."""
    rng = np.random.default_rng(seed)
    out = np.empty((ticks, B, 4))
    for t in range(ticks):
        if t % 30 == 0:
            a = rng.uniform(-np.pi, np.pi, B)
            row = np.column_stack([np.cos(a), np.sin(a), rng.random(B) < 0.3, rng.random(B) < 0.4])
        out[t] = row
    return out


def assert_same(a: WorldBatch, b: WorldBatch, where: str) -> None:
    for f in dataclasses.fields(WorldBatch):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "arena":
            assert x is y
        elif f.name == "rng_state":
            assert x == y, (where, f.name)
        elif f.name == "path_pts":
            # Padded differently (a world's rows past its path's length mean nothing):
            # each path's own waypoints.
            for i, g in zip(*np.nonzero(a.path_len)):
                n = a.path_len[i, g]
                assert x[i, g, :n].tobytes() == y[i, g, :n].tobytes(), (where, f.name, i, g)
        else:
            assert x.dtype == y.dtype and x.shape == y.shape, (where, f.name, x.dtype, y.dtype)
            # Bytes, not values: -0.0 against 0.0 or two NaN payloads would differ here.
            assert x.tobytes() == y.tobytes(), (where, f.name, x, y)


def ref(batch: WorldBatch, inputs, dt: float = update.DT, active=None) -> WorldBatch:
    """The reference step of each world of ``batch``, stacked back into a batch."""
    return step_batch(batch, inputs, dt, active, form="reference")


def at_switches(batch: WorldBatch, inputs: np.ndarray, seed: int):
    """On a level with switches: world i starts at switch i (mod their count) and presses
    use on its first tick and now and then after (the rows gain a use column)."""
    pts = batch.arena.level.switch_points
    B = len(batch)
    use = np.random.default_rng(seed).random(inputs.shape[:2]) < 0.02
    use[0] = True
    rows = np.concatenate([inputs, use[..., None].astype(float)], axis=-1)
    if not len(pts):
        return batch, rows
    pos = pts[np.arange(B) % len(pts)]
    return dataclasses.replace(batch, player_pos=pos.copy()), rows


def test_every_bundled_level_is_compared_every_tick():
    assert sorted(LEVELS) == sorted(bundled_levels())


@pytest.mark.parametrize("name", LEVELS)
def test_the_two_forms_agree_bit_for_bit_every_tick(name):
    A = arena(name)
    B, ticks = 3, (120 if name in ("stress", "courtyard") else 240)
    inputs = held_inputs(B, ticks, seed=len(name))
    a = b = new_batch(A, range(B))
    assert_same(WorldBatch.stack([reference.new_world_reference(A, s) for s in range(B)]), a,
                f"{name} start")
    a, inputs = at_switches(a, inputs, seed=len(name))
    b, claimed = a, False
    for t in range(ticks):
        a = ref(a, inputs[t])
        b = step_batch(b, inputs[t])
        assert_same(a, b, f"{name} tick {t}")
        claimed |= bool((b.guard_lamp >= 0).any())
    # Not a vacuous comparison: the guards moved, and the worlds did not all stay alike.
    assert not np.array_equal(a.guard_pos, new_batch(A, range(B)).guard_pos)
    assert len({bytes(p) for p in a.player_pos}) == B
    if len(A.level.switch_lamps):   # and lamps were put out, and guards came for them
        assert claimed


def test_a_corridor_one_and_a_half_metres_wide_with_many_boxes_steps_alike(tmp_path):
    """A world 20 m x 1.5 m with sixteen boxes along its north wall: enough rectangles
    for the compiled step's player-collision grid, two cells across (a semantic mutation
    run found a grid two cells short per axis untested; here it would have none). Both
    forms agree every tick while the players bump along the boxes."""
    from test_game_support import box_toml, guard_toml, toml_level

    from umbra.game.world.compiled.tables import Walls

    boxes = "".join(box_toml(f"b{i}", (2.0 + i, 0.0, 1.2), (2.4 + i, 1.0, 1.5)) for i in range(16))
    level = toml_level(tmp_path, boxes + guard_toml([(18.0, 0.6), (19.0, 0.6)], speed=0.5),
                       world=(20.0, 1.5), start=(1.0, 0.6), exit_=((19.0, 0.1), (19.9, 1.4)))
    A = Arena.from_level(level)
    walls = Walls(A)
    assert walls.grid and walls.shape.tolist() == [21, 2]
    B, ticks = 2, 150
    inputs = held_inputs(B, ticks, seed=5)
    inputs[:, :, 0] = np.abs(inputs[:, :, 0])              # east, and north or south
    a = b = new_batch(A, range(B))
    for t in range(ticks):
        a = ref(a, inputs[t])
        b = step_batch(b, inputs[t])
        assert_same(a, b, f"corridor tick {t}")
    assert (a.player_pos[:, 0] > 3.0).all()                 # walked past boxes
    assert (a.player_pos[:, 1] > 0.6).any()                 # and up against them


def test_the_close_range_rule_reaches_a_close_radius_beyond_the_view_distance(tmp_path):
    """With close_radius (0.75 m) above view_distance (0.5 m) a guard still perceives a
    player in the dark exactly close_radius away on the floor, in both forms; a hair
    farther it does not. (A mutation run found the compiled step's reach margin
    untested: one narrower than the larger of the two distances missed this player.)"""
    from test_game_support import guard_toml, toml_level

    from umbra.game.world.guards import SUSPICIOUS

    level = toml_level(tmp_path, guard_toml([(5.0, 5.0), (4.0, 5.0)], speed=0.5),
                       start=(1.0, 9.0), tuning="view_distance = 0.5\nclose_radius = 0.75\n")
    A = Arena.from_level(level)
    for px, perceived in ((5.75, True), (np.nextafter(5.75, 6.0), False)):
        b = new_batch(A, [0])
        # Guard 0 standing suspicious at (5, 5), facing away (-x), looking at its own feet.
        b = dataclasses.replace(
            b, player_pos=np.array([[px, 5.0]]), guard_pos=np.array([[[5.0, 5.0]]]),
            guard_heading=np.array([[np.pi]]), guard_state=np.array([[SUSPICIOUS]], np.int8),
            guard_pause=np.array([[5.0]]), guard_target=np.array([[[5.0, 5.0]]]),
            guard_timer=np.zeros((1, 1)), guard_searching=np.zeros((1, 1), bool))
        a, c = ref(b, np.zeros((1, 4))), step_batch(b, np.zeros((1, 4)))
        assert_same(a, c, f"player at x = {px!r}")
        assert a.guard_pos[0, 0].tolist() == [5.0, 5.0] and a.player_pos[0].tolist() == [px, 5.0]
        assert bool(a.guard_meter[0, 0] > b.guard_meter[0, 0]) is perceived, px


def test_the_two_forms_agree_when_worlds_end_and_on_a_subset():
    # Warehouse with held sprints: some worlds are caught while others play on; a
    # mask steps only some worlds (the others must come back untouched).
    A = arena("warehouse")
    B, ticks = 6, 420
    inputs = held_inputs(B, ticks, seed=12)
    active = np.arange(B) % 3 != 0
    a = b = new_batch(A, range(100, 100 + B))
    for t in range(ticks):
        a = ref(a, inputs[t], active=active)
        b = step_batch(b, inputs[t], active=active)
        assert_same(a, b, f"tick {t}")
    assert (a.frame[~active] == 0).all()
    assert (a.status[active] != PLAYING).any() and (a.status[active] == PLAYING).any()


@pytest.mark.parametrize("dt", [1 / 30, 2.11, 2.5])
def test_the_two_forms_agree_for_other_step_lengths(dt):
    # dt = 2.5 s makes a sprint (4.5 m/s) longer than the substep cap (64 half radii =
    # 9.6 m): the shortened move. dt = 2.11 s makes it 9.495 m, 64 substeps that must not
    # be lengthened to the cap (a mutation run found the test of the length dropped).
    A = arena("stress")
    inputs = held_inputs(4, 40, seed=3)
    inputs[:, 0, 2:] = (1.0, 0.0)   # world 0 sprints throughout
    a = b = new_batch(A, range(4))
    for t in range(len(inputs)):
        a = ref(a, inputs[t], dt=dt)
        b = step_batch(b, inputs[t], dt=dt)
        assert_same(a, b, f"dt {dt} tick {t}")


def test_the_two_forms_agree_pushing_a_player_out_of_a_box():
    # A centre inside a floor rectangle leaves by the nearest side: the branch the
    # usual moves never reach.
    A = arena("warehouse")
    lo, hi = A.rect_min[0], A.rect_max[0]
    inside = np.array([lo + 0.3 * (hi - lo), lo + 0.6 * (hi - lo), (lo + hi) / 2])
    start = dataclasses.replace(new_batch(A, range(3)), player_pos=inside)
    a = ref(start, np.zeros((3, 4)))
    b = step_batch(start, np.zeros((3, 4)))
    assert_same(a, b, "push out")
    # ... and it really left the rectangle (by at least the player's radius).
    r = A.tuning.player_radius
    out = (a.player_pos < lo - r + 1e-9) | (a.player_pos > hi + r - 1e-9)
    assert out.any(axis=1).all()


def test_policies_play_the_same_episodes_in_both_forms(monkeypatch):
    monkeypatch.setattr(planner, "plan_escape",
                        functools.partial(planner.plan_escape, max_expansions=30))
    A = arena("tutorial")
    policies = ["planner", "rush", "idle", "random", "random"]
    runs = {}
    for form in STEPS:
        monkeypatch.setattr(update, "STEP", form)
        runs[form] = run_batch(A, policies, range(len(policies)), max_seconds=6.0,
                               record_inputs=True)
    assert runs["compiled"] == runs["reference"]
    for x, y in zip(runs["compiled"], runs["reference"]):
        np.testing.assert_array_equal(x.inputs, y.inputs)


def test_an_unknown_form_of_the_step_is_refused_by_name():
    b = new_batch(arena("tutorial"), [0])
    with pytest.raises(ValueError, match="compiled, reference.*'gpu'"):
        step_batch(b, None, form="gpu")


@pytest.mark.parametrize("name", ["warehouse", "stress"])
def test_the_observation_holds_the_worlds_numbers(name):
    # The Gymnasium observation (one compiled kernel) against the world's own numbers:
    # the player's and guards' rows exactly (float64 rounded to float32), the patch's
    # occupancy from the static raster, and its light: the static lamps' raster plus
    # every guard's carried beam (Spotlight objects of the reference, unoccluded) at
    # each cell centre. stress has 16 guards.
    from umbra.engine.cone import exposure
    from umbra.game.rl.observe import LIGHT_HEIGHT, observer_of
    from umbra.game.world.lights import level_lights

    A = arena(name)
    b = new_batch(A, range(6))
    for row in held_inputs(6, 90, seed=2):
        b = step_batch(b, row)
    O = observer_of(A)
    obs = O.observe(b)
    f32 = np.float32
    np.testing.assert_array_equal(obs["player"],
                                  np.concatenate([b.player_pos, b.player_vel], 1).astype(f32))
    g = obs["guards"]
    np.testing.assert_array_equal(g[..., :2], (b.guard_pos - b.player_pos[:, None]).astype(f32))
    np.testing.assert_array_equal(g[..., 2], np.cos(b.guard_heading).astype(f32))
    np.testing.assert_array_equal(g[..., 3], np.sin(b.guard_heading).astype(f32))
    np.testing.assert_array_equal(g[..., 4], b.guard_state.astype(f32))
    np.testing.assert_array_equal(g[..., 5], (b.guard_meter / A.tuning.alert_at).astype(f32))
    np.testing.assert_array_equal(obs["exposure"][:, 0], b.exposure.astype(f32))
    centre = (np.asarray(A.level.exit_min, float) + np.asarray(A.level.exit_max, float)) / 2
    np.testing.assert_array_equal(obs["exit"], (centre - b.player_pos).astype(f32))
    h, N = O.patch // 2, O.patch
    for i, w in enumerate(b.worlds()):
        ij = np.clip(np.floor((w.player_pos - O.lo) / O.cell).astype(int), 0, np.array(O.shape) - 1)
        rows, cols = ij[1] + h + O.dz, ij[0] + h + O.dx
        np.testing.assert_array_equal(obs["patch"][i, 0], O.occ[rows, cols])
        centres = O.lo + (np.stack([cols, rows], -1) - h + 0.5) * O.cell
        pts = np.column_stack([centres[..., 0].ravel(), np.full(N * N, LIGHT_HEIGHT),
                               centres[..., 1].ravel()])
        beams = level_lights(A.level, w.guard_pos, w.guard_heading, w.time, w.guard_yaw)
        beam = sum(exposure(l, pts) for l in beams[len(A.level.lamps):]).reshape(N, N)
        want = O.light[rows, cols].astype(float) + beam
        np.testing.assert_allclose(obs["patch"][i, 1], want, rtol=1e-6, atol=1e-6)
    # Some beam does reach a patch: its light is above the brightest static lamp light.
    if name == "warehouse":
        assert (obs["patch"][:, 1] > O.light.max() + 1e-6).any()


def test_kernel_constants_are_the_games():
    # The kernels compare against their own copies (numba freezes globals into its disk
    # cache, which only notices edits to the kernels' own files).
    from umbra.game.world import guards, player
    from umbra.game.world.compiled import common

    assert (common.PATROL, common.SUSPICIOUS, common.ALERT, common.RETURNING) == \
        (guards.PATROL, guards.SUSPICIOUS, guards.ALERT, guards.RETURNING)
    assert (common.STANCE_WALK, common.STANCE_SNEAK, common.STANCE_SPRINT) == \
        (player.STANCE_WALK, player.STANCE_SNEAK, player.STANCE_SPRINT)


def test_the_kernels_angle_wrap_and_modulo_are_the_games_at_the_edges():
    # common.mod_ skips the modulo where its argument is already in range: the same bits
    # as Python's % and the game's wrap_angle everywhere, signed zeros and ends included.
    from umbra.game.world import guards
    from umbra.game.world.compiled import common

    pi = np.pi
    edges = [0.0, -0.0, pi, -pi, 2 * pi, -2 * pi, np.nextafter(pi, 0), np.nextafter(-pi, 0),
             np.nextafter(pi, 4), np.nextafter(-pi, -4), 1e-300, -1e-300, 3 * pi, -7.5, 40.0,
             np.inf, -np.inf, np.nan]
    rng = np.random.default_rng(0)
    for a in edges + list(rng.uniform(-20, 20, 200)):
        with np.errstate(invalid="ignore"):     # +-inf: NaN in both
            got, want = common.wrap_(a), guards.wrap_angle(np.float64(a))
        assert np.array([got]).tobytes() == np.array([want], float).tobytes(), a
    for y in (2 * pi, 1.0, 37.25):
        for x in edges + [y, np.nextafter(y, 0), -y] + list(rng.uniform(-3 * y, 3 * y, 100)):
            assert np.array([common.mod_(x, y)]).tobytes() == np.array([x % y]).tobytes(), (x, y)


def _meters(rng, T, shape) -> np.ndarray:
    """Meters anywhere below the alert mark, with some exactly +0.0, -0.0 (a clip keeps
    the sign, as numpy's does) or at the suspicious mark."""
    m = rng.uniform(0, T.alert_at, shape)
    pick = rng.random(shape)
    m[pick < 0.05] = 0.0
    m[(pick >= 0.05) & (pick < 0.10)] = -0.0
    m[(pick >= 0.10) & (pick < 0.15)] = T.suspicious_at
    return m


def random_states(A: Arena, B: int, seed: int, region=None) -> WorldBatch:
    """B worlds in random states: any guard state, meter, pause, timer, sweep and pose,
    players anywhere (inside boxes too) or placed in front of a guard at a distance up
    to past its view distance (the cone, range and close-range thresholds); time random
    (the sweeps' phase). Paths empty (a search starts from a path search). ``region``
    ((2,), (2,)) limits the poses to part of the world (default: all of it)."""
    rng = np.random.default_rng(seed)
    T, G = A.tuning, A.n_guards
    lo, hi = np.asarray(A.level.world_min, float), np.asarray(A.level.world_max, float)
    if region is not None:
        lo, hi = np.maximum(lo, region[0]), np.minimum(hi, region[1])
    b = new_batch(A, range(B))
    gpos = rng.uniform(lo, hi, (B, G, 2))
    heading = rng.uniform(-np.pi, np.pi, (B, G))
    ppos = rng.uniform(lo + 0.3, hi - 0.3, (B, 2))
    half = np.arange(B) % 2 == 1
    g = rng.integers(0, G, B)
    d = rng.uniform(0.0, 1.1 * max(T.view_distance, T.close_radius), B)
    a = heading[np.arange(B), g] + rng.normal(0.0, 0.3, B)
    front = gpos[np.arange(B), g] + d[:, None] * np.column_stack([np.cos(a), np.sin(a)])
    ppos[half] = np.clip(front[half], lo + 0.3, hi - 0.3)
    return dataclasses.replace(
        b, time=rng.uniform(0, 100, B), player_pos=ppos, guard_pos=gpos, guard_heading=heading,
        guard_progress=rng.uniform(0, 50, (B, G)),
        # Alert rarely: with many guards, one alert guard would end nearly every world.
        guard_state=rng.choice(4, (B, G), p=[0.4, 0.3, 0.1, 0.2]).astype(np.int8),
        guard_meter=_meters(rng, T, (B, G)),
        # Mostly standing: a guard that walks with no path searches one (A*, slow).
        guard_pause=np.where(rng.random((B, G)) < 0.1, 0.0, rng.uniform(0.1, 2, (B, G))),
        guard_timer=rng.uniform(0, 1.1 * T.search_time, (B, G)),
        guard_sweep=rng.uniform(0, 1, (B, G)),
        guard_searching=rng.random((B, G)) < 0.5,
        guard_target=rng.uniform(lo, hi, (B, G, 2)))


# Short sight and a wide touch range, so that the view-distance and close-range
# thresholds fall inside the guards' beams.
SHORT = dict(view_distance=4.0, close_radius=2.0, noise_radius=3.0, search_time=1.0)


def tuned(A: Arena, **tuning) -> Arena:
    """``A`` with some tuning values replaced (``A`` itself, and its cached tables, when none
    are)."""
    if not tuning:
        return A
    return Arena(**{**A.__dict__, "tuning": dataclasses.replace(A.tuning, **tuning)})


def agree_for_three_steps(start: WorldBatch, seed: int, where: str) -> WorldBatch:
    """Step ``start`` three times in both forms under random moves and buttons,
    comparing every field's bytes after each step; returns the reference's end."""
    B = len(start)
    rng = np.random.default_rng(seed)
    moves = rng.uniform(-1.2, 1.2, (3, B, 2))
    a = b = start
    for t in range(3):
        row = np.concatenate([moves[t], rng.random((B, 2)) < 0.4], axis=1)
        a = ref(a, row)
        b = step_batch(b, row)
        assert_same(a, b, f"{where} step {t}")
    return a


@pytest.mark.parametrize("name,tuning", [("warehouse", None), ("warehouse", SHORT),
                                         ("courtyard", None), ("stress", SHORT)])
def test_the_two_forms_agree_from_random_states(name, tuning):
    # Trajectories visit a small part of the state space; random states reach the
    # thresholds (view distance, close range, meters at their marks, timers running out,
    # players inside boxes) in every combination. Three steps each, every field's bytes.
    A = tuned(arena(name), **(tuning or {}))
    B = (1200 if A.n_guards < 8 else 640) // A.n_guards
    a = agree_for_three_steps(random_states(A, B, seed=len(name) + len(tuning or ())), 5,
                              f"{name} {tuning}")
    # The states did reach what they are for: perception, close range, noise, all four
    # outcomes of the state machine, caught and still playing.
    assert a.guard_sees.any() and a.guard_heard.any()
    assert set(np.unique(a.guard_state)) == {0, 1, 2, 3}
    assert (a.status == PLAYING).any() and (a.status != PLAYING).any()


@pytest.mark.parametrize("form", STEPS)
def test_the_exit_zone_is_closed_on_every_edge(form):
    # A player standing exactly on an edge of the exit rectangle has escaped; one float
    # step outside it has not. Warehouse's exit is clear of walls and of the world's edge.
    A = arena("warehouse")
    lo, hi = np.asarray(A.level.exit_min, float), np.asarray(A.level.exit_max, float)
    mid = (lo + hi) / 2
    on = np.array([[lo[0], mid[1]], [hi[0], mid[1]], [mid[0], lo[1]], [mid[0], hi[1]]])
    off = on.copy()
    off[0, 0], off[1, 0] = np.nextafter(lo[0], -np.inf), np.nextafter(hi[0], np.inf)
    off[2, 1], off[3, 1] = np.nextafter(lo[1], -np.inf), np.nextafter(hi[1], np.inf)
    start = new_batch(A, range(8))
    b = step_batch(dataclasses.replace(start, player_pos=np.concatenate([on, off])),
                   np.zeros((8, 4)), form=form)
    np.testing.assert_array_equal(b.player_pos, np.concatenate([on, off]))   # nobody moved
    assert list(b.status) == [2] * 4 + [0] * 4


@pytest.mark.parametrize("see_threshold", [None, 0.0])
def test_the_two_forms_agree_where_the_statue_casts_the_shadow(monkeypatch, see_threshold):
    # Courtyard: a guard north of the statue looks south at players standing behind it.
    # The statue (a mesh) must block both the guard's beam on the player and its line
    # of sight, in both forms alike (the compiled glue's mesh hooks). With a seeing threshold
    # of 0 the ambient light alone is enough to be seen, so the line of sight decides.
    from umbra.game.world.guards import SUSPICIOUS

    A = arena("courtyard")
    if see_threshold is not None:
        A = tuned(A, see_threshold=see_threshold)
    xs = np.linspace(13.5, 16.5, 8)
    ppos = np.array([[x, z] for z in (8.4, 9.2) for x in xs])
    B = len(ppos)
    start = new_batch(A, range(B))
    gpos = start.guard_pos.copy()
    gpos[:, 0] = (15.0, 14.0)
    state, pause = start.guard_state.copy(), start.guard_pause.copy()
    state[:, 0], pause[:, 0] = SUSPICIOUS, 1.0       # stands, facing its target
    target = start.guard_target.copy()
    target[:, 0] = ppos
    heading = start.guard_heading.copy()
    heading[:, 0] = np.arctan2(ppos[:, 1] - 14.0, ppos[:, 0] - 15.0)
    start = dataclasses.replace(start, player_pos=ppos, guard_pos=gpos, guard_state=state,
                                guard_pause=pause, guard_target=target, guard_heading=heading)
    blocked = []
    real = A.occluders.mesh_blocks

    def spy(a, b):
        out = real(a, b)
        blocked.append(int(out.sum()))
        return out

    monkeypatch.setattr(A.occluders, "mesh_blocks", spy)
    a = ref(start, np.zeros((B, 4)))
    n_ref = sum(blocked)
    b = step_batch(start, np.zeros((B, 4)))
    assert_same(a, b, "statue")
    # The mesh blocked segments in both (the reference tests every segment, the
    # compiled glue only those boxes and bodies leave clear and that matter).
    assert n_ref > 0 and sum(blocked) > n_ref
    # Players the statue hides are not seen by that guard; ones beside it are.
    assert not a.guard_sees[:, 0].all() and a.guard_sees[:, 0].any()


@pytest.mark.parametrize("form", STEPS)
def test_sprint_and_sneak_are_held_above_one_half(form):
    # The input columns are buttons read as held when > 0.5: exactly 0.5 walks.
    from umbra.game.world.player import STANCE_SNEAK, STANCE_SPRINT, STANCE_WALK

    A = arena("tutorial")
    up = np.nextafter(0.5, 1.0)
    rows = np.array([[1, 0, 0.5, 0], [1, 0, up, 0], [1, 0, 0, 0.5], [1, 0, 0, up]], float)
    b = step_batch(new_batch(A, range(4)), rows, form=form)
    assert list(b.player_stance) == [STANCE_WALK, STANCE_SPRINT, STANCE_WALK, STANCE_SNEAK]
    T = A.tuning
    speeds = np.hypot(b.player_vel[:, 0], b.player_vel[:, 1])
    np.testing.assert_allclose(speeds, [T.walk_speed, T.sprint_speed, T.walk_speed, T.sneak_speed])


@pytest.mark.parametrize("form", STEPS)
def test_a_meter_reaching_exactly_suspicious_at_makes_the_guard_suspicious(form, monkeypatch):
    # Warehouse, the player 3 m in front of a patrolling guard: it perceives her. Its
    # meter is set so that this step's fill lands exactly on suspicious_at, which is
    # enough (>=) to become suspicious; one ulp below is not.
    from umbra.game.world.guards import PATROL, SUSPICIOUS

    monkeypatch.setattr(update, "STEP", form)
    A = arena("warehouse")
    T = A.tuning
    b0 = new_batch(A, [0])
    g = 0
    h = b0.guard_heading[0, g]
    ppos = b0.guard_pos[0, g] + 3.0 * np.array([np.cos(h), np.sin(h)])
    start = dataclasses.replace(b0, player_pos=ppos[None])
    first = step_batch(start, np.zeros((1, 4)))
    assert first.guard_sees[0, g] and first.guard_state[0, g] == PATROL
    fill = first.guard_meter[0, g]                     # 0 + rate * dt: this step's fill
    assert 0 < fill < T.suspicious_at
    m0 = T.suspicious_at - fill
    while m0 + fill < T.suspicious_at:
        m0 = np.nextafter(m0, 1.0)
    while m0 + fill > T.suspicious_at:
        m0 = np.nextafter(m0, 0.0)
    assert m0 + fill == T.suspicious_at
    for meter, state in ((m0, SUSPICIOUS), (np.nextafter(m0, 0.0), PATROL)):
        gm = start.guard_meter.copy()
        gm[0, g] = meter
        b = step_batch(dataclasses.replace(start, guard_meter=gm), np.zeros((1, 4)))
        assert b.guard_state[0, g] == state, (meter, b.guard_meter[0, g])


def test_rollout_batch_stops_once_no_world_plays():
    from umbra.game.world.update import rollout_batch

    A = arena("warehouse")
    lo, hi = np.asarray(A.level.exit_min, float), np.asarray(A.level.exit_max, float)
    b = new_batch(A, range(2))
    inputs = np.zeros((10, 2, 4))
    assert len(rollout_batch(b, inputs)) == 10                # both play on
    at_exit = dataclasses.replace(b, player_pos=np.array([(lo + hi) / 2, (lo + hi) / 2]))
    out = rollout_batch(at_exit, inputs)
    assert len(out) == 1 and (out[0].status == 2).all()      # both escaped at once


# -- levels built for the kernels' grids ------------------------------------------------
# No enclosing walls: sight lines and beams start outside the boxes' extent (the box
# grid's clamped cell ranges). 270 m wide: the player's collision grid has cells of
# 270 / 256 m, not 1 m (a cell lookup that multiplied by the cell size would pass on
# every shipped level). The crates of the first column and row are thin and close to
# the world's low edges, so only the grid's first column (row) lists them.
_CRATES = "".join(
    f"""
[[box]]
name = "crate-{i}-{j}"
min = [{x0}, 0.0, {z0}]
max = [{x0 + 0.4 if i == 0 else x0 + 0.6:.1f}, 1.2, {z0 + 0.4 if j == 0 else z0 + 0.6:.1f}]
"""
    for i, x0 in enumerate([0.2, 5.0, 10.0, 15.0, 20.0, 25.0])
    for j, z0 in enumerate([0.2, 3.2, 6.2, 9.2]))

OPEN_FIELD = """
[level]
name = "Open field"
ambient = 0.08
[world]
min = [0.0, 0.0]
max = [270.0, 12.0]
[player]
start = [36.0, 6.0]
[exit]
min = [260.0, 4.0]
max = [268.0, 8.0]
[[lamp]]
name = "middle"
position = [12.5, 2.9, 5.0]
direction = [0.0, -1.0, 0.0]
range = 5.0
outer_angle = 35.0
intensity = 6.0
[[lamp]]
name = "outside"
position = [30.0, 2.9, 11.5]
direction = [-1.0, -1.0, 0.0]
range = 8.0
outer_angle = 35.0
intensity = 6.0
[[guard]]
name = "north"
patrol = [[2.5, 11.2], [28.0, 11.2]]
[[guard]]
name = "east"
patrol = [[28.0, 2.0], [28.0, 10.0]]
[[guard]]
name = "lane"
patrol = [[3.0, 1.8], [24.0, 1.8]]
""" + _CRATES

ONE_BOX = """
[level]
name = "One box"
ambient = 0.08
[world]
min = [0.0, 0.0]
max = [20.0, 12.0]
[player]
start = [2.0, 6.0]
[exit]
min = [18.0, 5.0]
max = [19.5, 7.0]
[[box]]
name = "pillar"
min = [8.0, 0.0, 5.0]
max = [10.0, 2.0, 7.0]
[[lamp]]
name = "over"
position = [11.5, 2.9, 6.0]
direction = [-0.5, -1.0, 0.0]
range = 6.0
outer_angle = 35.0
intensity = 6.0
[[guard]]
name = "round"
patrol = [[6.0, 3.0], [12.0, 3.0], [12.0, 9.0], [6.0, 9.0]]
mode = "loop"
[[guard]]
name = "far"
patrol = [[15.0, 2.0], [15.0, 10.0]]
[[guard]]
name = "short"                     # a patrol segment under 1 m: where along it is a guard?
patrol = [[3.0, 10.0], [3.8, 10.0], [3.8, 8.0]]
"""


@functools.lru_cache(maxsize=None)
def built(text: str) -> Arena:
    from umbra.game.level import load_level_text

    return Arena.from_level(load_level_text(text, "built.toml"))


def test_the_built_levels_use_the_grids_they_are_for():
    from umbra.game.world.compiled.tables import kernels_of, walls_of

    W = walls_of(built(OPEN_FIELD))
    assert W.grid and W.cell > 1.0
    # A first-column crate is listed in the first cell column only (and a first-row
    # one in the first row only): a lookup clamped to the wrong cell misses it.
    nx = W.shape[0]
    cx, cz = W.cell_of((W.rmin[1] + W.rmax[1]) / 2)    # crate-0-1: first column, second row
    assert cx == 0 and 1 in W.table[cz * nx] and 1 not in W.table[cz * nx + 1]
    cx, cz = W.cell_of((W.rmin[4] + W.rmax[4]) / 2)    # crate-1-0: second column, first row
    assert cz == 0 and 4 in W.table[cx] and 4 not in W.table[nx + cx]
    K = kernels_of(built(OPEN_FIELD))
    for grid in (K.box_grid, K.solid_grid):
        assert not grid.dense and (grid.origin > 0.0).all()
    assert len(built(ONE_BOX).level.boxes) == 1


@pytest.mark.parametrize("text,tuning", [(OPEN_FIELD, None), (OPEN_FIELD, SHORT),
                                         (ONE_BOX, None), (ONE_BOX, SHORT)],
                         ids=["open", "open-short", "one-box", "one-box-short"])
def test_the_two_forms_agree_on_levels_built_for_the_grids(text, tuning):
    A = tuned(built(text), **(tuning or {}))
    region = (np.zeros(2), np.array([32.0, 12.0]))
    a = agree_for_three_steps(random_states(A, 200, seed=7 + len(tuning or ()), region=region),
                              9, f"{A.level.name} {tuning}")
    assert a.guard_sees.any() and (~a.guard_sees).any()
    assert (a.status == PLAYING).any() and (a.status != PLAYING).any()


def test_a_player_walking_into_a_crate_by_the_world_edge_stops_at_it():
    # Players a little off the first column's and first row's crates walk into them:
    # they stop one radius from the crate, and the two forms agree every tick.
    A = built(OPEN_FIELD)
    r = A.tuning.player_radius
    lo, hi = A.rect_min, A.rect_max
    k = [i for i in range(len(lo)) if lo[i, 0] < 1.0 or lo[i, 1] < 1.0]
    assert len(k) >= 6
    # From the +x side moving -x for first-column crates, from +z moving -z for the
    # first row's (the corner crate both ways); the face each one stops at.
    start, move, axis, face = [], [], [], []
    for i in k:
        mid = (lo[i] + hi[i]) / 2
        for ax in (0, 1):
            if lo[i, ax] < 1.0:
                p = mid.copy()
                p[ax] = hi[i, ax] + r + 0.2
                start.append(p), move.append(-np.eye(2)[ax]), axis.append(ax), face.append(hi[i, ax])
    start, move, axis = np.array(start), np.array(move), np.array(axis)
    B = len(start)
    a = b = dataclasses.replace(new_batch(A, range(B)), player_pos=start)
    inputs = np.concatenate([move, np.zeros((B, 2))], axis=1)
    for t in range(30):    # 1 s at walking speed: far more than the 0.2 m gap
        a = ref(a, inputs)
        b = step_batch(b, inputs)
        assert_same(a, b, f"tick {t}")
    np.testing.assert_allclose(a.player_pos[np.arange(B), axis], np.array(face) + r, atol=1e-9)


@pytest.mark.parametrize("form", STEPS)
def test_a_searching_guard_is_at_its_target_within_three_quarters_of_a_metre(form):
    # A suspicious guard done pausing with no path: within 0.75 m of its target it is
    # there (searching: it wanders to a spot around the target); farther, it walks to
    # the target itself (the path ends there).
    from umbra.game.world.guards import SUSPICIOUS

    A = arena("warehouse")
    d = np.array([0.5, 0.74, 0.76, 1.0, 1.4])
    B = len(d)
    start = new_batch(A, range(B))
    pos = start.guard_pos[:, 0]
    toward = A.routes.points[0, 1] - pos[0]
    toward /= np.hypot(*toward)
    target = start.guard_target.copy()
    target[:, 0] = pos + d[:, None] * toward
    state, pause = start.guard_state.copy(), start.guard_pause.copy()
    state[:, 0], pause[:, 0] = SUSPICIOUS, 0.0
    start = dataclasses.replace(start, guard_state=state, guard_pause=pause,
                                guard_target=target, guard_timer=np.zeros_like(pause))
    b = step_batch(start, np.zeros((B, 4)), form=form)
    assert not b.guard_sees[:, 0].any() and not b.guard_heard[:, 0].any()
    got = np.hypot(*(target[:, 0] - pos).T)
    np.testing.assert_array_equal(b.guard_searching[:, 0], got <= 0.75)
    far = got > 0.75
    assert (b.path_len[:, 0] > 0).all()
    ends = b.path_pts[np.arange(B), 0, b.path_len[:, 0] - 1]
    np.testing.assert_allclose(ends[far], target[far, 0], atol=1e-9)


def test_the_view_cone_does_not_depend_on_the_length_of_the_lights_axis(monkeypatch):
    # The sight kernel normalises the axis it is given (as the reference does): the same
    # states with every axis four times as long (exact in floating point) give the same
    # bits, where an unnormalised axis would widen the view cone.
    from umbra.game.world.compiled import sight as jit_sight

    A = arena("warehouse")
    A = tuned(A, **SHORT)
    start = random_states(A, 600, seed=21)
    row = np.zeros((600, 4))
    a = step_batch(start, row)
    real = jit_sight.look

    def longer(playing, gpos, ppos, points, ept, apex, axis, *rest):
        return real(playing, gpos, ppos, points, ept, apex, 4.0 * axis, *rest)

    monkeypatch.setattr(jit_sight, "look", longer)
    b = step_batch(start, row)
    assert_same(a, b, "axis x4")
    assert a.guard_sees.any() and (~a.guard_sees).any()


@pytest.mark.parametrize("form", STEPS)
def test_a_sprint_at_exactly_half_the_walking_speed_makes_no_noise(form):
    # Noise needs a sprint faster than half the walking speed. With dyadic numbers the
    # step is exact: walk 2 m/s, sprint 4 m/s, dt 0.25 s, a quarter stick: 1 m/s, moved
    # 0.25 m in two exact substeps, a velocity of exactly 1.0 = half the walking speed.
    # A little more stick (0.251) makes noise.
    A = arena("warehouse")
    A = tuned(A, walk_speed=2.0, sprint_speed=4.0)
    start = new_batch(A, range(2))
    start = dataclasses.replace(start, player_pos=np.array([[3.0, 5.0], [3.0, 5.0]]))
    stick = np.array([0.25, 0.251])
    inputs = np.column_stack([stick, np.zeros(2), np.ones(2), np.zeros(2)])
    b = step_batch(start, inputs, dt=0.25, form=form)
    np.testing.assert_array_equal(b.player_pos[0], [3.25, 5.0])   # free floor: moved exactly
    assert b.player_vel[0, 0] == 1.0 == 0.5 * A.tuning.walk_speed
    assert list(b.player_noise) == [False, True]


def test_the_kernels_slab_test_agrees_with_numpys_where_a_segment_ends_at_a_face():
    # Segments from far away (up to the world's 500 m) that end within a few float steps
    # of a box's face, inside or outside it: where the entry parameter rounds to exactly
    # 1 the segment does not enter, in both slab tests (a far clamp above 1 would say it
    # does). The kernel's strict box prefilter must not change any answer either.
    from umbra.engine.broadphase import BoxGrid
    from umbra.engine.occlusion import first_entry
    from umbra.game.world.compiled import common as jit_common
    from umbra.game.world.compiled.tables import grid_tuple

    rng = np.random.default_rng(4)
    bmin = np.array([[0.5, 0.0, 0.5], [3.0, 0.0, -2.0], [-4.0, 1.0, 1.0]])
    bmax = np.array([[1.5, 2.0, 1.5], [3.5, 3.0, 6.0], [-3.0, 2.5, 4.0]])
    grid = grid_tuple(BoxGrid(bmin, bmax))
    N = 3000
    box = rng.integers(0, len(bmin), N)
    axis = rng.integers(0, 3, N)
    lo_face = rng.random(N) < 0.5
    # The end: on a face (a random point of it, nudged by -4..4 float steps along its normal).
    end = rng.uniform(bmin[box], bmax[box])
    face = np.where(lo_face, bmin[box, axis], bmax[box, axis])
    steps = rng.integers(-4, 5, N)
    nudged = face.copy()
    for k in range(N):       # test setup: a few float steps each
        for _ in range(abs(steps[k])):
            nudged[k] = np.nextafter(nudged[k], np.inf if steps[k] > 0 else -np.inf)
    end[np.arange(N), axis] = nudged
    # The start: far off on the outer side of that face (the segment comes in through it).
    out = np.where(lo_face, -1.0, 1.0)
    start = end + rng.uniform(-20.0, 20.0, (N, 3))
    start[np.arange(N), axis] = face + out * rng.uniform(5.0, 500.0, N)
    want = first_entry(start, end, bmin, bmax)
    got = np.array([jit_common.first_entry_(*start[k], *end[k], grid, True) for k in range(N)])
    np.testing.assert_array_equal(got, want)
    # Not vacuous: some segments enter, some stop short, and some entries round to u = 1.
    assert np.isfinite(want).any() and np.isinf(want).any()
    u = np.array([jit_common.enter_(*start[k], *end[k], *bmin[box[k]], *bmax[box[k]])[0]
                  for k in range(N)])
    assert (u == 1.0).any()


def test_the_kernels_box_grid_finds_the_boxes_of_its_first_and_last_cells():
    """The kernels' grid lookup scans every cell a segment's box covers, the grid's first
    and last rows and columns included: short segments inside the edge cells and long
    ones across the grid enter the same boxes as numpy's exact test says. (A semantic
    mutation run found the last cell's cap untested: capped one cell short, a segment
    inside the last column saw none of its boxes.)"""
    from umbra.engine.broadphase import DENSE_BELOW, BoxGrid
    from umbra.engine.occlusion import first_entry
    from umbra.game.world.compiled import common as jit_common
    from umbra.game.world.compiled.tables import grid_tuple

    rng = np.random.default_rng(7)
    n = DENSE_BELOW + 6
    bmin = np.column_stack([rng.uniform(0.0, 19.0, n), np.zeros(n), rng.uniform(0.0, 9.0, n)])
    bmax = bmin + np.column_stack([rng.uniform(0.3, 1.0, n), rng.uniform(1.0, 3.0, n),
                                   rng.uniform(0.3, 1.0, n)])
    # A box in each corner cell: the first one's and the last one's.
    bmin = np.vstack([bmin, [[0.0, 0.0, 0.0], [19.2, 0.0, 9.2]]])
    bmax = np.vstack([bmax, [[0.5, 3.0, 0.5], [20.0, 3.0, 10.0]]])
    g = BoxGrid(bmin, bmax)
    assert not g.dense
    grid = grid_tuple(g)
    lo, hi = bmin.min(axis=0), bmax.max(axis=0)
    last = g.origin + (np.asarray(g.shape) - 1) * g.cell     # the last cell's low corner
    assert (hi[[0, 2]] > last).all() and (lo[[0, 2]] == g.origin).all()
    # Segments inside the last cell (x and z) and inside the first, in the corner boxes,
    # and long ones anywhere.
    N = 500
    ins_last = rng.uniform([last[0], 0.2, last[1]], [hi[0], 2.8, hi[2]], (2, N, 3))
    ins_first = rng.uniform([0.0, 0.2, 0.0], [min(g.cell, 0.5), 2.8, min(g.cell, 0.5)], (2, N, 3))
    anywhere = rng.uniform(lo - 1.0, hi + 1.0, (2, N, 3))
    a, b = np.concatenate([ins_last, ins_first, anywhere], axis=1)
    want = first_entry(a, b, bmin, bmax)
    got = np.array([jit_common.first_entry_(*a[k], *b[k], grid, True) for k in range(len(a))])
    np.testing.assert_array_equal(got, want)
    # Not vacuous: the edge cells' segments start inside their corner box (u = 0), and
    # some long ones enter a box partway.
    assert (want[:2 * N] == 0.0).all()
    assert ((want[2 * N:] > 0) & np.isfinite(want[2 * N:])).any()


@pytest.mark.parametrize("form", STEPS)
def test_a_searching_guard_with_nowhere_to_go_looks_again_half_a_second_later(form):
    # Its target far off the floor (more than the path search's snap from any walkable
    # cell): no path to it. The guard searches (stands and looks) and tries again after
    # 0.5 s, with no path meanwhile.
    from umbra.game.world.guards import SUSPICIOUS

    A = arena("warehouse")
    start = new_batch(A, range(1))
    inside = np.asarray(A.level.world_min, float) - 20.0
    assert A.paths.path(start.guard_pos[0, 0], inside) is None
    state, pause, target = start.guard_state.copy(), start.guard_pause.copy(), start.guard_target.copy()
    state[0, 0], pause[0, 0], target[0, 0] = SUSPICIOUS, 0.0, inside
    start = dataclasses.replace(start, guard_state=state, guard_pause=pause, guard_target=target,
                                guard_timer=np.zeros_like(pause))
    b = step_batch(start, np.zeros((1, 4)), form=form)
    assert not b.guard_sees[0, 0]
    assert b.guard_pause[0, 0] == 0.5 and b.guard_searching[0, 0] and b.path_len[0, 0] == 0


# -- stage against stage ----------------------------------------------------------------
def _same_row(x, y, where):
    """A compiled row ``x`` and the reference's value ``y``: same dtype kind, same bytes."""
    x, y = np.asarray(x), np.asarray(y)
    assert x.shape == y.shape, (where, x.shape, y.shape)
    assert x.astype(y.dtype).tobytes() == y.tobytes(), (where, x, y)


@pytest.mark.parametrize("name,tuning", [("warehouse", SHORT), ("courtyard", None)])
def test_each_stage_of_the_two_forms_gives_the_same_bits(name, tuning):
    # From random states, each stage of the compiled step (B worlds) against the same
    # stage of the reference (one world): a rule changed in one form only is caught at
    # the stage that holds it.
    A = tuned(arena(name), **(tuning or {}))
    B = 240 // A.n_guards
    start = random_states(A, B, seed=3)
    rng = np.random.default_rng(8)
    rows = np.concatenate([rng.uniform(-1.2, 1.2, (B, 2)), rng.random((B, 2)) < 0.4], axis=1)
    dt, playing, time = update.DT, np.ones(B, bool), start.time + update.DT
    cm = compiled.move(start, rows, dt, playing)
    # What the move left (the events stage goes on editing the paths and generators).
    path_pts, path_len = cm.events.path_pts.copy(), cm.events.path_len.copy()
    states = cm.events.states()
    cl = compiled.lights(start, cm, time, dt, playing)
    cp = compiled.perceive(start, cm, cl, dt, playing)
    out = compiled.events(start, cm, cl, cp, time, dt, playing)
    worlds = []
    for i, w in enumerate(start.worlds()):
        m = reference.move(w, Inputs.from_array(rows[i]), dt)
        for f in ("player_pos", "player_vel", "player_stance", "player_noise", "guard_pos",
                  "guard_heading", "guard_progress", "guard_timer", "guard_pause", "guard_wp",
                  "guard_state", "guard_searching"):
            _same_row(getattr(cm, f)[i], getattr(m, f), f"move {f} world {i}")
        for g, p in enumerate(m.paths):
            _same_row(path_pts[i, g, :path_len[i, g]], p.reshape(-1, 2), f"move path {i} {g}")
        assert states[i] == m.rng.bit_generator.state, ("move rng", i)
        lit = reference.lights(w, m, w.time + dt, dt)
        P = len(lit.points)      # two points sneaking; the batch repeats the second
        for f in ("guard_sweep", "guard_yaw"):
            _same_row(getattr(cl, f)[i], getattr(lit, f), f"lights {f} world {i}")
        _same_row(cl.points[i, :P], lit.points, f"lights points world {i}")
        _same_row(cl.point_exposure[i, :P], lit.point_exposure, f"lights exposure world {i}")
        _same_row(cl.exposure[i], lit.point_exposure.max(), f"lights meter world {i}")
        sensed = reference.perceive(w, m, lit, dt)
        for f in ("guard_sees", "guard_heard", "guard_meter"):
            _same_row(getattr(cp, f)[i], getattr(sensed, f), f"perceive {f} world {i}")
        worlds.append(reference.events(w, m, lit, sensed, w.time + dt))
    assert_same(WorldBatch.stack(worlds), out, f"{name} events")
    # Each stage had something to do: guards moved and found paths at their paths'
    # ends, lights fell on players, guards perceived and heard, and states changed.
    assert (cm.guard_pos != start.guard_pos).any() and (path_len > 0).any()
    assert (cl.point_exposure > A.level.ambient).any()
    assert cp.guard_sees.any() and cp.guard_heard.any()
    assert (out.guard_state != cm.guard_state).any()

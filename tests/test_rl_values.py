"""What the Gymnasium observation holds and what each reward term pays, by value.

The backends' agreement (tests/test_gym_env.py, tests/test_step_backends.py) cannot see a
bug both share, or one in the glue around them: a guard row relative to the wrong body,
cos and sin swapped, the meter divided by the wrong threshold, the patch's rows and
columns transposed or shifted by a cell, the light channel sampled at the wrong
height, a stance mapped to the other input, a reward term read from the state before
the step (issue 19). Here every field is compared with numbers computed independently,
in a level whose world does not start at the origin and whose axes differ, on both
backends."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from umbra.engine.cone import exposure as cone_exposure
from umbra.engine.occlusion import lit_exposure
from umbra.game.level import load_level_text
from umbra.game.rl import Reward, UmbraEnv
from umbra.game.rl.observe import LIGHT_HEIGHT, action_rows, observer_of, rewards
from umbra.game.sim.episodes import load_arena
from umbra.game.world import update
from umbra.game.world.batch import CAUGHT, ESCAPED, PLAYING
from umbra.game.world.update import new_batch
from umbra.game.world.lights import guard_spotlight

LEVEL = """
[level]
name = "obs"
ambient = 0.05
[world]
min = [-3.0, 2.0]
max = [9.0, 10.0]
[player]
start = [-2.5, 2.6]
[exit]
min = [7.0, 8.0]
max = [8.5, 9.5]
[[box]]
name = "crate"
min = [-1.0, 0.0, 3.0]
max = [0.0, 1.0, 4.0]
[[lamp]]
name = "lamp"
position = [-1.5, 3.0, 3.0]
direction = [0.0, -1.0, 0.0]
outer_angle = 50.0
inner_angle = 30.0
range = 6.0
intensity = 8.0
[[guard]]
name = "g"
patrol = [[6.0, 7.0], [8.0, 7.0]]
"""

PATCH, CELL = 5, 1.0


@pytest.fixture(scope="module")
def arena(tmp_path_factory):
    return load_arena(load_level_text(LEVEL, tmp_path_factory.mktemp("obs") / "obs.toml"))


@pytest.fixture(params=["reference", "compiled"])
def backend(request, monkeypatch):
    monkeypatch.setattr(update, "STEP", request.param)
    return request.param


def _centres():
    # Player at (-2.5, 2.6): cell (0, 0) of the world's 1 m grid; the 5 x 5 patch's cell
    # centres run from x = -3 + (-2 + 0.5) and z = 2 + (-2 + 0.5), row = z, column = x.
    xs = -3.0 + (np.arange(-2, 3) + 0.5) * CELL
    zs = 2.0 + (np.arange(-2, 3) + 0.5) * CELL
    return np.meshgrid(xs, zs)                       # X[row, col], Z[row, col]


def test_player_guard_rows_and_meter_by_value(arena, backend):
    b = new_batch(arena, [3])
    b = dataclasses.replace(b, player_vel=np.array([[0.25, -0.75]]),
                            guard_pos=np.array([[[5.5, 6.25]]]), guard_heading=np.array([[0.4]]),
                            guard_state=np.array([[2]], b.guard_state.dtype),
                            guard_meter=np.array([[0.6]]))
    obs = observer_of(arena, PATCH, CELL).observe(b)
    np.testing.assert_array_equal(obs["player"][0], np.float32([-2.5, 2.6, 0.25, -0.75]))
    alert_at = arena.tuning.alert_at
    want = np.float32([5.5 + 2.5, 6.25 - 2.6, np.cos(0.4), np.sin(0.4), 2, 0.6 / alert_at])
    np.testing.assert_array_equal(obs["guards"][0, 0], want)
    assert alert_at != arena.tuning.suspicious_at           # the fraction's divisor is known
    np.testing.assert_array_equal(obs["exposure"][0], np.float32([b.exposure[0]]))
    assert obs["stance"].dtype == np.int64 and obs["stance"][0] == 0


def test_patch_occupancy_is_the_outside_and_the_boxes_row_z_column_x(arena, backend):
    b = new_batch(arena, [0])
    patch = observer_of(arena, PATCH, CELL).observe(b)["patch"][0]
    X, Z = _centres()
    outside = ~((X > -3.0) & (X < 9.0) & (Z > 2.0) & (Z < 10.0))
    crate = (X >= -1.0) & (X <= 0.0) & (Z >= 3.0) & (Z <= 4.0)
    np.testing.assert_array_equal(patch[0], (outside | crate).astype(np.float32))
    assert patch[0, 3, 4] == 1.0 and patch[0, 4, 3] == 0.0     # the crate at x -0.5, z 3.5


def test_patch_light_is_the_lamps_occluded_exposure_at_the_cell_centres(arena, backend):
    b = new_batch(arena, [0])
    # The guard faces away, far off: no beam reaches the patch.
    b = dataclasses.replace(b, guard_pos=np.array([[[8.0, 9.0]]]), guard_heading=np.array([[0.0]]),
                            guard_yaw=np.zeros((1, 1)))
    light = observer_of(arena, PATCH, CELL).observe(b)["patch"][0, 1]
    X, Z = _centres()
    pts = np.column_stack([X.ravel(), np.full(X.size, LIGHT_HEIGHT), Z.ravel()])
    want = lit_exposure(arena.occluders, [arena.level.lamps[0].light], pts).reshape(X.shape)
    inside = (X > -3.0) & (X < 9.0) & (Z > 2.0) & (Z < 10.0)
    np.testing.assert_allclose(light, np.where(inside, want, 0.0), rtol=1e-6, atol=1e-7)
    assert light[inside].max() > 0.5 and (light[~inside] == 0).all()


def test_patch_light_adds_a_guards_beam_unoccluded(arena, backend):
    b = new_batch(arena, [0])
    pos, heading = np.array([1.5, 4.5]), np.pi      # facing -x, towards the player's patch
    b = dataclasses.replace(b, guard_pos=pos[None, None], guard_heading=np.array([[heading]]),
                            guard_yaw=np.zeros((1, 1)))
    light = observer_of(arena, PATCH, CELL).observe(b)["patch"][0, 1]
    X, Z = _centres()
    pts = np.column_stack([X.ravel(), np.full(X.size, LIGHT_HEIGHT), Z.ravel()])
    from umbra.game.world.lights import level_solids

    spot = guard_spotlight(arena.level.guards[0].light, pos, heading, 0.0,
                           solids=level_solids(arena.level),
                           eye_height=arena.tuning.guard_eye_height)
    lamp = lit_exposure(arena.occluders, [arena.level.lamps[0].light], pts)
    beam = cone_exposure(spot, pts)
    inside = ((X > -3.0) & (X < 9.0) & (Z > 2.0) & (Z < 10.0)).ravel()
    want = np.where(inside, lamp, 0.0) + beam
    np.testing.assert_allclose(light.ravel(), want, rtol=1e-5, atol=1e-6)
    assert beam.max() > 0.1          # the beam reaches the patch (behind the crate too)


@pytest.mark.parametrize("stance, sprint, sneak", [(0, 0.0, 0.0), (1, 0.0, 1.0), (2, 1.0, 0.0)])
def test_an_action_stance_is_the_input_the_world_reads_and_the_stance_observed(arena, stance, sprint, sneak):
    rows = action_rows([[2.0, -0.5]], [stance])
    np.testing.assert_array_equal(rows, [[1.0, -0.5, sprint, sneak, 0.0]])   # use: not held
    env = UmbraEnv(arena, patch=PATCH, cell=CELL)
    env.reset(seed=0)
    obs, *_ = env.step({"move": np.float32([1.0, 0.0]), "stance": stance})
    assert obs["stance"] == stance
    speed = {0: arena.tuning.walk_speed, 1: arena.tuning.sneak_speed, 2: arena.tuning.sprint_speed}
    assert obs["player"][2] == pytest.approx(speed[stance], rel=1e-6) and obs["player"][3] == 0.0


# -- rewards: each term alone ---------------------------------------------------------
def _b(status, exposure):
    return SimpleNamespace(status=np.array(status), exposure=np.array(exposure, float))


BEFORE = _b([PLAYING, PLAYING, PLAYING, CAUGHT, PLAYING], [9.0, 9.0, 9.0, 9.0, 9.0])
AFTER = _b([PLAYING, ESCAPED, CAUGHT, CAUGHT, PLAYING], [0.5, 2.0, 4.0, 8.0, 1.0])
STEPPED = np.array([True, True, True, True, False])
DT = 0.25


@pytest.mark.parametrize("term, want", [
    ("time", [-0.3 * DT, -0.3 * DT, -0.3 * DT, 0.0, 0.0]),
    ("exposure", [-0.3 * 0.5 * DT, -0.3 * 2.0 * DT, -0.3 * 4.0 * DT, 0.0, 0.0]),
    ("escape", [0.0, -0.3, 0.0, 0.0, 0.0]),
    ("caught", [0.0, 0.0, -0.3, 0.0, 0.0]),
])
def test_each_reward_term_alone_pays_what_it_says(term, want):
    cfg = Reward(**{f.name: 0.0 for f in dataclasses.fields(Reward)} | {term: -0.3})
    np.testing.assert_allclose(rewards(BEFORE, AFTER, cfg, DT, STEPPED), want, rtol=0, atol=1e-15)


def test_the_default_rewards_add_every_term():
    cfg = Reward()
    assert (cfg.escape, cfg.caught, cfg.time, cfg.exposure) == (10.0, -10.0, -0.1, -1.0)
    r = rewards(BEFORE, AFTER, cfg, DT, STEPPED)
    base = [-0.1 * DT - e * DT for e in (0.5, 2.0, 4.0)]
    np.testing.assert_allclose(r, [base[0], base[1] + 10.0, base[2] - 10.0, 0.0, 0.0], atol=1e-15)


def test_env_step_reward_is_the_terms_of_the_world_after_the_step(arena):
    env = UmbraEnv(arena, reward={"time": -2.0, "exposure": -3.0, "escape": 5.0, "caught": -7.0})
    env.reset(seed=1)
    _, r, *_ = env.step({"move": np.float32([0.0, 1.0]), "stance": 0})
    e = float(env.batch.exposure[0])
    assert r == pytest.approx(-2.0 / 60 - 3.0 * e / 60, rel=1e-12)

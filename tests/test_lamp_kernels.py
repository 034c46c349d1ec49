"""Each lamp kernel (umbra.game.world.compiled.lamps) against its reference function
(umbra.game.world.lamps), from random states, byte for byte.

On the two switch levels (gallery, decoy), the 30-switch benchmark level
(``bench/make_stress_level.py --switches 30``) and the courtyard (its statue is a mesh:
the noticing kernel's mesh test in Python between its two kernels). A rule changed in
one form only is caught here at the function that holds it, before a whole step shows
it.
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path

import numpy as np
import pytest

from umbra.game.level import load_level, load_level_text
from umbra.game.world import lamps
from umbra.game.world.arena import Arena
from umbra.game.world.bodies import guard_bodies
from umbra.game.world.compiled import lamps as kernels
from umbra.game.world.compiled.tables import kernels_of
from umbra.game.world.guards import ALERT, PATROL, RETURNING, SUSPICIOUS
from umbra.paths import resolve_level

ROOT = Path(__file__).resolve().parents[1]
LEVELS = ("gallery", "decoy", "switches30", "courtyard")


@functools.lru_cache(maxsize=None)
def arena(name: str) -> Arena:
    if name == "switches30":
        sys.path.insert(0, str(ROOT / "bench"))
        from make_stress_level import generate

        return Arena.from_level(load_level_text(generate(switches=30),
                                                ROOT / "levels" / "switches30.toml"))
    return Arena.from_level(load_level(resolve_level(name)))


def same(x, y, where):
    x, y = np.asarray(x), np.asarray(y)
    assert x.shape == y.shape and x.dtype == y.dtype, (where, x.shape, y.shape, x.dtype, y.dtype)
    assert x.tobytes() == y.tobytes(), (where, x, y)


def lamp_states(A: Arena, B: int, rng):
    """Random lamp states, give-ups and claims (claims only by suspicious guards)."""
    L, G = len(A.level.lamps), A.n_guards
    state = rng.choice(4, (B, G), p=[0.4, 0.3, 0.1, 0.2]).astype(np.int8)
    claim = np.where((state == SUSPICIOUS) & (rng.random((B, G)) < 0.7),
                     rng.integers(-1, max(L, 1), (B, G)), lamps.NO_LAMP)
    return rng.random((B, L)) < 0.5, rng.random((B, L)) < 0.2, claim, state


def test_the_kernels_constants_are_the_reference_rules():
    assert kernels.NO_LAMP == lamps.NO_LAMP and kernels.BUSY_EPS == lamps.BUSY_EPS


@pytest.mark.parametrize("name", LEVELS[:3])
def test_use_switches_gives_the_references_bits(name):
    A = arena(name)
    T, level, tables = A.tuning, A.level, lamps.lamp_tables_of(A)
    B, dt = 400, 1 / 60
    rng = np.random.default_rng(len(name))
    on, abandoned, claim, _ = lamp_states(A, B, rng)
    pts = level.switch_points
    # Players by a switch (in reach or just out), at exactly use_radius, or anywhere.
    ppos = pts[rng.integers(0, len(pts), B)] + rng.uniform(-1.3, 1.3, (B, 2)) * T.use_radius
    ppos[::7] = pts[rng.integers(0, len(pts), len(ppos[::7]))] + [T.use_radius, 0.0]
    ppos[3::11] = rng.uniform(level.world_min, level.world_max, (len(ppos[3::11]), 2))
    busy = rng.choice([0.0, lamps.BUSY_EPS, 2 * lamps.BUSY_EPS, dt, 0.5 * dt, 0.3], B)
    use, held, playing = rng.random(B) < 0.7, rng.random(B) < 0.3, rng.random(B) < 0.9
    want = lamps.use_switches(level, on, abandoned, ppos, use, held, busy, dt, playing)
    got = kernels.use_switches(tables, T, on, abandoned, claim, ppos, use, held, busy, dt,
                               playing)
    for k, (x, y) in enumerate(zip(got[:5], want)):
        same(x, y, f"{name} result {k}")
    frozen, switched, off, wanted, claimed = got[5]
    assert frozen == want[4].any() and switched == want[3].any()
    assert off == (~want[0]).any()
    assert wanted == (~want[0] & level.lamps_on_at_start & ~want[1]).any()
    assert claimed == (claim >= 0).any()
    # not vacuous: switches worked both ways, players held still, presses out of reach
    assert (want[0] != on).any() and (want[0] & ~on).any() and (~want[0] & on).any()
    assert want[4].any() and (use & ~held & ~want[3]).any()


def test_use_switches_flags_are_all_false_when_nothing_can_happen():
    A = arena("gallery")
    tables = lamps.lamp_tables_of(A)
    B, L, G = 3, len(A.level.lamps), A.n_guards
    on = np.tile(A.level.lamps_on_at_start, (B, 1))
    flags = kernels.use_switches(tables, A.tuning, on, np.zeros((B, L), bool),
                                 np.full((B, G), lamps.NO_LAMP), np.zeros((B, 2)),
                                 np.zeros(B, bool), np.zeros(B, bool), np.zeros(B), 1 / 60,
                                 np.ones(B, bool))[5]
    assert flags == (False, False, bool((~on).any()), False, False)


@pytest.mark.parametrize("name", LEVELS[:3])
def test_heard_switch_gives_the_references_bits(name):
    A = arena(name)
    B, G, r = 300, A.n_guards, A.tuning.switch_noise
    rng = np.random.default_rng(3)
    ppos = rng.uniform(A.level.world_min, A.level.world_max, (B, 2))
    gpos = ppos[:, None] + rng.uniform(-1.5 * r, 1.5 * r, (B, G, 2))
    gpos[::5, 0] = ppos[::5] + [r, 0.0]            # exactly at the noise's edge
    gpos[1::5, 0] = ppos[1::5] + [0.6 * r, 0.8 * r]
    switched = rng.random(B) < 0.6
    want = lamps.heard_switch(gpos, ppos, switched, r)
    same(kernels.heard_switch(gpos, ppos, switched, r), want, name)
    assert want.any() and (~want & switched[:, None]).any()


def test_darken_zeroes_only_the_lamps_that_are_off():
    rng = np.random.default_rng(4)
    B, L, extra = 20, 5, 3
    on = rng.random((B, L)) < 0.5
    e = rng.random((B, L + extra, 3))
    want = e.copy()
    want[:, :L][~on] = 0.0
    kernels.darken(on, e)
    same(e, want, "darken")


@pytest.mark.parametrize("name", LEVELS[:3])
def test_release_and_claimable_give_the_references_bits(name):
    A = arena(name)
    tables = lamps.lamp_tables_of(A)
    B, G = 300, A.n_guards
    rng = np.random.default_rng(5)
    on, abandoned, claim, state = lamp_states(A, B, rng)
    sees, heard, give_up = (rng.random((B, G)) < p for p in (0.2, 0.1, 0.2))
    playing = rng.random(B) < 0.9
    gl, ab, st, done, want, any_done, any_look = kernels.release(
        tables, playing, claim, on, abandoned, sees, heard, give_up, state)
    for i in range(B):
        if not playing[i]:
            same(gl[i], claim[i], f"{name} idle {i}")
            assert not want[i].any()
            continue
        r = lamps.release(on[i], claim[i], abandoned[i], sees[i], heard[i], give_up[i], state[i])
        for k, (x, y) in enumerate(zip((gl[i], ab[i], st[i], done[i]), r)):
            same(x, y, f"{name} world {i} result {k}")
        same(want[i], lamps.claimable(A.level, on[i], r[0], r[1]), f"{name} want {i}")
    calm = ((st == PATROL) | (st == RETURNING)).any(axis=1)
    assert any_done == done.any() and any_look == (want.any(axis=1) & calm).any()
    same(kernels.claimable(tables, on, claim, abandoned),
         lamps.claimable(A.level, on, claim, abandoned), f"{name} claimable")
    # the batched reference is the per-world one
    r = lamps.release(on, claim, abandoned, sees, heard, give_up, state)
    same(r[0][playing], gl[playing], f"{name} batched")
    # not vacuous: guards dropped lamps, gave up, returned; lamps were wanted
    assert (ab & ~abandoned).any() and done.any() and want.any()
    assert ((claim >= 0) & (gl < 0) & ~done).any()


def aimed_guards(A: Arena, B: int, rng):
    """Guards anywhere, half of their lights aimed (roughly) at a random witness point,
    near enough to see it or just out of view distance."""
    T, G, W = A.tuning, A.n_guards, lamps.lamp_tables_of(A).witness
    lo, hi = np.asarray(A.level.world_min, float), np.asarray(A.level.world_max, float)
    gpos = rng.uniform(lo, hi, (B, G, 2))
    target = W.reshape(-1, 3)[rng.integers(0, W.shape[0] * 2, (B, G))]
    d = rng.uniform(0.5, 1.1 * T.view_distance, (B, G))
    a = rng.uniform(-np.pi, np.pi, (B, G))
    near = rng.random((B, G)) < 0.6
    gpos[near] = np.clip(target[near][:, [0, 2]] + d[near][:, None] *
                         np.column_stack([np.cos(a[near]), np.sin(a[near])]), lo, hi)
    apex = np.concatenate([gpos[..., :1], np.full((B, G, 1), 1.4), gpos[..., 1:]], axis=-1)
    axis = np.where(near[..., None], target - apex, rng.normal(size=(B, G, 3)))
    axis += rng.normal(0.0, 0.2, (B, G, 3))
    axis *= rng.uniform(0.3, 3.0, (B, G, 1))   # the length of the axis does not matter
    return gpos, apex, axis


@pytest.mark.parametrize("name", LEVELS)
def test_notice_gives_the_references_bits(name):
    A = arena(name)
    T, tables = A.tuning, lamps.lamp_tables_of(A)
    B, G, L = 240 // max(1, A.n_guards // 4), A.n_guards, len(A.level.lamps)
    rng = np.random.default_rng(6)
    gpos, apex, axis = aimed_guards(A, B, rng)
    state = rng.choice(4, (B, G), p=[0.5, 0.2, 0.1, 0.2]).astype(np.int8)
    want = rng.random((B, L)) < 0.6
    look = rng.random(B) < 0.9
    new, any_new = kernels.notice(kernels_of(A), tables, look, want, state, apex, axis, gpos)
    calm = (state == PATROL) | (state == RETURNING)
    for i in range(B):
        if not look[i]:
            assert (new[i] == lamps.NO_LAMP).all()
            continue
        eyes = np.column_stack([gpos[i, :, 0], np.full(G, T.guard_eye_height), gpos[i, :, 1]])
        ref = lamps.notice(A.occluders, tables.witness, want[i], calm[i], apex[i], axis[i],
                           tables.cos_view, eyes, guard_bodies(gpos[i]), T.view_distance)
        same(new[i], ref, f"{name} world {i}")
    assert any_new == (new >= 0).any()
    # not vacuous: guards claimed lamps (several in one world where there are several
    # guards), and calm guards were left without one (occluded, out of the cone or range)
    assert (new >= 0).any() and (G == 1 or ((new >= 0).sum(axis=1) > 1).any())
    assert ((new < 0) & calm & look[:, None]).any()


_WARM_THEN_STEP = """
import dataclasses, json, sys
import numpy as np
from numba.core.registry import CPUDispatcher
from umbra.game.level import load_level
from umbra.game.world.arena import Arena
from umbra.game.world.compiled import common, lamps, move, sight, warm
from umbra.game.world.compiled.step import step_batch
from umbra.game.world.update import new_batch
from umbra.paths import resolve_level

def signatures():
    return {f"{m.__name__}.{n}": sorted(map(str, d.signatures))
            for m in (common, lamps, move, sight) for n, d in vars(m).items()
            if isinstance(d, CPUDispatcher)}

A = Arena.from_level(load_level(resolve_level(sys.argv[1])))
warm.warm_up(arena=A)
before = signatures()
pts = A.level.switch_points
b = dataclasses.replace(new_batch(A, range(len(pts))), player_pos=pts.copy())
rng = np.random.default_rng(0)
for t in range(240):
    row = np.column_stack([rng.uniform(-1, 1, (len(pts), 2)), np.zeros((len(pts), 2)),
                           (rng.random(len(pts)) < 0.05) | (t == 0)])
    b = step_batch(b, row.astype(float))
print(json.dumps([before, signatures(), int((~b.lamps_on).sum())]))
"""


@pytest.mark.parametrize("name", ["decoy", "gallery"])
def test_warm_up_compiles_every_kernel_a_switch_level_steps_with(name):
    """After :func:`umbra.game.world.compiled.warm.warm_up` on a level with switches,
    stepping it (players working the switches, guards relighting) compiles no new kernel
    signature, and every kernel of the step and the lamp rules has one. In a fresh
    process: kernels other tests compiled would hide one the warm-up missed (a mutation
    run found the lamp kernels' warm-up untested)."""
    import json
    import os
    import subprocess

    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", _WARM_THEN_STEP, name], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    before, after, n_off = json.loads(out.stdout.splitlines()[-1])
    assert n_off > 0                       # the players did put lamps out
    # Kernels called from Python hold their signatures (the helpers they inline do not).
    ran = {k for k, v in after.items() if v}
    assert {f"umbra.game.world.compiled.lamps.{k}_" for k in
            ("use", "heard", "darken", "release", "claimable", "see", "claim")} <= ran
    assert after == before


def test_a_dark_lamp_without_a_switch_is_claimable_in_neither_form():
    # The 30-switch level's last ten lamps have no switch: all forty dark (a state made
    # by hand), only the thirty with a switch are wanted, and when only switchless ones
    # are dark nothing is (use_switches' wanted flag is False: the lamp rules are skipped).
    A = arena("switches30")
    tables = lamps.lamp_tables_of(A)
    L, G = len(A.level.lamps), A.n_guards
    has = np.array([l.switch is not None for l in A.level.lamps])
    assert has.sum() == 30 and (~has).sum() == 10
    off, no = np.zeros((2, L), bool), np.zeros((2, L), bool)
    off[1, has] = True                     # world 1: only the switchless lamps dark
    free = np.full((2, G), lamps.NO_LAMP, np.int64)
    want = kernels.claimable(tables, off, free, no)
    same(want, lamps.claimable(A.level, off, free, no), "claimable")
    assert want[0].tolist() == has.tolist() and not want[1].any()
    one = np.ones(2, bool)
    *_, flags = kernels.use_switches(tables, A.tuning, off[1:], no[1:], free[1:],
                                     np.zeros((1, 2)), ~one[1:], ~one[1:], np.zeros(1),
                                     1 / 60, one[1:])
    assert flags[2] and not flags[3]       # a lamp is off, none a guard would come for
    gl, ab, st, done, want, any_done, any_look = kernels.release(
        tables, one, free, off, no, np.zeros((2, G), bool), np.zeros((2, G), bool),
        np.zeros((2, G), bool), np.zeros((2, G), np.int8))
    assert want[0].tolist() == has.tolist() and not want[1].any()


def one_point_views(A: Arena, k: int, p: int, rng, n: int = 400):
    """Poses of guard 0 aimed at witness point ``p`` of lamp ``k`` from 1-4 m away, each
    with which of the lamp's two points that guard sees (the reference's in_view and
    segment_visible, with the guards' bodies)."""
    T, W, G = A.tuning, lamps.lamp_tables_of(A).witness, A.n_guards
    lo, hi = np.asarray(A.level.world_min, float), np.asarray(A.level.world_max, float)
    a, d = rng.uniform(-np.pi, np.pi, n), rng.uniform(1.0, 4.0, n)
    tgt = W[k, p]
    g0 = np.clip(tgt[[0, 2]] + d[:, None] * np.column_stack([np.cos(a), np.sin(a)]), lo, hi)
    out = []
    for i in range(n):
        gpos = np.tile(g0[i], (G, 1))
        gpos[1:] = lo + 0.3   # the other guards stand in a corner, not calm below
        apex = np.array([gpos[0, 0], 1.4, gpos[0, 1]])
        axis = tgt - apex
        eye = np.array([[gpos[0, 0], T.guard_eye_height, gpos[0, 1]]])
        cos_view = lamps.lamp_tables_of(A).cos_view[:1]
        vis = lamps.in_view(apex[None], axis[None], cos_view, eye, W[k], T.view_distance)[0]
        body = guard_bodies(gpos)
        for q in range(2):
            if vis[q]:
                vis[q] = A.occluders.segment_visible(eye, W[k, q][None], body[0][:1], body[1][:1],
                                                     np.zeros(1, np.int64))[0] > 0.5
        out.append((gpos, apex, axis, vis))
    return out


def test_a_guard_seeing_one_of_a_lamps_two_witness_points_claims_it_on_a_mesh_level():
    """On the courtyard with a switch for its south-west lamp (a mesh level: the
    noticing kernel's claims come from its per-point table after the mesh test; the
    bundled mesh level has no switch, so its lamps' two points coincide), a calm guard
    that sees the switch but not the lit spot, or the spot but not the switch, claims
    the lamp (a mutation run found either point's test could become both points'
    unnoticed)."""
    text = (ROOT / "levels" / "courtyard.toml").read_text()
    text = text.replace('name = "lamp-sw"\n', 'name = "lamp-sw"\nswitch = [6.0, 12.0]\n', 1)
    A = Arena.from_level(load_level_text(text, ROOT / "levels" / "courtyard-switch.toml"))
    assert kernels_of(A).has_mesh
    tables = lamps.lamp_tables_of(A)
    G, L = A.n_guards, len(A.level.lamps)
    rng = np.random.default_rng(11)
    found = 0
    k = [m.name for m in A.level.lamps].index("lamp-sw")
    for p in range(2):
        for gpos, apex, axis, vis in one_point_views(A, k, p, rng, 60):
            if not (vis[p] and not vis[1 - p]):
                continue
            found += 1
            want = np.zeros((1, L), bool)
            want[0, k] = True
            state = np.full((1, G), ALERT, np.int8)
            state[0, 0] = PATROL
            ap = np.repeat(apex[None, None], G, axis=1)
            ax = np.repeat(axis[None, None], G, axis=1)
            new, any_new = kernels.notice(kernels_of(A), tables, np.ones(1, bool), want,
                                          state, ap, ax, gpos[None])
            assert any_new and new[0, 0] == k, (k, p, gpos[0])
    assert found >= 10

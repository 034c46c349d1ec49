"""Helpers shared by the game-logic tests (no tests here): small levels built from TOML,
and a tiny planner that walks the player along a grid path."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from umbra.game.level import Level, load_level


# A lamp over the middle of a toml_level room (20 x 10 m) with its switch on the west
# side, lit floor under it at (10, 5): the lamp tests' shared fixture.
SWITCH_LAMP = """
[[lamp]]
name = "lamp"
position = [10.0, 2.9, 5.0]
direction = [0.0, -1.0, 0.0]
outer_angle = 40.0
range = 6.0
intensity = 10.0
switch = [4.0, 5.0]
"""


def toml_level(tmp_path: Path, body: str, *, world=(20.0, 10.0), start=(1.0, 1.0),
               exit_=((18.5, 8.5), (19.8, 9.8)), ambient=0.05, tuning: str = "",
               name: str = "t") -> Level:
    """Write a level file with the given extra tables (boxes, lamps, guards) and load it."""
    text = textwrap.dedent(f"""
        [level]
        name = "{name}"
        ambient = {ambient}
        [world]
        min = [0.0, 0.0]
        max = [{world[0]}, {world[1]}]
        [player]
        start = [{start[0]}, {start[1]}]
        [exit]
        min = [{exit_[0][0]}, {exit_[0][1]}]
        max = [{exit_[1][0]}, {exit_[1][1]}]
    """) + textwrap.dedent(body)
    if tuning:
        text += "\n[tuning]\n" + textwrap.dedent(tuning)
    p = tmp_path / f"{name}.toml"
    p.write_text(text)
    return load_level(p)


def guard_toml(patrol, *, speed=1.0, mode="pingpong", pitch=25.0, sweep=0.0, intensity=18.0,
               outer=22.0, inner=14.0, rng=9.0, name="g") -> str:
    pts = ", ".join(f"[{x}, {z}]" for x, z in patrol)
    return f"""
[[guard]]
name = "{name}"
patrol = [{pts}]
mode = "{mode}"
speed = {speed}
[guard.light]
outer_angle = {outer}
inner_angle = {inner}
range = {rng}
intensity = {intensity}
pitch = {pitch}
sweep_angle = {sweep}
sweep_period = 4.0
"""


def box_toml(name, lo, hi) -> str:
    return f"""
[[box]]
name = "{name}"
min = [{lo[0]}, {lo[1]}, {lo[2]}]
max = [{hi[0]}, {hi[1]}, {hi[2]}]
"""


def walk_path_inputs(world, waypoints, *, sneak=False, sprint=False, max_steps=6000,
                     reach=0.08):
    """Inputs that steer the player through ``waypoints`` (K, 2), stepping as it goes.

    Returns the list of worlds visited (a closed-loop controller: each step's input
    points at the next waypoint from where the player actually is).
    """
    from umbra.game.world import Inputs, step

    out = [world]
    k = 0
    wps = np.asarray(waypoints, float).reshape(-1, 2)
    for _ in range(max_steps):
        if world.status != "playing" or k >= len(wps):
            break
        d = wps[k] - world.player_pos
        n = float(np.hypot(*d))
        if n < reach:
            k += 1
            continue
        # Slow down on the last few centimetres so the controller does not orbit a point.
        speed_scale = min(1.0, n / 0.1)
        world = step(world, Inputs(d[0] / n * speed_scale, d[1] / n * speed_scale, sprint, sneak))
        out.append(world)
    return out


def lockstep(a, b, n: int, steps: int, rng, *, use: bool = True, each=None) -> int:
    """Step vector envs ``a`` and ``b`` (``n`` worlds each, already reset) with the same
    random actions for ``steps`` steps, asserting equal observations, rewards and end
    flags every step; ``each(t, out_a, out_b)`` adds checks; returns how many episodes
    ended (in ``a``)."""
    ends = 0
    for t in range(steps):
        act = {"move": rng.uniform(-1, 1, (n, 2)).astype(np.float32),
               "stance": rng.integers(0, 3, n),
               "use": rng.integers(0, 2, n) if use else np.zeros(n, np.int64)}
        p, q = a.step(act), b.step(act)
        for k in p[0]:
            np.testing.assert_array_equal(p[0][k], q[0][k], err_msg=f"{k} at step {t}")
        for i in (1, 2, 3):
            np.testing.assert_array_equal(p[i], q[i], err_msg=f"return {i} at step {t}")
        if each is not None:
            each(t, p, q)
        ends += int(p[2].sum() + p[3].sum())
    return ends

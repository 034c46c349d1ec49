"""Where the lights of a level are at a given moment: lamps and guards' carried lights.

This is the one place that turns a guard's pose into its spotlight, so the renderer
(through :mod:`game.view.scene`) and the detection model light the world identically.
"""

from __future__ import annotations

import numpy as np

from engine.cone import Spotlight
from game.level.model import GuardLight, Level

# The lamp is held this far in front of the guard's centre (m). It must clear the guard's
# own body box (0.55 m wide, half-diagonal 0.39 m), or the body would shadow its own light.
HAND_REACH = 0.45


def sweep_offset(light: GuardLight, time: float, phase: float = 0.0) -> float:
    """Yaw offset (radians) of the side-to-side sweep at ``time``.

    A sine of amplitude ``light.sweep_angle`` and period ``light.sweep_period``;
    ``phase`` (in periods) keeps several guards from sweeping in lockstep.
    """
    if light.sweep_period <= 0 or light.sweep_angle == 0:
        return 0.0
    return float(light.sweep_angle * np.sin(2 * np.pi * (time / light.sweep_period + phase)))


def sweep_yaws(level: Level, time: float, amp: np.ndarray) -> np.ndarray:
    """Every guard's sweep yaw offset (radians) at ``time`` for sweep amplitudes ``amp``."""
    # Same per-guard phase as level_lights' default, so a guard that never deviates
    # from its patrol sweeps exactly like the level preview.
    return np.array([amp[g] * sweep_offset(guard.light, time, phase=0.37 * g)
                     for g, guard in enumerate(level.guards)], float)


def guard_spotlight(light: GuardLight, pos_xz, heading: float, yaw_offset: float = 0.0) -> Spotlight:
    """The spotlight carried by a guard standing at ``pos_xz`` facing ``heading``.

    The lamp is held at ``light.height`` above the floor, :data:`HAND_REACH` in front of
    the guard, and points along the heading (plus the sweep ``yaw_offset``), pitched down
    by ``light.pitch``.

    Parameters
    ----------
    light : GuardLight
        Cone angles, range, intensity, colour, hand height (m) and pitch (radians).
    pos_xz : array_like, shape (2,)
        The guard's floor position (x, z), metres.
    heading : float
        Facing, radians in the floor plane: direction ``(cos, sin)`` in (x, z).
    yaw_offset : float
        Added to the heading for the beam's direction only (the hand stays in front of
        the body), radians.

    Returns
    -------
    Spotlight
    """
    yaw = heading + yaw_offset
    cp = np.cos(light.pitch)
    direction = (cp * np.cos(yaw), -np.sin(light.pitch), cp * np.sin(yaw))
    position = (float(pos_xz[0]) + HAND_REACH * np.cos(heading), light.height,
                float(pos_xz[1]) + HAND_REACH * np.sin(heading))
    return Spotlight(position=position, direction=direction, outer_angle=light.outer_angle,
                     inner_angle=light.inner_angle, range=light.range,
                     intensity=light.intensity, color=tuple(light.color))


def level_lights(level: Level, guard_pos: np.ndarray, guard_heading: np.ndarray,
                 time: float, guard_yaw: np.ndarray | None = None) -> tuple[Spotlight, ...]:
    """All spotlights of the level: lamps first, then one per guard.

    ``guard_yaw`` overrides the sweep offsets (the simulation tracks them itself);
    by default they follow :func:`sweep_offset` with a per-guard phase.

    Parameters
    ----------
    level : Level
    guard_pos : ndarray, shape (G, 2)
        Guards' floor positions (x, z), metres, in level order.
    guard_heading : ndarray, shape (G,)
        Guards' headings, radians.
    time : float
        Seconds; only used for the default sweeps (phase ``0.37 * g`` periods for
        guard g).
    guard_yaw : ndarray, shape (G,), optional
        Sweep offsets in radians, overriding the default.

    Returns
    -------
    tuple of Spotlight
        The level's lamps in file order, then one light per guard
        (:func:`guard_spotlight`).
    """
    lights = [lamp.light for lamp in level.lamps]
    for g, guard in enumerate(level.guards):
        off = (sweep_offset(guard.light, time, phase=0.37 * g) if guard_yaw is None
               else float(guard_yaw[g]))
        lights.append(guard_spotlight(guard.light, guard_pos[g], float(guard_heading[g]), off))
    return tuple(lights)

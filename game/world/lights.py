"""Where the lights of a level are at a given moment: lamps and guards' carried lights.

This is the one place that turns a guard's pose into its spotlight, so the renderer
(through :mod:`umbra.game.view.scene`) and the detection model light the world identically.

A carried lamp stays on the guard's side of every surface: the hand is held
:data:`HAND_REACH` in front of the body, but where the arm (the segment from the
guard's eye to the lamp) would enter a box (a wall the guard faces at the end of its
route, a crate it passes), the lamp is pulled back along the arm to
:data:`LAMP_CLEARANCE` before the first box face it meets. Boxes and the bounding
boxes of meshes count; nothing else moves the lamp.
"""

from __future__ import annotations

import weakref

import numpy as np

from umbra.engine.cone import Spotlight
from umbra.engine.occlusion import first_entry
from umbra.game.level.model import GuardLight, Level

# The lamp is held this far in front of the guard's centre (m), clear of its own body
# box (0.55 m wide, half-diagonal 0.39 m). The guard's own body never shadows its own
# lamp in detection (umbra.engine.occlusion skips it); on screen it is behind the lamp.
HAND_REACH = 0.45

LAMP_CLEARANCE = 0.02
"""Metres (along the arm) a pulled-back lamp keeps from the face it would cross."""

SWEEP_RAMP = 2.0
"""Per second: how fast a guard's light sweep fades in and out (its amplitude factor
moves towards 1 patrolling or returning, 0.5 suspicious, 0 alert)."""

_SOLIDS: "weakref.WeakKeyDictionary[Level, tuple[np.ndarray, np.ndarray]]" = weakref.WeakKeyDictionary()


def level_solids(level: Level) -> tuple[np.ndarray, np.ndarray]:
    """(S, 3) min / max corners of what a carried lamp must not cross: the level's boxes,
    then each mesh's bounding box (cached per level)."""
    got = _SOLIDS.get(level)
    if got is None:
        mins = [np.asarray(level.box_min, float).reshape(-1, 3)]
        maxs = [np.asarray(level.box_max, float).reshape(-1, 3)]
        for m in level.meshes:
            lo, hi = m.bounds
            mins.append(np.asarray(lo, float)[None]), maxs.append(np.asarray(hi, float)[None])
        got = (np.vstack(mins), np.vstack(maxs))
        _SOLIDS[level] = got
    return got


def held_lamp_positions(eyes, lamps, solids) -> np.ndarray:
    """Lamp positions (G, 3) pulled back along each arm so it crosses no solid.

    Parameters
    ----------
    eyes : array_like, shape (G, 3)
        Where each arm starts (the guard's eye).
    lamps : array_like, shape (G, 3)
        Where the hand would hold the lamp.
    solids : (box_min, box_max), each (S, 3)

    Returns
    -------
    ndarray, shape (G, 3)
        ``lamps`` where the segment eye -> lamp enters no box; else the point
        :data:`LAMP_CLEARANCE` metres (along the arm) before the first entry, and
        never behind the eye.
    """
    eyes = np.asarray(eyes, float).reshape(-1, 3)
    lamps = np.asarray(lamps, float).reshape(-1, 3)
    if len(solids[0]) == 0 or len(eyes) == 0:
        return lamps.copy()
    u = first_entry(eyes, lamps, solids[0], solids[1])       # inf where the arm is free
    length = np.linalg.norm(lamps - eyes, axis=1)
    back = np.where(length > 0, LAMP_CLEARANCE / np.maximum(length, 1e-300), 0.0)
    t = np.where(np.isfinite(u), np.clip(u - back, 0.0, 1.0), 1.0)
    return eyes + t[:, None] * (lamps - eyes)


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


def guard_spotlight(light: GuardLight, pos_xz, heading: float, yaw_offset: float = 0.0,
                    solids=None, eye_height: float = 1.7) -> Spotlight:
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
    solids : (box_min, box_max), optional
        What the arm must not cross (:func:`level_solids`); None: nothing.
    eye_height : float
        Height of the guard's eye (m), where the arm starts.

    Returns
    -------
    Spotlight
    """
    yaw = heading + yaw_offset
    cp = np.cos(light.pitch)
    direction = (cp * np.cos(yaw), -np.sin(light.pitch), cp * np.sin(yaw))
    position = (float(pos_xz[0]) + HAND_REACH * np.cos(heading), light.height,
                float(pos_xz[1]) + HAND_REACH * np.sin(heading))
    if solids is not None:
        eye = (float(pos_xz[0]), float(eye_height), float(pos_xz[1]))
        position = tuple(float(v) for v in held_lamp_positions([eye], [position], solids)[0])
    return Spotlight(position=position, direction=direction, outer_angle=light.outer_angle,
                     inner_angle=light.inner_angle, range=light.range,
                     intensity=light.intensity, color=tuple(light.color))


def lamp_lights(level: Level, lamps_on: np.ndarray | None = None) -> list[Spotlight]:
    """The level's lamps that are lit (``lamps_on``, (L,) bool; None: all), file order."""
    if lamps_on is None:
        return [lamp.light for lamp in level.lamps]
    on = np.asarray(lamps_on, bool).reshape(-1)
    if len(on) != len(level.lamps):
        raise ValueError(f"lamps_on has {len(on)} entries for {len(level.lamps)} lamps")
    return [lamp.light for lamp, lit in zip(level.lamps, on) if lit]


def level_lights(level: Level, guard_pos: np.ndarray, guard_heading: np.ndarray,
                 time: float, guard_yaw: np.ndarray | None = None,
                 lamps_on: np.ndarray | None = None) -> tuple[Spotlight, ...]:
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
    lamps_on : ndarray, shape (L,), bool, optional
        Which lamps are lit; a lamp that is off gives no light and is left out. None:
        every lamp.

    Returns
    -------
    tuple of Spotlight
        The level's lit lamps in file order, then one light per guard
        (:func:`guard_spotlight`), each lamp pulled back so that its arm crosses none
        of the level's solids (:func:`level_solids`).
    """
    lights = lamp_lights(level, lamps_on)
    solids = level_solids(level) if level.guards else None
    eye_h = level.tuning.guard_eye_height
    for g, guard in enumerate(level.guards):
        off = (sweep_offset(guard.light, time, phase=0.37 * g) if guard_yaw is None
               else float(guard_yaw[g]))
        lights.append(guard_spotlight(guard.light, guard_pos[g], float(guard_heading[g]), off,
                                      solids=solids, eye_height=eye_h))
    return tuple(lights)

"""Per-level gameplay tuning with documented defaults (the ``[tuning]`` table of a level).

Every field may be overridden in a level file; ``docs/levels.md`` lists them. The
detection model that reads these lives in :mod:`game.detection`.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tuning:
    """Detection and movement constants.

    Attributes
    ----------
    see_threshold : float
        Irradiance above which a lit sample point of the player can be seen.
    fill_rate : float
        Detection meter fill per second at exposure 1.0 above threshold, next to the guard.
    decay_rate : float
        Meter drain per second while unseen.
    falloff_distance : float
        Distance (m) at which the fill rate halves.
    suspicious_at, alert_at : float
        Meter levels (0..1) at which a guard becomes suspicious / raises the alarm.
    peripheral_margin : float
        Degrees added to the spotlight's outer half-angle to make the view cone.
    view_distance : float
        A guard sees no further than this (m).
    close_radius : float
        A player this close (m) is perceived even in darkness.
    noise_radius : float
        Sprinting is heard within this radius (m).
    search_time : float
        Seconds a suspicious guard searches before returning to patrol.
    walk_speed, sneak_speed, sprint_speed : float
        Player speeds (m/s).
    """

    see_threshold: float = 0.15
    fill_rate: float = 1.5
    decay_rate: float = 0.35
    falloff_distance: float = 8.0
    suspicious_at: float = 0.35
    alert_at: float = 1.0
    peripheral_margin: float = 15.0
    view_distance: float = 14.0
    close_radius: float = 1.0
    noise_radius: float = 6.0
    search_time: float = 6.0
    walk_speed: float = 2.5
    sneak_speed: float = 1.2
    sprint_speed: float = 4.5

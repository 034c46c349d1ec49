"""Per-level gameplay tuning with documented defaults (the ``[tuning]`` table of a level).

Every field may be overridden in a level file; ``docs/levels.md`` lists them and
``docs/gameplay.md`` explains how the detection model (:mod:`umbra.game.world.detection`) and the
guards (:mod:`umbra.game.world.guards`) use them. Angles are degrees (as everywhere in level files),
distances metres, times seconds.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tuning:
    """Detection, movement and guard-behaviour constants.

    Attributes
    ----------
    see_threshold : float = 0.15
        Irradiance (the spotlight model's ``I * A * D``, ambient included) above which a
        lit sample point of the player can be seen.
    fill_rate : float = 1.5
        Detection meter fill per second at exposure 1.0 above threshold, next to the
        guard (the exposure term saturates there: brighter light fills no faster).
    decay_rate : float = 0.25
        Meter drain per second while unseen (calm and returning guards; a suspicious
        guard's meter holds).
    falloff_distance : float = 8.0
        Distance (m) at which the fill rate halves: ``1 / (1 + (d / falloff)^2)``.
    suspicious_at, alert_at : float = 0.35, 1.0
        Meter levels (0..1) at which a guard becomes suspicious / raises the alarm
        (the alarm ends the episode: the player is caught).
    suspicious_gain : float = 2.0
        Fill-rate multiplier of a guard that is already suspicious (it looks harder).
    peripheral_margin : float = 15.0
        Degrees added to the spotlight's outer half-angle to make the view cone.
    view_distance : float = 14.0
        A guard sees no further than this (m).
    close_radius : float = 1.0
        A player this close (m, on the floor) is perceived even in darkness (still only
        with a line of sight).
    noise_radius : float = 6.0
        Sprinting is heard within this radius (m).
    search_time : float = 6.0
        Seconds a suspicious guard searches after its last stimulus before returning to
        its patrol.
    walk_speed, sneak_speed, sprint_speed : float = 2.5, 1.2, 4.5
        Player speeds (m/s).
    sneak_visibility, walk_visibility, sprint_visibility : float = 0.6, 1.0, 2.0
        Multipliers of the fill rate per stance (sneaking is harder to notice,
        sprinting easier), on top of the stance's sample points.
    player_radius : float = 0.3
        Radius (m) of the player's collision disc.
    player_height, sneak_height : float = 1.7, 1.1
        Height (m) of the player's body standing and crouched; the head sample point
        sits 0.1 m below it.
    guard_eye_height : float = 1.7
        Height (m) of a guard's eyes, the origin of its line-of-sight tests.
    guard_turn_rate : float = 180.0
        Maximum turning speed of a guard (degrees per second).
    guard_turn_stop : float = 45.0
        A guard whose heading is off its walking direction by more than this (degrees)
        turns on the spot before walking on (corners, pingpong ends).
    investigate_speed : float = 1.0
        Speed (m/s) at which a suspicious guard walks to the point it investigates.
    suspicious_pause : float = 1.0
        Seconds a guard stands still, turning to the stimulus, before investigating.
    search_radius : float = 2.5
        Radius (m) around the investigated point within which a guard that got there
        wanders to random (seeded) spots until the search times out.
    use_radius : float = 1.0
        A lamp's switch is in reach when the player's centre is within this (m, on the
        floor) of the switch point.
    use_seconds : float = 0.4
        Seconds the player stands still while working a switch.
    switch_noise : float = 3.0
        Radius (m) within which guards hear a switch being worked.
    relight_seconds : float = 2.0
        Seconds a guard stands at a dark lamp's switch before it is lit again.
    """

    see_threshold: float = 0.15
    fill_rate: float = 1.5
    decay_rate: float = 0.25
    falloff_distance: float = 8.0
    suspicious_at: float = 0.35
    alert_at: float = 1.0
    suspicious_gain: float = 2.0
    peripheral_margin: float = 15.0
    view_distance: float = 14.0
    close_radius: float = 1.0
    noise_radius: float = 6.0
    search_time: float = 6.0
    walk_speed: float = 2.5
    sneak_speed: float = 1.2
    sprint_speed: float = 4.5
    sneak_visibility: float = 0.6
    walk_visibility: float = 1.0
    sprint_visibility: float = 2.0
    player_radius: float = 0.3
    player_height: float = 1.7
    sneak_height: float = 1.1
    guard_eye_height: float = 1.7
    guard_turn_rate: float = 180.0
    guard_turn_stop: float = 45.0
    investigate_speed: float = 1.0
    suspicious_pause: float = 1.0
    search_radius: float = 2.5
    use_radius: float = 1.0
    use_seconds: float = 0.4
    switch_noise: float = 3.0
    relight_seconds: float = 2.0

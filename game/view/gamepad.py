"""Gamepads (pygame's joystick API) as key events: pure translation, no pygame import.

A pad drives the game through the same key names as the keyboard, so the menu, the
results screen and play need no code of their own for it:

* the left stick (axes 0, 1) and the d-pad (hat 0) hold the arrow keys past
  :data:`STICK_DEAD` (8-way movement in play, up / down / left / right in the menus);
* the right stick's x (axis 3, else 2) holds Z / X (turn the camera);
* buttons (SDL's usual layout): A confirm in the menus and, in play, the use action
  (``return``, one of the use keys: it works the lamp switch in reach), B back / pause
  (``escape``), X sneak (``c``, held), Y sprint (``left shift``, held), LB / RB turn the
  camera (``z`` / ``x``), Back mute (``m``), Start pause / menu (``escape``).
"""

from __future__ import annotations

STICK_DEAD = 0.45
"""Stick deflection (of 1) past which a direction counts as held."""

BUTTON_KEYS = {0: "return", 1: "escape", 2: "c", 3: "left shift", 4: "z", 5: "x", 6: "m", 7: "escape"}
"""Button number -> key name."""

AXIS_KEYS = {0: ("left", "right"), 1: ("up", "down"), 3: ("z", "x")}
"""Axis -> (key held below -STICK_DEAD, key held above +STICK_DEAD)."""


class Gamepad:
    """Turns joystick events into ``("down" | "up", key)`` events.

    It remembers which direction each axis holds so an axis that moves from one side to
    the other releases the first key before pressing the second, and a stick let go
    releases everything it held.
    """

    def __init__(self):
        self.held_by_axis: dict[int, str | None] = {}
        self.hat: tuple[int, int] = (0, 0)

    def axis(self, axis: int, value: float) -> list[tuple[str, str]]:
        """Events for axis ``axis`` now at ``value`` (-1..1)."""
        keys = AXIS_KEYS.get(axis if axis != 2 else 3)   # pads with the right stick on 2 / 3
        if keys is None:
            return []
        want = keys[0] if value < -STICK_DEAD else keys[1] if value > STICK_DEAD else None
        had = self.held_by_axis.get(axis)
        if want == had:
            return []
        self.held_by_axis[axis] = want
        out = [("up", had)] if had else []
        return out + ([("down", want)] if want else [])

    def button(self, button: int, down: bool) -> list[tuple[str, str]]:
        key = BUTTON_KEYS.get(button)
        return [("down" if down else "up", key)] if key else []

    def hat_motion(self, value: tuple[int, int]) -> list[tuple[str, str]]:
        """The d-pad: (x, y) with y = +1 up, as pygame reports it."""
        out = []
        for (old, new, neg, pos) in ((self.hat[0], value[0], "left", "right"),
                                     (self.hat[1], value[1], "down", "up")):
            if old != new:
                if old:
                    out.append(("up", pos if old > 0 else neg))
                if new:
                    out.append(("down", pos if new > 0 else neg))
        self.hat = (int(value[0]), int(value[1]))
        return out


def key_list() -> list[tuple[str, str, str]]:
    """(action, keyboard and mouse, gamepad) rows for the Settings screen's key table.

    Keyboard and pad keys sit in columns of their own because the same letters mean
    different things on each (X sneaks on a pad, turns the camera on the keyboard)."""
    return [("move", "W A S D / arrows", "left stick, d-pad"),
            ("sneak (hold)", "Ctrl or C", "X"),
            ("sprint (hold, loud)", "Shift", "Y"),
            ("turn camera", "Z / X, mouse drag", "LB / RB, right stick"),
            ("use a lamp switch", "E", "A"),
            ("confirm", "Enter, mouse click", "A"),
            ("pause, back", "Esc", "B, Start"),
            ("mute", "M", "Back"),
            ("restart / sight outlines / screenshot", "R / V / F12", "")]

"""Keys and scripted key events of the game window: pure functions, no pygame.
"""

from __future__ import annotations

import difflib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from umbra.game.world.player import Inputs

# -- keys -------------------------------------------------------------------------------
FORWARD_KEYS = ("w", "up")
BACK_KEYS = ("s", "down")
LEFT_KEYS = ("a", "left")
RIGHT_KEYS = ("d", "right")
SPRINT_KEYS = ("left shift", "right shift")
SNEAK_KEYS = ("left ctrl", "right ctrl", "c")
# E is the use key (lamp switches), so the camera turns with Z / X.
ROTATE_LEFT_KEYS = ("z",)
ROTATE_RIGHT_KEYS = ("x",)
USE_KEYS = ("e", "return")   # E, and a gamepad's A (south) button in play
KEY_ALIASES = {"shift": "left shift", "lshift": "left shift", "rshift": "right shift",
               "ctrl": "left ctrl", "lctrl": "left ctrl", "rctrl": "right ctrl",
               "esc": "escape", "space": "space", "enter": "return"}
# Keys with an action (key_down); space / return only resume from pause, like any key.
# M mutes, N takes the next level on the results screen (umbra.game.view.app).
ACTION_KEYS = ("escape", "r", "f5", "f1", "f12", "v", "space", "return", "m", "n")
# The key names a script may use (after canonical_key).
SCRIPT_KEYS = frozenset(FORWARD_KEYS + BACK_KEYS + LEFT_KEYS + RIGHT_KEYS + SPRINT_KEYS
                        + SNEAK_KEYS + ROTATE_LEFT_KEYS + ROTATE_RIGHT_KEYS + USE_KEYS
                        + ACTION_KEYS)


def canonical_key(name: str) -> str:
    """Lower-case pygame key name, with a few short aliases (``shift``, ``ctrl``, ``esc``)."""
    n = str(name).strip().lower()
    return KEY_ALIASES.get(n, n)


def inputs_from_keys(held, camera_yaw: float) -> Inputs:
    """Map held key names to :class:`Inputs`, moving relative to the camera's facing.

    ``camera_yaw`` is the floor angle the camera looks along (``atan2(dz, dx)``); W
    walks that way, D to its right (right-handed, y up: right = forward x up).
    """
    held = set(held)
    fwd = float(any(k in held for k in FORWARD_KEYS)) - float(any(k in held for k in BACK_KEYS))
    right = float(any(k in held for k in RIGHT_KEYS)) - float(any(k in held for k in LEFT_KEYS))
    f = np.array([np.cos(camera_yaw), np.sin(camera_yaw)])
    r = np.array([-np.sin(camera_yaw), np.cos(camera_yaw)])
    m = fwd * f + right * r
    n = float(np.hypot(*m))
    if n > 1.0:
        m /= n
    return Inputs(float(m[0]), float(m[1]), sprint=any(k in held for k in SPRINT_KEYS),
                  sneak=any(k in held for k in SNEAK_KEYS),
                  use=any(k in held for k in USE_KEYS))


# -- scripts ----------------------------------------------------------------------------
@dataclass(frozen=True)
class KeyEvent:
    """A scripted key event: at drawn frame ``frame`` key ``key`` goes down or up."""

    frame: int
    key: str
    down: bool


def parse_script(data) -> list[KeyEvent]:
    """Scripted key events from JSON data.

    Accepts a list (or ``{"events": [...]}``) whose items are ``[frame, key, "down"|"up"]``
    or ``{"frame": F, "key": K, "down": true}``. Returned sorted by frame (stable).
    Frames are JSON integers (not 1.7, not true); keys are those in :data:`SCRIPT_KEYS`
    (the keys the game reacts to) or their :data:`KEY_ALIASES`.

    Raises
    ------
    ValueError
        On a malformed event (the CLI reports it as a one-line user error).
    """
    if isinstance(data, dict):
        data = data.get("events")
    if not isinstance(data, list):
        raise ValueError("a script is a JSON list of [frame, key, 'down'|'up'] events")
    out = []
    for i, ev in enumerate(data):
        try:
            if isinstance(ev, dict):
                frame, key, down = ev["frame"], ev["key"], ev.get("down", True)
            elif isinstance(ev, list):
                frame, key, down = ev
            else:
                raise TypeError
            if isinstance(down, str) and down.lower() in ("down", "up"):
                down = down.lower() == "down"
            # bool is an int in Python: true / false are not frame numbers.
            if (not isinstance(frame, int) or isinstance(frame, bool) or frame < 0
                    or not isinstance(key, str) or not key.strip() or not isinstance(down, bool)):
                raise ValueError
        except (ValueError, TypeError, KeyError):
            raise ValueError(f"script event {i}: expected [frame >= 0 (an integer), key, "
                             f"'down'|'up'], got {ev!r}") from None
        name = canonical_key(key)
        if name not in SCRIPT_KEYS:
            raise ValueError(f"script event {i}: unknown key {key!r}{_did_you_mean(name)}; "
                             f"valid keys: {', '.join(_valid_key_names())}")
        out.append(KeyEvent(frame, name, down))
    return sorted(out, key=lambda e: e.frame)


def _valid_key_names() -> list[str]:
    return sorted(SCRIPT_KEYS | {a for a, k in KEY_ALIASES.items() if k in SCRIPT_KEYS})


def _did_you_mean(name: str) -> str:
    close = difflib.get_close_matches(name, _valid_key_names(), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def parse_flow(data) -> list[list[KeyEvent]]:
    """Scripts for the screens of a whole game, one list per screen in the order they
    open (menu, level, results, ...): ``{"screens": [[events], [events], ...]}``, each
    a :func:`parse_script` list whose frames count from that screen's first frame. A
    plain script is the first screen's.

    Raises
    ------
    ValueError
        On a malformed screen or event (one line, naming the screen).
    """
    if isinstance(data, dict) and "screens" in data:
        screens = data["screens"]
        if not isinstance(screens, list):
            raise ValueError("a flow script's 'screens' is a list of event lists")
        out = []
        for i, s in enumerate(screens):
            try:
                out.append(parse_script(s))
            except ValueError as exc:
                raise ValueError(f"screen {i}: {exc}") from None
        return out
    return [parse_script(data)]


def read_json(path):
    """A script file's JSON data (ValueError with one line when unreadable or not JSON)."""
    p = Path(path)
    try:
        return json.loads(p.read_text())
    except OSError as exc:
        raise ValueError(f"cannot read script {p}: {exc.strerror or exc}") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"script {p} is not valid JSON: {exc}") from None


def load_script(path) -> list[KeyEvent]:
    """Read a script file (JSON, see :func:`parse_script`)."""
    return parse_script(read_json(path))

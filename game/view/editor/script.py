"""Scripted input of ``umbra edit --script FILE``: keys, mouse and typed text, by frame.

A script is a JSON list (or ``{"events": [...]}``) of events, each at a drawn frame:

* ``[F, KEY]`` or ``[F, KEY, "down"|"up"]`` -- a key; a bare ``[F, KEY]`` is a press
  (down and up). ``KEY`` is a pygame key name with optional modifiers: ``"ctrl+z"``,
  ``"ctrl+shift+s"``, ``"delete"``, ``"g"``.
* ``{"frame": F, "mouse": "down"|"up"|"move"|"click", "at": [x, z]}`` -- the left mouse
  button (``"button": 3`` the right) at a floor point in metres (``"px": [x, y]``: a
  window pixel instead); ``"mods": ["alt"]`` holds modifiers (Alt: no grid snap).
* ``{"frame": F, "text": "1.25"}`` -- text typed into the panel's focused field.
* ``{"frame": F, "key": "p", "play": [[0, "d", "down"], ...]}`` -- with the play key: the
  events the game window plays (``umbra play --script``'s format, frames from its start).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from umbra.game.view.keys import read_json

MODIFIERS = ("ctrl", "shift", "alt")
MOUSE_ACTIONS = ("down", "up", "move", "click")


@dataclass(frozen=True)
class EditorEvent:
    """One scripted event: ``kind`` is 'key', 'mouse' or 'text'."""

    frame: int
    kind: str
    key: str = ""                  # key name without modifiers
    down: bool = True
    action: str = ""               # mouse action
    at: tuple | None = None        # floor point (x, z)
    px: tuple | None = None        # window pixel (x, y)
    button: int = 1
    mods: frozenset = frozenset()
    text: str = ""
    play: tuple = field(default=())


def split_key(name: str) -> tuple[str, frozenset]:
    """``"ctrl+shift+s"`` -> ``("s", {"ctrl", "shift"})`` (``"+"`` alone is the key)."""
    parts = [p for p in str(name).strip().lower().split("+")]
    if len(parts) > 1 and parts[-1] == "" and parts[-2] == "":
        parts = parts[:-2] + ["+"]
    key, mods = parts[-1], frozenset(parts[:-1])
    bad = mods - set(MODIFIERS)
    if not key or bad:
        raise ValueError(f"bad key {name!r}: modifiers are {', '.join(MODIFIERS)}")
    return key, mods


def _frame(v) -> int:
    if not isinstance(v, int) or isinstance(v, bool) or v < 0:
        raise ValueError
    return v


def _point(v):
    if (not isinstance(v, list) or len(v) != 2
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)):
        raise ValueError
    return (float(v[0]), float(v[1]))


def _one(ev) -> list[EditorEvent]:
    if isinstance(ev, list):
        if len(ev) == 2:
            ev = {"frame": ev[0], "key": ev[1]}
        elif len(ev) == 3:
            if ev[2] not in ("down", "up"):
                raise ValueError
            ev = {"frame": ev[0], "key": ev[1], "down": ev[2] == "down"}
        else:
            raise ValueError
    if not isinstance(ev, dict):
        raise ValueError
    f = _frame(ev.get("frame"))
    if "text" in ev:
        if not isinstance(ev["text"], str):
            raise ValueError
        return [EditorEvent(f, "text", text=ev["text"])]
    if "mouse" in ev:
        action = ev["mouse"]
        if action not in MOUSE_ACTIONS or ("at" in ev) == ("px" in ev):
            raise ValueError
        mods = frozenset(str(m).lower() for m in ev.get("mods", []))
        if mods - set(MODIFIERS) or ev.get("button", 1) not in (1, 3):
            raise ValueError
        at = _point(ev["at"]) if "at" in ev else None
        px = _point(ev["px"]) if "px" in ev else None
        kw = dict(at=at, px=px, mods=mods, button=ev.get("button", 1))
        if action == "click":
            return [EditorEvent(f, "mouse", action="down", **kw),
                    EditorEvent(f, "mouse", action="up", **kw)]
        return [EditorEvent(f, "mouse", action=action, **kw)]
    if "key" not in ev or not isinstance(ev["key"], str):
        raise ValueError
    key, mods = split_key(ev["key"])
    play = ()
    if "play" in ev:
        from umbra.game.view.keys import parse_script

        play = tuple(parse_script(ev["play"]))
    down = ev.get("down")
    if down is None:
        return [EditorEvent(f, "key", key=key, mods=mods, down=True, play=play),
                EditorEvent(f, "key", key=key, mods=mods, down=False)]
    if not isinstance(down, bool):
        raise ValueError
    return [EditorEvent(f, "key", key=key, mods=mods, down=down, play=play)]


def parse_editor_script(data) -> list[EditorEvent]:
    """Events from JSON data (see the module docstring), sorted by frame (stable).

    Raises
    ------
    ValueError
        One line naming the event: ``script event 3: ...``.
    """
    if isinstance(data, dict):
        data = data.get("events")
    if not isinstance(data, list):
        raise ValueError("an editor script is a JSON list of events (see umbra edit --help)")
    out = []
    for i, ev in enumerate(data):
        try:
            out.extend(_one(ev))
        except (ValueError, TypeError, KeyError) as exc:
            why = f" ({exc})" if str(exc) else ""
            raise ValueError(f"script event {i}: expected [frame, key], [frame, key, 'down'|'up'], "
                             f"a mouse event with 'at' or 'px', or a text event; got {ev!r}{why}") from None
    return sorted(out, key=lambda e: e.frame)


def load_editor_script(path) -> list[EditorEvent]:
    """Read an editor script file (JSON, see :func:`parse_editor_script`)."""
    return parse_editor_script(read_json(path))

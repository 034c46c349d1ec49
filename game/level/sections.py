"""Readers of a level document's sections, in file order: one function per TOML table.

The ``[[mesh]]`` reader, with its untrusted-file checks, is :mod:`umbra.game.level.meshes`.

:func:`build` calls them in order and assembles the :class:`~umbra.game.level.model.Level`.
Each reader records its problems on the :class:`~umbra.game.level.checker.Checker` and
returns only the elements that passed, so one typo does not cascade into geometric
follow-up errors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from dataclasses import fields as dc_fields
from pathlib import Path

import numpy as np

from umbra.engine.cone import Spotlight
from umbra.game.level.checker import MISSING, Checker, format_number, point_str, show_value, type_name
from umbra.game.level.geometry import check_geometry
from umbra.game.level.limits import (
    TUNING_BOUNDS,
    TUNING_MAY_BE_ZERO,
    DEFAULT_BOX_COLOR,
    DEFAULT_FLOOR_COLOR,
    DEFAULT_LAMP_COLOR,
    GUARD_DEFAULT_SPEED,
    GUARD_LIGHT_DEFAULTS,
    GUARD_MAX_SPEED,
    MAX_DESCRIPTION_LENGTH,
    MAX_PATROL_POINTS,
    MAX_WORLD_SIZE,
)
from umbra.game.level.meshes import read_meshes
from umbra.game.level.model import Box, Guard, GuardLight, Lamp, Level, read_only
from umbra.game.level.tuning import Tuning
from umbra.game.level.walkgrid import PLAYER_RADIUS

_TOP = ("level", "world", "player", "exit", "box", "mesh", "lamp", "guard", "tuning")
_LEVEL_KEYS = ("name", "description", "ambient")
_WORLD_KEYS = ("min", "max", "floor_color")
_BOX_KEYS = ("name", "min", "max", "color")
_LAMP_KEYS = ("name", "position", "direction", "target", "outer_angle", "inner_angle",
              "range", "intensity", "color", "switch", "on")
_GUARD_KEYS = ("name", "patrol", "mode", "speed", "light")
_GUARD_LIGHT_KEYS = tuple(GUARD_LIGHT_DEFAULTS)


@dataclass
class _Names:
    """Object names claimed so far, across boxes, meshes, lamps and guards."""

    ck: Checker
    owner: dict = field(default_factory=dict)

    def claim(self, name, p: str) -> None:
        if name is None:
            return
        if name in self.owner:
            self.ck.err(f"{p}.name", f"duplicate name {name!r} (already used by {self.owner[name]})")
        else:
            self.owner[name] = p


def build(ck: Checker, doc: dict, path: Path):
    """The :class:`Level` of a parsed document, or None when ``ck`` collected errors."""
    ck.keys(doc, "", _TOP)
    name, description, ambient = _read_level(ck, doc, path)
    wmin, wmax, floor_color, world_ok = _read_world(ck, doc)
    start = _read_player(ck, doc)
    emin, emax = _read_exit(ck, doc)
    names = _Names(ck)
    boxes = _read_boxes(ck, doc, names, wmin, wmax, world_ok)
    meshes = read_meshes(ck, doc, names, path)
    lamps = _read_lamps(ck, doc, names)
    guards = _read_guards(ck, doc, names)
    tuning = _read_tuning(ck, doc)
    if world_ok:
        check_geometry(ck, wmin, wmax, start, emin, emax, boxes, meshes, lamps, guards,
                       getattr(tuning, "player_radius", PLAYER_RADIUS),
                       use_radius=getattr(tuning, "use_radius", 1.0))
    if ck.errors:
        ck.partial = _partial(path, name, description, wmin, wmax, world_ok, floor_color,
                              ambient, boxes, meshes, lamps, start, emin, emax, guards, tuning)
        return None
    return Level(path=path, name=name, description=description, world_min=read_only(wmin),
                 world_max=read_only(wmax), floor_color=read_only(floor_color), ambient=float(ambient),
                 boxes=tuple(boxes), meshes=tuple(meshes), lamps=tuple(lamps),
                 player_start=read_only(start), exit_min=read_only(emin), exit_max=read_only(emax),
                 guards=tuple(guards), tuning=tuning)


def _partial(path, name, description, wmin, wmax, world_ok, floor_color, ambient, boxes,
             meshes, lamps, start, emin, emax, guards, tuning) -> Level:
    """What parsed of a level with errors, as a :class:`Level` for ``umbra level map``.

    Only the elements that passed their own checks are in it; a missing start or exit is
    None. Without a valid ``[world]`` the world is the box around what parsed (1 m
    margin, at most MAX_WORLD_SIZE a side), or 10 m x 10 m."""
    if not world_ok:
        pts = [np.asarray(q, float) for q in (start, emin, emax) if q is not None]
        pts += [b.min[[0, 2]] for b in boxes] + [b.max[[0, 2]] for b in boxes]
        pts += [np.asarray(m.bounds[0])[[0, 2]] for m in meshes]
        pts += [np.asarray(m.bounds[1])[[0, 2]] for m in meshes]
        pts += [np.asarray(lp.light.position)[[0, 2]] for lp in lamps]
        pts += [q for g in guards for q in g.patrol]
        if pts:
            pts = np.array(pts)
            wmin = pts.min(axis=0) - 1.0
            wmax = np.minimum(pts.max(axis=0) + 1.0, wmin + MAX_WORLD_SIZE)
        else:
            wmin, wmax = np.zeros(2), np.full(2, 10.0)
    return Level(path=path, name=name or path.stem, description=description or "",
                 world_min=read_only(wmin), world_max=read_only(wmax),
                 floor_color=read_only(floor_color if floor_color is not None else DEFAULT_FLOOR_COLOR),
                 ambient=float(ambient if ambient is not None else 0.05),
                 boxes=tuple(boxes), meshes=tuple(meshes), lamps=tuple(lamps),
                 player_start=None if start is None else read_only(start),
                 exit_min=None if emin is None else read_only(emin),
                 exit_max=None if emax is None else read_only(emax),
                 guards=tuple(guards), tuning=tuning if isinstance(tuning, Tuning) else Tuning())


def _read_level(ck: Checker, doc: dict, path: Path):
    name, description, ambient = path.stem, "", 0.05
    t = ck.table(doc, "level", "level")
    if t is not None:
        ck.keys(t, "level", _LEVEL_KEYS, required=("name",))
        name = ck.string(t, "name", "level") or path.stem
        description = ck.string(t, "description", "level", "", nonempty=False,
                                max_len=MAX_DESCRIPTION_LENGTH) or ""
        ambient = ck.number(t, "ambient", "level", 0.05, ge=0.0, le=1.0)
    return name, description, ambient


def _read_world(ck: Checker, doc: dict):
    world_ok = False
    wmin = wmax = None
    floor_color = np.array(DEFAULT_FLOOR_COLOR)
    t = ck.table(doc, "world", "world")
    if t is not None:
        ck.keys(t, "world", _WORLD_KEYS, required=("min", "max"))
        wmin = ck.vec(t, "min", "world", 2)
        wmax = ck.vec(t, "max", "world", 2)
        floor_color = ck.color(t, "floor_color", "world", DEFAULT_FLOOR_COLOR)
        if wmin is not None and wmax is not None:
            size = wmax - wmin
            if (size <= 0).any():
                ck.err("world", f"max {point_str(wmax)} must be greater than min {point_str(wmin)} "
                                f"on both axes")
            elif (size > MAX_WORLD_SIZE).any():
                ck.err("world", f"world is {format_number(size[0])} x {format_number(size[1])} m; "
                                f"at most {MAX_WORLD_SIZE:g} m per side is supported")
            else:
                world_ok = True
    return wmin, wmax, floor_color, world_ok


def _read_player(ck: Checker, doc: dict):
    t = ck.table(doc, "player", "player")
    if t is None:
        return None
    ck.keys(t, "player", ("start",), required=("start",))
    return ck.vec(t, "start", "player", 2)


def _read_exit(ck: Checker, doc: dict):
    t = ck.table(doc, "exit", "exit")
    if t is None:
        return None, None
    ck.keys(t, "exit", ("min", "max"), required=("min", "max"))
    emin = ck.vec(t, "min", "exit", 2)
    emax = ck.vec(t, "max", "exit", 2)
    if emin is None or emax is None:
        return None, None
    if ((emax - emin) <= 0).any():
        ck.err("exit", f"max {point_str(emax)} must be greater than min {point_str(emin)} on both axes")
        return None, None
    return emin, emax


def _read_boxes(ck: Checker, doc: dict, names: _Names, wmin, wmax, world_ok: bool) -> list:
    boxes = []
    for i, t in enumerate(ck.table_array(doc, "box")):
        p = f"box[{i}]"
        n0 = len(ck.errors)
        ck.keys(t, p, _BOX_KEYS, required=("name", "min", "max"))
        nm = ck.string(t, "name", p)
        bmin = ck.vec(t, "min", p, 3)
        bmax = ck.vec(t, "max", p, 3)
        col = ck.color(t, "color", p, DEFAULT_BOX_COLOR)
        names.claim(nm, p)
        if bmin is not None and bmax is not None:
            if ((bmax - bmin) <= 0).any():
                axes = ", ".join("xyz"[k] for k in range(3) if bmax[k] - bmin[k] <= 0)
                ck.err(p, f"max {point_str(bmax)} must be greater than min {point_str(bmin)} "
                          f"(zero or negative size along {axes})",
                       ("rect", (tuple(bmin[[0, 2]]), tuple(bmax[[0, 2]]))))
            elif bmax[1] <= 0:
                ck.err(p, f"box is entirely below the floor (max y = {format_number(bmax[1])})",
                       ("rect", (tuple(bmin[[0, 2]]), tuple(bmax[[0, 2]]))))
            elif world_ok and ((bmax[[0, 2]] < wmin).any() or (bmin[[0, 2]] > wmax).any()):
                ck.err(p, f"box {point_str(bmin)}-{point_str(bmax)} lies entirely outside the world",
                       ("rect", (tuple(bmin[[0, 2]]), tuple(bmax[[0, 2]]))))
        if bmin is not None and bmax is not None:
            ck.place_since(n0, ("rect", (tuple(bmin[[0, 2]]), tuple(bmax[[0, 2]]))))
        if len(ck.errors) == n0:
            boxes.append(Box(name=nm, min=read_only(bmin), max=read_only(bmax), color=read_only(col)))
    return boxes


def _lamp_direction(ck: Checker, t: dict, p: str, pos):
    has_dir, has_tgt = "direction" in t, "target" in t
    if has_dir and has_tgt:
        ck.err(p, "give either 'direction' or 'target', not both")
        return None
    if not has_dir and not has_tgt:
        ck.err(p, "missing required key 'direction' or 'target'")
        return None
    if has_dir:
        direction = ck.vec(t, "direction", p, 3)
        if direction is not None and np.linalg.norm(direction) == 0:
            ck.err(f"{p}.direction", "direction must not be the zero vector")
            return None
        return direction
    tgt = ck.vec(t, "target", p, 3)
    if tgt is None or pos is None:
        return None
    direction = tgt - pos
    if np.linalg.norm(direction) < 1e-9:
        ck.err(f"{p}.target", "target is the lamp's own position")
        return None
    return direction


def _read_lamps(ck: Checker, doc: dict, names: _Names) -> list:
    lamps = []
    for i, t in enumerate(ck.table_array(doc, "lamp")):
        p = f"lamp[{i}]"
        n0 = len(ck.errors)
        ck.keys(t, p, _LAMP_KEYS, required=("name", "position", "outer_angle", "range",
                                             "intensity"))
        nm = ck.string(t, "name", p)
        pos = ck.vec(t, "position", p, 3)
        direction = _lamp_direction(ck, t, p, pos)
        outer, inner = ck.angles(t, p)
        rng = ck.number(t, "range", p, gt=0.0, le=1000.0)
        inten = ck.number(t, "intensity", p, gt=0.0)
        col = ck.color(t, "color", p, DEFAULT_LAMP_COLOR)
        switch, on = _lamp_switch(ck, t, p)
        names.claim(nm, p)
        if pos is not None:
            ck.place_since(n0, ("point", (pos[0], pos[2])))
        if len(ck.errors) == n0 and all(v is not None for v in (pos, direction, outer, inner, rng, inten)):
            try:
                light = Spotlight(position=tuple(pos), direction=tuple(direction),
                                  outer_angle=math.radians(outer), inner_angle=math.radians(inner),
                                  range=rng, intensity=inten, color=tuple(col))
            except ValueError as exc:
                ck.err(p, f"invalid spotlight: {exc}")
                continue
            lamps.append(Lamp(name=nm, light=light,
                              switch=None if switch is None else read_only(switch), on=on))
    return lamps


def _lamp_switch(ck: Checker, t: dict, p: str):
    """A lamp's ``switch`` floor point (or None) and start state ``on`` (True unless set)."""
    switch = ck.vec(t, "switch", p, 2, default=None) if "switch" in t else None
    on = ck.boolean(t, "on", p, True)
    if "switch" in t and "position" not in t:
        ck.err(f"{p}.switch", "a switch needs its lamp's 'position'",
               None if switch is None else ("point", tuple(switch)))
    if on is False and "switch" not in t:
        ck.err(f"{p}.on", "a lamp without a 'switch' is always on (add switch = [x, z] "
                          "or remove 'on = false')")
    return switch, on


def _read_guards(ck: Checker, doc: dict, names: _Names) -> list:
    guards = []
    for i, t in enumerate(ck.table_array(doc, "guard")):
        p = f"guard[{i}]"
        n0 = len(ck.errors)
        ck.keys(t, p, _GUARD_KEYS, required=("name", "patrol"))
        nm = ck.string(t, "name", p)
        patrol = _patrol(ck, t.get("patrol", MISSING), f"{p}.patrol")
        mode = ck.choice(t, "mode", p, ("loop", "pingpong"), "loop")
        speed = ck.number(t, "speed", p, GUARD_DEFAULT_SPEED, gt=0.0, le=GUARD_MAX_SPEED)
        names.claim(nm, p)
        light = _guard_light(ck, t.get("light", {}), f"{p}.light")
        if patrol is not None:   # the guard's errors are marked at its first patrol point
            ck.place_since(n0, ("point", tuple(patrol[0])))
        if len(ck.errors) == n0 and patrol is not None and light is not None:
            guards.append(Guard(name=nm, patrol=read_only(patrol), mode=mode, speed=speed,
                                light=GuardLight(**light)))
    return guards


def _read_tuning(ck: Checker, doc: dict) -> Tuning:
    t = ck.table(doc, "tuning", "tuning", required=False)
    if t is None:
        return Tuning()
    tfields = [f.name for f in dc_fields(Tuning)]
    ck.keys(t, "tuning", tfields)
    values = {}
    for k in tfields:
        if k in t:
            lo, hi = TUNING_BOUNDS[k]
            if lo == 0.0 and k not in TUNING_MAY_BE_ZERO:
                v = ck.number(t, k, "tuning", gt=lo, le=hi)
            else:
                v = ck.number(t, k, "tuning", ge=lo, le=hi)
            if v is not None:
                values[k] = v
    tuning = Tuning(**values)
    if tuning.suspicious_at > tuning.alert_at:
        ck.err("tuning.suspicious_at", f"must be <= alert_at ({tuning.alert_at:g}), "
                                       f"got {tuning.suspicious_at:g}")
    if tuning.relight_seconds > tuning.search_time:
        # A guard standing at a switch is on the search clock (it gives up at search_time).
        ck.err("tuning.relight_seconds", f"must be <= search_time ({tuning.search_time:g}), "
                                         f"got {tuning.relight_seconds:g}")
    return tuning


def _patrol(ck: Checker, v, p: str):
    if v is MISSING:
        return None
    if not isinstance(v, list):
        ck.err(p, f"expected an array of [x, z] points, got {type_name(v)} {show_value(v)}")
        return None
    if len(v) < 2:
        ck.err(p, f"a patrol needs at least 2 points, got {len(v)}")
        return None
    if len(v) > MAX_PATROL_POINTS:
        ck.err(p, f"{len(v)} patrol points; at most {MAX_PATROL_POINTS} are allowed")
        return None
    pts, ok = [], True
    for k, q in enumerate(v):
        arr = ck.vector(q, f"{p}[{k}]", 2, "a point [x, z]")
        if arr is None:
            ok = False
        pts.append(arr)
    if not ok:
        return None
    pts = np.array(pts)
    for k in np.flatnonzero((np.abs(np.diff(pts, axis=0)) <= 1e-6).all(axis=1)) + 1:
        ck.err(f"{p}[{k}]", f"point {point_str(pts[k])} repeats the previous point",
               ("point", tuple(pts[k])))
        ok = False
    return pts if ok else None


def _guard_light(ck: Checker, t, p: str):
    if not isinstance(t, dict):
        ck.err(p, f"expected a table [guard.light], got {type_name(t)}")
        return None
    n0 = len(ck.errors)
    ck.keys(t, p, _GUARD_LIGHT_KEYS)
    d = GUARD_LIGHT_DEFAULTS
    inner_default = d["inner_angle"] if "outer_angle" not in t else MISSING
    outer, inner = ck.angles(t, p, d["outer_angle"], inner_default)
    out = dict(
        outer_angle=outer, inner_angle=inner,
        range=ck.number(t, "range", p, d["range"], gt=0.0, le=1000.0),
        intensity=ck.number(t, "intensity", p, d["intensity"], gt=0.0),
        height=ck.number(t, "height", p, d["height"], gt=0.0, le=3.0),
        pitch=ck.number(t, "pitch", p, d["pitch"], gt=-90.0, lt=90.0),
        color=ck.color(t, "color", p, d["color"]),
        sweep_angle=ck.number(t, "sweep_angle", p, d["sweep_angle"], ge=0.0, lt=90.0),
        sweep_period=ck.number(t, "sweep_period", p, d["sweep_period"], gt=0.0),
    )
    if len(ck.errors) != n0 or any(v is None for v in out.values()):
        return None
    for k in ("outer_angle", "inner_angle", "pitch", "sweep_angle"):
        out[k] = math.radians(out[k])
    out["color"] = read_only(out["color"])
    return out

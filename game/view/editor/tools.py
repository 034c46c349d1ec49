"""Mouse gestures on the map -> edits of the document (pure: floor coordinates in, no window).

A press picks what is under the mouse (the selection's handles first, then patrol
points, the start, lamps, meshes, the exit and the smallest box), a drag moves or
resizes it live inside one open change (:meth:`LevelDocument.begin`), and the release
commits that change, so one gesture is one undo step. On empty floor a drag adds a box;
a click with a guard (or one of its points) selected appends a patrol point after the
selected one. Positions snap to the grid (:attr:`Tools.grid` metres) unless ``free``
(the Alt key) is held.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from umbra.game.view.editor import scene

GRID_STEPS = (0.1, 0.25, 0.5, 1.0)
NEW_BOX_HEIGHT = 1.2
NEW_LAMP_HEIGHT = 2.9


@dataclass(frozen=True)
class Pick:
    """Something under the mouse: ``kind`` in box, start, exit, lamp, guard, mesh;
    ``index`` its table; ``part`` what of it (body, corner0..3, aim, outer, inner,
    range, point, remove); ``sub`` a patrol point's index."""

    kind: str
    index: int = 0
    part: str = "body"
    sub: int = -1


def _corners(lo, hi):
    return [np.array([lo[0], lo[1]]), np.array([hi[0], lo[1]]),
            np.array([hi[0], hi[1]]), np.array([lo[0], hi[1]])]


class Tools:
    """The editor's mouse state over one document."""

    def __init__(self, doc):
        self.doc = doc
        self.selection: Pick | None = None
        self.grid = 0.25
        self.drag = None          # (pick, press xz, moved?) while a button is down
        self.new_box = None       # (corner a, corner b) while dragging out a box
        self.message = None

    # -- snapping ---------------------------------------------------------------------
    def snap(self, v, free: bool = False):
        v = np.asarray(v, float)
        return v.copy() if free else np.round(v / self.grid) * self.grid

    def cycle_grid(self) -> float:
        self.grid = GRID_STEPS[(GRID_STEPS.index(self.grid) + 1) % len(GRID_STEPS)] \
            if self.grid in GRID_STEPS else GRID_STEPS[0]
        return self.grid

    # -- picking ----------------------------------------------------------------------
    def handles(self) -> list:
        """``(Pick, floor point)`` of the selection's handles."""
        s, doc, out = self.selection, self.doc, []
        if s is None:
            return out
        if s.kind == "box":
            for i, lo, hi in scene.boxes(doc):
                if i == s.index:
                    out += [(Pick("box", i, f"corner{k}"), c)
                            for k, c in enumerate(_corners(lo[[0, 2]], hi[[0, 2]]))]
        elif s.kind == "exit":
            r = scene.exit_rect(doc)
            if r is not None:
                out += [(Pick("exit", 0, f"corner{k}"), c) for k, c in enumerate(_corners(*r))]
        elif s.kind == "lamp":
            for lamp in scene.lamps(doc):
                if lamp.index == s.index:
                    out += [(Pick("lamp", s.index, k), p) for k, p in lamp.handles().items()]
        elif s.kind == "guard":
            for i, pts, _ in scene.guards(doc):
                if i == s.index:
                    out += [(Pick("guard", i, "remove", k), p + self.remove_offset)
                            for k, p in enumerate(pts)]
        return out

    remove_offset = np.array([0.45, -0.45])

    def pick(self, xz, tol: float) -> Pick | None:
        """What is under floor point ``xz`` (``tol`` metres: the hit radius)."""
        xz = np.asarray(xz, float)
        doc = self.doc
        near = lambda p: float(np.hypot(*(np.asarray(p) - xz))) <= tol   # noqa: E731
        for pk, p in self.handles():
            if near(p):
                return pk
        for i, pts, _ in scene.guards(doc):
            for k, p in enumerate(pts):
                if near(p):
                    return Pick("guard", i, "point", k)
        st = scene.start(doc)
        if st is not None and near(st):
            return Pick("start")
        for lamp in scene.lamps(doc):
            if near(lamp.position[[0, 2]]):
                return Pick("lamp", lamp.index)
        for i, p, _ in scene.meshes(doc):
            if near(p[[0, 2]]):
                return Pick("mesh", i)
        ex = scene.exit_rect(doc)
        if ex is not None and np.all(xz >= ex[0]) and np.all(xz <= ex[1]):
            return Pick("exit")
        inside = [(float(np.prod((hi - lo)[[0, 2]])), i) for i, lo, hi in scene.boxes(doc)
                  if lo[0] <= xz[0] <= hi[0] and lo[2] <= xz[1] <= hi[2]]
        return Pick("box", min(inside)[1]) if inside else None

    # -- gestures ---------------------------------------------------------------------
    def press(self, xz, tol: float, free: bool = False, whole: bool = False) -> None:
        """Button down at ``xz``; ``whole`` (Shift) on a patrol point drags the whole patrol."""
        xz = np.asarray(xz, float)
        self.message = None
        pk = self.pick(xz, tol)
        if whole and pk is not None and pk.kind == "guard" and pk.part == "point":
            self.selection = pk
            self.doc.begin(f"move guard[{pk.index}]")
            self.drag = (replace(pk, part="route"), xz, False, self.doc.patrol(pk.index))
            return
        if pk is not None and pk.part == "remove":
            self.doc.delete_patrol_point(pk.index, pk.sub)
            n = len(self.doc.patrol(pk.index))
            self.selection = Pick("guard", pk.index, "point", min(pk.sub, n - 1)) if n else None
            return
        if pk is not None:
            if pk.part in ("body", "point"):   # a handle keeps the selection it belongs to
                self.selection = pk
            self.doc.begin(self._label(pk))
            self.drag = (pk, xz, False, self._snapshot(pk))
        else:
            self.drag = (None, xz, False, None)
            self.new_box = (self.snap(xz, free), self.snap(xz, free))

    def motion(self, xz, tol: float, free: bool = False) -> None:
        if self.drag is None:
            return
        pk, p0, moved, snap0 = self.drag
        xz = np.asarray(xz, float)
        moved = moved or float(np.hypot(*(xz - p0))) > tol * 0.5
        self.drag = (pk, p0, moved, snap0)
        if not moved:
            return
        if pk is None:
            self.new_box = (self.new_box[0], self.snap(xz, free))
        else:
            self._apply(pk, snap0, p0, xz, free)

    def release(self, xz, tol: float, free: bool = False) -> None:
        if self.drag is None:
            return
        self.motion(xz, tol, free)
        pk, p0, moved, _ = self.drag
        self.drag = None
        if pk is not None:
            self.doc.commit()
            return
        a, b = self.new_box
        self.new_box = None
        if moved and abs(b[0] - a[0]) >= 0.1 and abs(b[1] - a[1]) >= 0.1:
            lo, hi = np.minimum(a, b), np.maximum(a, b)
            k = self.doc.add_table("box", {"name": self.doc.unique_name("box"),
                                           "min": [lo[0], 0.0, lo[1]],
                                           "max": [hi[0], NEW_BOX_HEIGHT, hi[1]]})
            self.selection = Pick("box", k)
        elif not moved and self.selection is not None and self.selection.kind == "guard":
            g = self.selection
            at = g.sub + 1 if g.part == "point" and g.sub >= 0 else len(self.doc.patrol(g.index))
            self.doc.insert_patrol_point(g.index, at, self.snap(xz, free))
            self.selection = Pick("guard", g.index, "point", at)
        elif not moved:
            self.selection = None

    @staticmethod
    def _label(pk: Pick) -> str:
        what = {"start": "player start", "exit": "exit zone"}.get(pk.kind, f"{pk.kind}[{pk.index}]")
        if pk.kind == "guard":
            what = f"guard[{pk.index}].patrol[{pk.sub}]"
        verb = "resize" if pk.part.startswith("corner") else (
            {"aim": "aim", "outer": "widen", "inner": "soften", "range": "reach"}.get(pk.part, "move"))
        return f"{verb} {what}"

    def _snapshot(self, pk: Pick):
        d = self.doc
        if pk.kind == "box":
            return d.get("box", pk.index, "min"), d.get("box", pk.index, "max")
        if pk.kind == "exit":
            return d.get("exit", "min"), d.get("exit", "max")
        if pk.kind == "start":
            return d.get("player", "start")
        if pk.kind == "guard":
            return d.get("guard", pk.index, "patrol", pk.sub)
        if pk.kind == "mesh":
            return d.get("mesh", pk.index, "position")
        if pk.kind == "lamp":
            lamp = next((l for l in scene.lamps(d) if l.index == pk.index), None)
            return (d.get("lamp", pk.index, "position"), d.get("lamp", pk.index, "target"),
                    None if lamp is None else lamp.floor_aim())
        return None

    def _apply(self, pk: Pick, snap0, p0, xz, free) -> None:
        d, delta = self.doc, xz - p0
        if pk.kind in ("box", "exit") and pk.part.startswith("corner"):
            lo, hi = (np.array(v, float) for v in snap0)
            ix = (0, 2) if pk.kind == "box" else (0, 1)
            c = self.snap(xz, free)
            k = int(pk.part[-1])
            fixed = _corners(lo[list(ix)], hi[list(ix)])[(k + 2) % 4]
            a, b = np.minimum(c, fixed), np.maximum(c, fixed)
            lo[ix[0]], lo[ix[1]], hi[ix[0]], hi[ix[1]] = a[0], a[1], b[0], b[1]
            keys = ("box", pk.index) if pk.kind == "box" else ("exit",)
            d.set((*keys, "min"), list(lo))
            d.set((*keys, "max"), list(hi))
        elif pk.kind in ("box", "exit"):
            lo, hi = (np.array(v, float) for v in snap0)
            ix = [0, 2] if pk.kind == "box" else [0, 1]
            shift = self.snap(lo[ix] + delta, free) - lo[ix]
            lo[ix] += shift
            hi[ix] += shift
            keys = ("box", pk.index) if pk.kind == "box" else ("exit",)
            d.set((*keys, "min"), list(lo))
            d.set((*keys, "max"), list(hi))
        elif pk.kind == "start":
            d.set(("player", "start"), list(self.snap(np.array(snap0, float) + delta, free)))
        elif pk.kind == "guard" and pk.part == "route":
            first = np.array(snap0[0], float)
            shift = self.snap(first + delta, free) - first
            d.set(("guard", pk.index, "patrol"), [list(np.array(p, float) + shift) for p in snap0])
        elif pk.kind == "guard":
            d.set(("guard", pk.index, "patrol", pk.sub),
                  list(self.snap(np.array(snap0, float) + delta, free)))
        elif pk.kind == "mesh":
            p = np.array(snap0, float)
            p[[0, 2]] = self.snap(p[[0, 2]] + delta, free)
            d.set(("mesh", pk.index, "position"), list(p))
        elif pk.kind == "lamp":
            self._apply_lamp(pk, snap0, delta, xz, free)

    def _apply_lamp(self, pk: Pick, snap0, delta, xz, free) -> None:
        d, i = self.doc, pk.index
        lamp = next((l for l in scene.lamps(d) if l.index == i), None)
        if lamp is None:
            return
        if pk.part == "body":
            pos, target = (np.array(v, float) if v is not None else None for v in snap0[:2])
            new = pos.copy()
            new[[0, 2]] = self.snap(pos[[0, 2]] + delta, free)
            d.set(("lamp", i, "position"), list(new))
            if target is not None:   # the lamp moves with its aim point
                target[[0, 2]] += new[[0, 2]] - pos[[0, 2]]
                d.set(("lamp", i, "target"), list(target))
        elif pk.part == "switch" and lamp.switch is not None:
            # The switch's floor point follows the mouse (on the grid unless free).
            d.set(("lamp", i, "switch"), [float(v) for v in self.snap(xz, free)])
        elif pk.part == "aim":
            a = snap0[2] + self.snap(delta, free)   # the aim moves by grid steps
            if lamp.aim_key == "target":
                t = np.array(d.get("lamp", i, "target"), float)
                d.set(("lamp", i, "target"), [a[0], t[1], a[1]])
            else:
                v = np.array([a[0], 0.0, a[1]]) - lamp.position
                if np.linalg.norm(v) > 1e-6:
                    d.set(("lamp", i, "direction"), list(np.round(v / np.linalg.norm(v), 3)))
        elif pk.part in ("outer", "inner"):
            aim = lamp.floor_aim()
            reach = float(np.linalg.norm(lamp.position - np.array([aim[0], 0.0, aim[1]])))
            across = abs(float(np.dot(xz - aim, lamp.side())))
            ang = round(min(max(math.degrees(math.atan2(across, max(reach, 1e-6))), 1.0), 89.0), 1)
            with d.change("cone"):
                if pk.part == "outer":
                    d.set(("lamp", i, "outer_angle"), ang)
                    if d.get("lamp", i, "inner_angle") is not None and lamp.inner > ang:
                        d.set(("lamp", i, "inner_angle"), ang)
                else:
                    d.set(("lamp", i, "inner_angle"), min(ang, lamp.outer))
        elif pk.part == "range":
            r = float(np.hypot(*(xz - lamp.position[[0, 2]])))
            d.set(("lamp", i, "range"), round(max(r, 0.5), 2 if free else 1))

    # -- keys -------------------------------------------------------------------------
    def delete_selection(self) -> None:
        s = self.selection
        if s is None:
            return
        if s.kind == "guard" and s.part == "point":
            if len(self.doc.patrol(s.index)) > 2:
                self.doc.delete_patrol_point(s.index, s.sub)
                self.selection = Pick("guard", s.index, "point", max(0, s.sub - 1))
                return
            self.message = "a patrol needs two points: Shift+Delete deletes the guard"
            return
        if s.kind in ("box", "lamp", "guard", "mesh"):
            self.doc.delete_table(s.kind, s.index)
            self.selection = None
        else:
            self.message = f"the {'player start' if s.kind == 'start' else 'exit zone'} cannot be deleted"

    def delete_guard(self) -> None:
        s = self.selection
        if s is not None and s.kind == "guard":
            self.doc.delete_table("guard", s.index)
            self.selection = None

    def reorder(self, step: int) -> None:
        """Move the selected patrol point ``step`` places along its patrol."""
        s = self.selection
        if s is None or s.kind != "guard" or s.part != "point":
            return
        n = len(self.doc.patrol(s.index))
        to = s.sub + step
        if 0 <= to < n:
            self.doc.move_patrol_point(s.index, s.sub, to)
            self.selection = replace(s, sub=to)

    def add_guard(self, xz, free: bool = False) -> None:
        p = self.snap(xz, free)
        k = self.doc.add_table("guard", {"name": self.doc.unique_name("guard"),
                                         "patrol": [list(p), list(p + [2.0, 0.0])],
                                         "mode": "pingpong"})
        self.selection = Pick("guard", k, "point", 1)

    def add_lamp(self, xz, free: bool = False) -> None:
        p = self.snap(xz, free)
        k = self.doc.add_table("lamp", {"name": self.doc.unique_name("lamp"),
                                        "position": [p[0], NEW_LAMP_HEIGHT, p[1]],
                                        "direction": [0.0, -1.0, 0.0], "outer_angle": 30.0,
                                        "inner_angle": 20.0, "range": 5.0, "intensity": 8.0})
        self.selection = Pick("lamp", k)

    def cancel(self) -> None:
        """Esc during a drag: drop it."""
        if self.drag is not None:
            if self.drag[0] is not None:
                self.doc.cancel()
            self.drag, self.new_box = None, None

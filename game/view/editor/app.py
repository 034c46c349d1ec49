"""The editor window: ``run(EditOptions)``. pygame, moderngl and the renderer are
imported inside functions (the window is the game's own: an OpenGL 4.3 context with
the HUD layer carrying everything pygame draws).

Each frame: events (window and ``--script``) -> tools / panel -> the base map is redrawn
when the document changed (not during a drag) and the coverage resubmitted -> the map
or the 3D view, the overlays and the panel -> flip. ``--script`` runs in lock step and
waits for the background coverage before drawing, so a scripted screenshot shows what
a user sees once it is done.
"""

from __future__ import annotations

import json
import math
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from umbra.game.view.editor import draw, scene
from umbra.game.view.editor.coverage import CoverageWorker
from umbra.game.view.editor.document import (DocumentError, LevelDocument, SaveRefused,
                                             find_autosave, new_level_text)
from umbra.game.view.editor.panel import PANEL_W, Panel, fields
from umbra.game.view.editor.tools import Tools


class EditError(RuntimeError):
    """A one-line failure of ``umbra edit`` (missing file, unwritable output)."""


@dataclass
class EditOptions:
    """What ``umbra edit`` asked for."""

    path: Path
    new: bool = False
    script: list = field(default_factory=list)
    frames: int | None = None
    save_as: Path | None = None
    size: tuple[int, int] = (1400, 820)
    screenshot_dir: Path = Path(".")
    screenshot_at_end: bool = False
    log_path: Path | None = None
    recover: str = "ask"             # autosave found: ask, yes, no
    autosave_seconds: float = 30.0
    coverage: bool = False           # overlay on at start
    coverage_cell: float = 0.5
    seeds: int = 20                  # fairness check episodes per policy
    seconds: float = 120.0


def open_document(opts: EditOptions) -> LevelDocument:
    if opts.new:
        if opts.path.exists():
            raise EditError(f"{opts.path}: already exists (umbra edit {opts.path} opens it)")
        if opts.path.suffix != ".toml":
            raise EditError(f"{opts.path}: a level file must end in .toml")
        name = opts.path.stem.replace("_", " ").replace("-", " ").capitalize() or "New level"
        return LevelDocument(new_level_text(name), opts.path, saved=False)
    try:
        return LevelDocument.open(opts.path)
    except DocumentError as exc:
        raise EditError(str(exc)) from None


def run(opts: EditOptions) -> dict:
    """Open the editor until it is closed (or ``opts.frames`` frames); returns the log.

    Raises
    ------
    EditError
        For a file that cannot be opened (before any window opens).
    umbra.game.view.window.NoDisplay
        When no window can be opened.
    """
    from umbra.game.view.window import NoDisplay, has_display, open_window

    doc = open_document(opts)
    if not has_display():
        raise NoDisplay("no display")
    window = open_window(opts.size, f"Umbra editor - {opts.path.name}")
    app = EditorApp(doc, window, opts)
    try:
        while app.frame():
            pass
    finally:
        log = app.finish()
    if opts.log_path is not None:
        opts.log_path.write_text(json.dumps(log, indent=1))
    return log


class EditorApp:
    """One editing session in an open window."""

    def __init__(self, doc: LevelDocument, window, opts: EditOptions):
        from umbra.game.view.hud import HudLayer

        self.doc, self.window, self.opts = doc, window, opts
        self.ctx = window.ctx
        self.size = tuple(window.size)
        self.hud = HudLayer(self.ctx, self.size)
        self.tools, self.panel = Tools(doc), Panel()
        self.script = list(opts.script)
        self.scripted = bool(opts.script) or opts.frames is not None
        self.n_frame, self.quit_armed, self.running = 0, False, True
        self.mode, self.show_coverage, self.show_walk = "map", opts.coverage, False
        self.stance, self.yaw = "walk", 0.0
        self.mouse_world = np.zeros(2)
        self.messages: list[str] = []
        self.message, self.message_until = None, 0.0
        self.prompt = None              # 'autosave' or 'save-as'
        self.coverage = CoverageWorker(cell=opts.coverage_cell)
        self.fair = None
        self.renderer = None
        self.built = None               # revision the base map shows
        self.mesh_bounds: dict = {}
        self.shots: list[str] = []
        self.played: list[dict] = []
        self.last_good = doc.validation.level
        self._offer_autosave()
        self.rebuild()

    # -- messages -------------------------------------------------------------------
    def say(self, text: str, seconds: float = 4.0) -> None:
        self.messages.append(text)
        self.message, self.message_until = text, _time.perf_counter() + seconds
        if self.scripted:
            self.message_until = float("inf")

    def _offer_autosave(self) -> None:
        text = find_autosave(self.doc.path)
        if text is None:
            return
        if self.opts.recover == "yes":
            self.doc.replace_text(text, "recover autosave")
            self.say("restored the autosave (Ctrl+Z goes back to the file)")
        elif self.opts.recover == "no":
            self.doc.discard_autosave()
            self.say("discarded the autosave")
        else:
            self.prompt = "autosave"
            self.say("an autosave with unsaved changes exists: Y restores it, N discards it",
                     float("inf"))

    # -- the loop ---------------------------------------------------------------------
    def frame(self) -> bool:
        import pygame

        self.handle_window_events()
        self.handle_script()
        self.update()
        self.draw()
        last = self.opts.frames is not None and self.n_frame + 1 >= self.opts.frames
        if last and self.opts.screenshot_at_end:
            self.screenshot()
        self.window.flip()
        self.n_frame += 1
        if not self.scripted:
            pygame.time.wait(15)
        return self.running and not last

    def update(self) -> None:
        doc = self.doc
        if doc.validation.level is not None:
            self.last_good = doc.validation.level
        if self.built != doc.revision and not doc.in_change:
            self.rebuild()
        if self.fair is not None:
            self.fair.poll()
            if self.scripted and self.fair.running:
                self.fair.wait()
            if self.fair.result is not None and not getattr(self.fair, "reported", False):
                self.fair.reported = True
                self.say(f"fairness: {self.fair.result['line']}", 8.0)
            elif self.fair.error and not getattr(self.fair, "reported", False):
                self.fair.reported = True
                self.say(self.fair.error, 8.0)
        if self.scripted and (self.show_coverage or self.show_walk) and self.coverage.pending:
            self.coverage.wait()
        if not self.scripted:
            if doc.autosave(every=self.opts.autosave_seconds):
                self.say("autosaved", 1.5)

    def rebuild(self) -> None:
        v = self.doc.validation
        world = scene.world_rect(self.doc) or (np.zeros(2), np.full(2, 10.0))
        area = (self.size[0] - PANEL_W, self.size[1])
        scale = draw.fit_scale(world, area)
        self.base, drawn = draw.base_map(v, self.doc.path, scale)
        self.view = draw.MapView(drawn, scale)
        self.built = self.doc.revision
        self.overlay = self.walk = None
        for lvl in (v.level, v.partial):
            for m in getattr(lvl, "meshes", ()) or ():
                from umbra.game.level.walkgrid import mesh_footprint

                self.mesh_bounds[m.name] = mesh_footprint(m.name, m.vertices).polygon
        if v.ok:
            self.coverage.submit(self.doc.revision, v.level)

    # -- events ---------------------------------------------------------------------
    def handle_window_events(self) -> None:
        import pygame

        for ev in pygame.event.get():
            if ev.type == pygame.QUIT:
                self.running = False
            elif ev.type == pygame.VIDEORESIZE:
                self.resize((max(ev.w, 400 + PANEL_W), max(ev.h, 300)))
            elif ev.type == pygame.KEYDOWN:
                self.key(pygame.key.name(ev.key), _mods(ev.mod), ev.unicode)
            elif ev.type in (pygame.MOUSEBUTTONDOWN, pygame.MOUSEBUTTONUP, pygame.MOUSEMOTION):
                action = {pygame.MOUSEBUTTONDOWN: "down", pygame.MOUSEBUTTONUP: "up"}.get(ev.type, "move")
                button = getattr(ev, "button", 1)
                if action != "move" and button not in (1, 3):
                    continue
                self.mouse(action, ev.pos, button, _mods(pygame.key.get_mods()))

    def handle_script(self) -> None:
        while self.script and self.script[0].frame <= self.n_frame:
            ev = self.script.pop(0)
            if ev.kind == "key" and ev.down:
                self.key(ev.key, ev.mods, "", play=ev.play)
            elif ev.kind == "mouse":
                px = ev.px if ev.px is not None else tuple(self.view.to_px(ev.at))
                self.mouse(ev.action, px, ev.button, ev.mods)
            elif ev.kind == "text":
                if self.panel.focus is not None or self.prompt == "save-as":
                    self.panel.type(ev.text)

    def resize(self, size) -> None:
        self.size = tuple(size)
        self.hud.resize(self.size)
        self.built = None
        if self.renderer is not None:
            self.renderer.release()
            self.renderer = None

    def mouse(self, action: str, px, button: int, mods) -> None:
        px = np.asarray(px, float)
        if px[0] >= self.size[0] - PANEL_W:
            if action == "down" and self.panel.click(tuple(int(v) for v in px), self.doc):
                return
            return
        xz = self.view.to_world(px)
        self.mouse_world = xz
        if self.mode != "map":
            return
        tol, free = self.view.tol(), "alt" in mods
        if action == "down" and button == 1:
            self.panel.focus = None
            self.tools.press(xz, tol, free, whole="shift" in mods)
        elif action == "move":
            self.tools.motion(xz, tol, free)
        elif action == "up" and button == 1:
            self.tools.release(xz, tol, free)
        if self.tools.message:
            self.say(self.tools.message)
            self.tools.message = None

    def key(self, name: str, mods, char: str = "", play=()) -> None:
        """One key press (down)."""
        if self.panel.focus is not None or self.prompt == "save-as":
            if self.type_key(name, mods, char):
                return
        if self.prompt == "autosave" and name in ("y", "n"):
            return self.answer_autosave(name == "y")
        try:
            self.shortcut(name, mods, play)
        except DocumentError as exc:
            self.say(str(exc))
        if name != "escape":
            self.quit_armed = False

    def type_key(self, name: str, mods, char: str) -> bool:
        """Keys while a field (or the save-as path) is being typed; True when used."""
        p = self.panel
        if name in ("return", "enter"):
            if self.prompt == "save-as":
                self.prompt = None
                self.save(Path(p.buffer.strip()))
            else:
                err = p.commit(self.doc)
                if err:
                    self.say(err)
            p.focus, p.buffer = None, ""
        elif name == "escape":
            p.focus, p.buffer, self.prompt = None, "", None if self.prompt == "save-as" else self.prompt
        elif name == "backspace":
            p.backspace()
        elif name == "tab":
            p.next_field(self.doc)
        elif char and char.isprintable() and not ({"ctrl", "alt"} & set(mods)):
            p.type(char)
        else:
            return False
        return True

    def shortcut(self, name: str, mods, play=()) -> None:
        ctrl, shift = "ctrl" in mods, "shift" in mods
        t, d = self.tools, self.doc
        if ctrl and (name == "y" or (name == "z" and shift)):
            self.say(f"redo: {d.redo()}" if d.redo_stack else "nothing to redo")
        elif ctrl and name == "z":
            t.cancel()
            self.say(f"undo: {d.undo()}" if d.undo_stack else "nothing to undo")
        elif ctrl and name == "s":
            self.save(None, force=shift)
        elif name == "f2":
            self.prompt, self.panel.buffer, self.panel.fresh = "save-as", str(d.path), True
        elif name in ("delete", "backspace"):
            t.delete_guard() if shift else t.delete_selection()
        elif name == "g":
            t.add_guard(self.mouse_world)
        elif name == "l":
            t.add_lamp(self.mouse_world)
        elif name in ("[", "]"):
            t.reorder(-1 if name == "[" else 1)
        elif name == "f3":
            self.say(f"grid step {t.cycle_grid():g} m")
        elif name == "tab":
            self.panel.next_field(d)
        else:
            self.view_key(name, mods, play)

    def view_key(self, name: str, mods, play=()) -> None:
        if name == "o":
            self.show_coverage = not self.show_coverage
        elif name == "k":
            self.stance = "sneak" if self.stance == "walk" else "walk"
        elif name == "w":
            self.show_walk = not self.show_walk
        elif name == "f4":
            self.mode = "3d" if self.mode == "map" else "map"
        elif name in ("q", "e"):
            self.yaw += (-1 if name == "q" else 1) * math.radians(15)
        elif name == "f":
            self.check_fairness()
        elif name == "p":
            self.play(play)
        elif name == "f12":
            self.screenshot()
        elif name == "escape":
            self.escape()

    def escape(self) -> None:
        if self.tools.drag is not None:
            self.tools.cancel()
        elif self.tools.selection is not None:
            self.tools.selection = None
        elif self.doc.dirty and not self.quit_armed:
            self.quit_armed = True
            self.say("unsaved changes: Esc again quits (the autosave keeps them)")
        else:
            self.running = False

    def answer_autosave(self, restore: bool) -> None:
        from umbra.game.view.editor.document import find_autosave as found

        self.prompt = None
        if restore:
            self.doc.replace_text(found(self.doc.path) or self.doc.text, "recover autosave")
            self.say("restored the autosave (Ctrl+Z goes back to the file)")
        else:
            self.doc.discard_autosave()
            self.say("discarded the autosave")

    # -- actions --------------------------------------------------------------------
    def save(self, path=None, force: bool = False) -> bool:
        try:
            out = self.doc.save(path, force=force)
        except SaveRefused as exc:
            self.say(str(exc), 8.0)
            if exc.reason == "read-only":
                self.prompt = "save-as"
                self.panel.buffer, self.panel.fresh = str(_sibling(self.doc.path)), True
            return False
        self.say(f"saved {out}")
        return True

    def check_fairness(self) -> None:
        from umbra.game.view.editor.fairness import FairnessCheck

        if not self.doc.validation.ok:
            self.say("fairness: fix the errors first")
            return
        if self.fair is not None and self.fair.running:
            self.fair.cancel()
        self.fair = FairnessCheck(self.doc.text, self.doc.path, self.opts.seeds, self.opts.seconds)
        self.say("fairness check running (level check --beatable)")

    def play(self, script=()) -> None:
        """The current, unsaved state in the game window; back here when play quits.

        It plays on the compiled step, as ``umbra play`` does: the kernels are warmed up
        behind the loading screen first (a fresh install compiles them once, ~15 s;
        later they load from the disk cache, or are already in memory from the coverage
        overlay), so no frame of play waits. ``UMBRA_STEP=reference`` plays the
        reference step instead, with no warm-up."""
        from umbra.engine.gl.settings import PRESETS
        from umbra.game.view.loading import warm_up_window
        from umbra.game.view.session import PlayOptions, Session
        from umbra.game.world import Arena

        level = self.doc.validation.level
        if level is None:
            self.say("cannot play: the level has errors")
            return
        if warm_up_window(self.window, self.hud, f"Umbra - {level.name}") is None:
            self.say("play cancelled while loading")   # the window's close button
            return
        opts = PlayOptions(level_path=self.doc.path, quality="low", script=list(script),
                           frames=1200 if self.scripted else None,
                           screenshot_dir=self.opts.screenshot_dir, lockstep=self.scripted)
        settings = PRESETS["low"].with_(width=self.size[0], height=self.size[1])
        session = Session(opts, self.window, settings, Arena.from_level(level))
        try:
            while session.frame():
                pass
        finally:
            session.renderer.release()
        self.ctx.screen.viewport = (0, 0, *self.size)
        self.shots += session.shots
        self.played.append({"status": session.world.status, "frames": session.n_frame,
                            "shots": session.shots})
        self.say(f"back from play ({session.world.status} after {session.n_frame} frames)")

    def screenshot(self) -> None:
        self.window.counter += 1
        path = self.opts.screenshot_dir / f"edit-{self.doc.path.stem}-{self.window.counter:03d}.png"
        err = self.window.save_screen(path)
        if err is not None:
            self.say(f"screenshot failed: {err}")
        else:
            self.shots.append(str(path))

    # -- drawing --------------------------------------------------------------------
    def draw(self) -> None:
        import pygame

        surf = self.hud.surface
        surf.fill((0, 0, 0, 0))
        map_w = self.size[0] - PANEL_W
        if self.mode == "3d":
            self.draw_3d(map_w)
        else:
            self.ctx.screen.use()
            self.ctx.clear(0.0, 0.0, 0.0, 1.0)
            surf.fill((24, 26, 30, 255), pygame.Rect(0, 0, map_w, self.size[1]))
            surf.blit(self.base, (0, 0))
            self.draw_overlays(surf, map_w)
        self.panel.set_rows(fields(self.doc, self.tools.selection))
        self.panel.draw(surf, pygame.Rect(map_w, 0, PANEL_W, self.size[1]), self)
        self.draw_bar(surf, map_w)
        self.ctx.screen.viewport = (0, 0, *self.size)
        self.hud.draw(self.ctx.screen)

    def draw_overlays(self, surf, map_w: int) -> None:
        res = self.coverage.result
        cov = res[1] if res is not None and res[0] == self.built else None
        size = (map_w, self.size[1])
        if cov is not None and self.show_coverage:
            if self.overlay is None or self.overlay[0] != self.stance:
                self.overlay = (self.stance, draw.coverage_surface(cov, self.view, self.stance, size))
            surf.blit(self.overlay[1], (0, 0))
        if cov is not None and self.show_walk:
            if self.walk is None:
                self.walk = draw.walk_surface(cov, self.view, size)
            surf.blit(self.walk, (0, 0))
        draw.draw_mesh_failures(surf, self.view, self.doc, self.doc.validation, self.mesh_bounds)
        if self.fair is not None and self.fair.result is not None:
            draw.draw_route(surf, self.view, self.fair.result["route"], self.fair.result["route_won"])
        draw.draw_selection(surf, self.view, self.tools)

    def draw_3d(self, map_w: int) -> None:
        from umbra.engine.gl.renderer import standard_renderer
        from umbra.engine.gl.settings import PRESETS
        from umbra.game.view.scene import build_frame, default_camera

        level = self.last_good
        self.ctx.screen.use()
        self.ctx.clear(0.0, 0.0, 0.0, 1.0)
        if level is None:
            return
        if self.renderer is None:
            self.renderer = standard_renderer(self.ctx, PRESETS["low"].with_(width=map_w, height=self.size[1]))
        cam = default_camera(level)
        centre = np.array([(level.world_min[0] + level.world_max[0]) / 2, 0.0,
                           (level.world_min[1] + level.world_max[1]) / 2])
        eye = np.asarray(cam.eye, float) - centre
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        eye = centre + np.array([c * eye[0] + s * eye[2], eye[1], -s * eye[0] + c * eye[2]])
        cam = type(cam)(eye=tuple(eye), target=cam.target, fov_y=cam.fov_y, near=cam.near, far=cam.far)
        self.renderer.render(build_frame(level, cam, self.n_frame / 60.0,
                                         player_xz=level.player_start))
        self.ctx.screen.viewport = (0, 0, map_w, self.size[1])
        self.renderer.blit(self.ctx.screen)

    def draw_bar(self, surf, map_w: int) -> None:
        """The bottom line over the map: mouse position, grid, message."""
        import pygame

        font = pygame.font.Font(None, 20)
        y = self.size[1] - 22
        pygame.draw.rect(surf, (0, 0, 0, 170), pygame.Rect(0, y - 2, map_w, 24))
        x, z = self.mouse_world
        text = f"({x:.2f}, {z:.2f}) m   grid {self.tools.grid:g} m"
        if self.mode == "3d":
            text += "   3D view (F4: map, Q/E: turn)"
        surf.blit(font.render(text, True, (220, 220, 220)), (8, y + 2))
        if self.prompt == "save-as":
            msg = f"save as: {self.panel.buffer}_  (Enter saves, Esc cancels)"
        else:
            msg = self.message if _time.perf_counter() < self.message_until else None
        if msg:
            img = font.render(msg, True, (255, 230, 140))
            surf.blit(img, (max(8, map_w - img.get_width() - 8), y + 2))

    def status_lines(self, surf, x: int, y: int, font) -> int:
        """Coverage and fairness status in the panel; returns the next y."""
        import pygame

        from umbra.game.view.editor.panel import DIM, TEXT

        res = self.coverage.result
        if not self.doc.validation.ok:
            line = "coverage: waits for a valid level"
        elif self.coverage.pending or res is None or res[0] != self.built:
            line = f"coverage: computing {100 * self.coverage.progress:.0f} %"
        else:
            line = (f"coverage ({'on' if self.show_coverage else 'off'}, {self.stance}): "
                    f"one cycle {res[1].cycle:.1f} s; magenta = seen part of it")
        surf.blit(font.render(line, True, TEXT if self.show_coverage else DIM), (x, y))
        y += 18
        if self.show_coverage:
            for i in range(200):   # the overlay's colour scale, 0 .. 100 % of the cycle
                a = (50 + 150 * (i + 1) / 200) / 255
                c = tuple(int(24 * (1 - a) + v * a) for v in draw.SEEN)
                pygame.draw.line(surf, c, (x + 40 + i, y), (x + 40 + i, y + 10))
            surf.blit(font.render("0 %", True, DIM), (x, y - 1))
            surf.blit(font.render("100 % seen", True, DIM), (x + 246, y - 1))
            y += 16
        if self.coverage.error:
            surf.blit(font.render(self.coverage.error[:60], True, (255, 90, 90)), (x, y))
            y += 18
        f = self.fair
        if f is not None:
            bar = pygame.Rect(x, y + 2, PANEL_W - 30, 10)
            pygame.draw.rect(surf, (70, 70, 80), bar)
            pygame.draw.rect(surf, (110, 230, 130), bar.inflate(0, 0).clip(
                pygame.Rect(bar.x, bar.y, int(bar.width * f.progress), bar.height)))
            y += 16
            if f.running:
                surf.blit(font.render(f"fairness: {f.stage or 'starting'} ...", True, TEXT), (x, y))
                y += 16
            elif f.result is not None:
                y = self._fair_lines(surf, x, y, font, f.result)
            else:
                surf.blit(font.render(f.error[:60], True, (255, 90, 90)), (x, y))
                y += 16
        return y + 4

    def _fair_lines(self, surf, x, y, font, r) -> int:
        n = r["episodes"]
        c = r["counts"]
        lines = [(f"planner escapes {c['planner']}/{n}, rush caught {c['rush']}/{n}", None),
                 (f"idle caught {c['idle']}/{n}, random escapes {c['random']}/{n}", None),
                 ("fair" if r["fair"] else ("beatable, not fair" if r["beatable"] else "NOT beatable"),
                  (110, 230, 130) if r["fair"] else (255, 90, 90))]
        lines += [(f"- {m}"[:64], (255, 160, 90)) for m in r["failures"]]
        for text, col in lines:
            surf.blit(font.render(text, True, col or (232, 232, 232)), (x, y))
            y += 16
        return y

    # -- the end --------------------------------------------------------------------
    def finish(self) -> dict:
        """Save-as if asked, keep an autosave of unsaved work, release; the log."""
        saved = None
        if self.opts.save_as is not None:
            self.doc.commit()
            if self.save(self.opts.save_as):
                saved = str(self.opts.save_as)
        if self.doc.dirty and saved is None:
            self.doc.autosave(now=float("inf"), every=0.0)
        self.coverage.close()
        if self.fair is not None:
            self.fair.cancel()
        if self.renderer is not None:
            self.renderer.release()
        self.window.close()
        v = self.doc.validation
        return {"level": str(self.doc.path), "frames": self.n_frame, "saved_as": saved,
                "view": {"origin": self.view.origin.tolist(), "scale": self.view.scale,
                         "margin": self.view.margin.tolist()}, "size": list(self.size),
                "errors": list(v.errors), "messages": self.messages, "screenshots": self.shots,
                "dirty": self.doc.dirty, "undo": [u[0] for u in self.doc.undo_stack],
                "selection": None if self.tools.selection is None else list(
                    self.tools.selection.__dict__.values()),
                "played": self.played,
                "fairness": None if self.fair is None else self.fair.result,
                "fairness_stages": None if self.fair is None else self.fair.stages}


def _mods(mod: int) -> frozenset:
    import pygame

    out = set()
    if mod & pygame.KMOD_CTRL:
        out.add("ctrl")
    if mod & pygame.KMOD_SHIFT:
        out.add("shift")
    if mod & pygame.KMOD_ALT:
        out.add("alt")
    return frozenset(out)


def _sibling(path: Path) -> Path:
    """A writable-looking name beside a read-only file: ``x-copy.toml``."""
    return path.with_name(f"{path.stem}-copy{path.suffix}")

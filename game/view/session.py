"""The game window: pygame + an OpenGL 4.1+ core context, the renderer, camera and HUD.

Only this module of :mod:`game` touches pygame, moderngl or :mod:`umbra.engine.gl`, and only
inside functions, so ``import umbra.game.view.session`` (and everything else in ``game``) works where
no OpenGL or display exists. The pure parts (camera, key mapping, scripts, projection)
are plain numpy functions at module level and are tested without a window.

The loop::

    events (window + scripted) -> Inputs -> step() k times (FixedClock) -> camera
      -> umbra.game.view.scene.frame_of -> Renderer.render -> the window pass (the view
      scaled up: Renderer.blit) -> HUD painted and blended on its tiles -> glFlush
      -> [the next frame's events ... frame_of] -> flip

(the next frame's Python runs while llvmpipe rasterises this one, ``Session.frame``;
``UMBRA_PLAY_OFF=overlap`` prepares each frame at its start instead). A view drawn at
the window's size is drawn into the window by its last pass (``Renderer.render(present=)``;
``UMBRA_PLAY_OFF=present``: into ``final``, then copied).

With ``--script`` or ``--frames`` the loop runs in lock step (exactly one fixed step
per drawn frame), so a scripted run does the same thing on any machine at any frame
rate; interactive play uses the real-time accumulator.

With ``--replay`` (:attr:`PlayOptions.replay`, rows from ``umbra sim --save-inputs``)
the movement comes from the file instead of the keys: exactly
:attr:`PlayOptions.steps_per_frame` rows are stepped per drawn frame (4 from the
command line), never wall time, with the same ``umbra.game.world.step`` and ``dt`` as
:func:`umbra.game.sim.replay_inputs`, so the window's world is bit-identical to the headless
one. The keys still turn the camera, pause, restart the replay and take screenshots.
"""

from __future__ import annotations

import json
import os
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from umbra.game.level import load_level
from umbra.game.view.frame_parts import FrameParts
from umbra.game.view.camera import (CAMERA_TURN_RATE, camera_focus, camera_occluders, follow_camera,
                               start_yaw)
from umbra.game.view.hud import DEBUG_VIEWS, HudLayer, draw_hud, light_meter_fraction
from umbra.game.view.keys import ROTATE_LEFT_KEYS, ROTATE_RIGHT_KEYS, inputs_from_keys
from umbra.game.view.reload import reload_level
from umbra.game.view.replay import Replay
from umbra.game.view.scene import frame_of
from umbra.game.view.window import NoDisplay, OldOpenGL, Window, has_display, open_window  # noqa: F401 (re-exported)
from umbra.game.world import Arena, FixedClock, new_world, step


class PlayOutputError(RuntimeError):
    """The screenshot folder or the log cannot be written (the CLI reports it in one line)."""


class BadRenderOverride(ValueError):
    """``UMBRA_RENDER`` names an unknown field or a bad value (one line; the CLI reports it)."""


@dataclass
class PlayOptions:
    """What ``umbra play`` asked for."""

    level_path: Path
    quality: str = "medium"
    size: tuple[int, int] | None = None
    script: list = field(default_factory=list)
    frames: int | None = None
    screenshot_dir: Path = Path(".")
    log_path: Path | None = None
    seed: int = 0
    lockstep: bool = False
    view: str = "final"
    screenshot_at_end: bool = False
    replay: np.ndarray | None = None   # (T, 4) input rows (umbra.game.sim.load_inputs)
    steps_per_frame: int = 1           # rows stepped per drawn frame in replay mode
    exit_on_end: bool = False          # quit END_HOLD_FRAMES frames after the episode ends
    watch: bool = False                # reload (as F5) when the level or a mesh file is saved
    fps: float = 30.0                  # adaptive internal resolution holds this (0: off)
    leave: str = "quit"                # what Esc in the pause does, as the HUD says it


OFF_ENV = "UMBRA_PLAY_OFF"
"""Comma-separated play-loop behaviours to turn off (the way before; bench/play_fps.py
compares): ``overlap`` (prepare each frame at its start, not between the flush and the
flip), ``present`` (the final image always drawn into ``final`` and copied to the window)."""
END_HOLD_FRAMES = 12      # lock step: frames still drawn after the end (message, camera settles)
END_HOLD_SECONDS = 2.0    # real time: the same, interactively


def run(opts: PlayOptions) -> dict:
    """Open the window and play until quit (or ``opts.frames`` frames); returns the log.

    Raises
    ------
    NoDisplay
        When no window with an OpenGL 4.1+ core context can be opened (:class:`OldOpenGL`
        when the machine's OpenGL is older: the message names both versions).
    BadRenderOverride
        When ``UMBRA_RENDER`` (:mod:`umbra.game.view.overrides`) cannot be applied.
    PlayOutputError
        When the screenshot folder cannot be made (before the window opens) or
        ``opts.log_path`` cannot be written after the session.
    umbra.game.level.LevelError
        When the level does not load at start (later reloads report on screen).
    """
    if not has_display():
        raise NoDisplay("no display")
    level = load_level(opts.level_path)   # a bad level fails before any window opens
    try:  # an unusable screenshot folder too
        opts.screenshot_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise PlayOutputError(f"cannot create screenshot folder {opts.screenshot_dir}: "
                              f"{exc.strerror or exc}") from None
    from umbra.engine.gl.settings import PRESETS

    from umbra.game.view.overrides import RENDER_ENV, with_overrides

    try:   # UMBRA_RENDER: fields changed from the preset's (bench/play_fps.py's variants)
        settings = with_overrides(PRESETS[opts.quality], os.environ.get(RENDER_ENV))
    except ValueError as exc:
        raise BadRenderOverride(str(exc)) from None
    size = opts.size or (settings.width, settings.height)
    window = open_window(size, f"Umbra - {level.name}")
    if opts.quality != "low" and window.software and opts.fps <= 0:
        # Software rasterisation runs the default preset at ~7 fps; say how to get ~17.
        print(f"umbra play: software OpenGL ({window.gl_renderer}); --quality low plays smoother",
              file=sys.stderr)
    from umbra.game.view.loading import warm_up_window

    warm_s = warm_up_window(window, HudLayer(window.ctx, window.size), f"Umbra - {level.name}")
    if warm_s is None:   # closed while loading
        window.close()
        return {"status": "quit", "level": level.name, "frames": [], "warm_up_s": None}
    from umbra.game.view.level_hooks import solo_hooks   # sound, noise rings, hints

    session = Session(opts, window, settings.with_(width=size[0], height=size[1]),
                      Arena.from_level(level), solo_hooks(opts.level_path))
    try:
        while session.frame():
            pass
    finally:
        log = session.log()
        log["warm_up_s"] = warm_s
        session.close()
    if opts.log_path is not None:
        try:
            opts.log_path.parent.mkdir(parents=True, exist_ok=True)
            opts.log_path.write_text(json.dumps(log))
        except OSError as exc:
            raise PlayOutputError(f"cannot write log {opts.log_path}: {exc.strerror or exc}") from None
    return log


class Session:
    """One play session in an open window: the world, the keys, the camera, the HUD.

    :meth:`frame` runs one iteration of the loop (events, steps, draw, flip) and says
    whether to go on; :meth:`log` is what :func:`run` returns.
    """

    def __init__(self, opts: PlayOptions, window: Window, settings, arena: Arena, hooks=None):
        from umbra.engine.gl.renderer import standard_renderer

        # The game around the level (umbra.game.view.app) listens in through hooks:
        # every step, keys the session does not handle, and extra HUD drawing.
        self.hooks = hooks
        self.quit_requested = False   # the window was closed (not just the level left)
        self.opts, self.window, self.ctx = opts, window, window.ctx
        self.size = window.size
        from umbra.engine.gl.adaptive import AdaptiveScale

        # Play adapts the 3D view's resolution to hold opts.fps (also a timed --frames
        # run); scripted and replayed runs keep the window's size, reproducibly.
        lock = opts.lockstep or bool(opts.script) or opts.replay is not None
        self.adaptive = AdaptiveScale(0.0 if lock else opts.fps)
        self.renderer = standard_renderer(self.ctx, settings)
        self.hud = HudLayer(self.ctx, self.size)
        self.ctx.screen.viewport = (0, 0, *self.size)
        self.arena = arena
        self.clock = FixedClock()
        self.replay = Replay.of(opts)
        self.lockstep = (opts.lockstep or bool(opts.script) or opts.frames is not None
                         or self.replay is not None)
        self.script = list(opts.script)
        self.held: set[str] = set()
        self.view_idx = DEBUG_VIEWS.index(opts.view) if opts.view in DEBUG_VIEWS else 0
        self.show_sight = False
        self.end_banner = True       # False for the results screen's background (App.grab)
        self.paused = False
        self.error = None
        self.message, self.message_until = None, 0.0
        self.shots: list[str] = []
        self.frames_log: list[dict] = []
        self.frame_times: list[float] = []
        self.pending_shot = False
        self.n_frame = 0
        self.last = _time.perf_counter()
        self.fps_smooth = None
        self.parts = FrameParts(finish=self.ctx.finish)   # each part's time, into the log
        off = {w.strip() for w in os.environ.get(OFF_ENV, "").split(",")}
        self.overlap = "overlap" not in off
        self.present = "present" not in off   # the view at window size drawn into it directly
        self.prepared = None      # the next frame's (camera, description), made before the flip
        self.restart()

    # -- state changes ------------------------------------------------------------------
    def restart(self, world=None) -> None:
        """A fresh world of the current arena (R, start, reload), or ``world`` if given."""
        self.world = new_world(self.arena, seed=self.opts.seed) if world is None else world
        self.renderer.reset_history()   # a new start (or a reloaded level): nothing to reproject
        self.yaw = start_yaw(self.arena.level)
        self.prev_eye = None
        self.end_at = None        # (frame, wall time) when the episode ended / the replay ran out
        if self.replay is not None:
            self.replay.index = 0

    def say(self, message: str, seconds: float) -> None:
        self.message, self.message_until = message, _time.perf_counter() + seconds

    def watch_files(self) -> None:
        """``--watch``: reload as F5 does when the level file or a mesh file changed."""
        if self.opts.watch:
            from umbra.game.level.watch import FileWatch

            if getattr(self, "file_watch", None) is None:
                self.file_watch = FileWatch(self.opts.level_path)
            elif self.file_watch.changed():
                self.reload()

    def reload(self) -> None:
        new_arena, new_w, err = reload_level(self.arena.level.path, self.opts.seed)
        if err is not None:
            self.error = err
            return
        self.arena, self.error = new_arena, None
        self.restart(new_w)   # reload_level already built the fresh world
        self.say("level reloaded", 2.0)

    def key_down(self, name: str) -> bool:
        """Handle an action key; returns False to quit."""
        if self.paused:
            if name == "escape":
                return False
            if name == "f12":              # a screenshot of the pause, still paused
                self.pending_shot = True
            elif name == "m" and self.hooks is not None:
                self.hooks.on_key(self, name)   # mute without resuming
            else:
                self.paused = False
            return True
        if name == "escape":
            self.paused = True
        elif name == "r":
            self.restart()
        elif name == "f5":
            self.reload()
        elif name == "f1":
            self.view_idx = (self.view_idx + 1) % len(DEBUG_VIEWS)
        elif name == "v":   # guards' sight outlines on the floor
            self.show_sight = not self.show_sight
        elif name == "f12":
            self.pending_shot = True
        elif self.hooks is not None:
            self.hooks.on_key(self, name)
        return True

    # -- one frame ------------------------------------------------------------------------
    def frame(self) -> bool:
        """One loop iteration; False when the session is over.

        With :attr:`overlap` (on unless ``UMBRA_PLAY_OFF`` names it) the next frame's
        events, world steps, camera and frame description are prepared after this
        frame's drawing has been flushed to OpenGL and before the flip, so that Python
        work runs while llvmpipe's threads rasterise this frame (the flip waits for them
        anyway); the log records the world this frame drew, as without it."""
        now = _time.perf_counter()
        parts = self.parts
        parts.start()
        if self.prepared is None:                 # the first frame, or no overlap
            self.prepared = self.prepare()
        if self.prepared is False:
            return False
        (camera, description), self.prepared = self.prepared, None
        shown = self.draw(camera, description)
        last_frame = self.is_last_frame(now)
        if last_frame and self.opts.screenshot_at_end:
            self.pending_shot = True   # read before the flip, like F12
        if self.pending_shot:
            self.screenshot()
            self.pending_shot = False
        parts.mark("screenshot")
        entry, drawn = self.frame_entry(shown), list(self.renderer.size)  # before anything moves
        self.n_frame += 1
        if self.overlap and not last_frame:
            self.window.flush()                   # start rasterising what is queued
            parts.mark("flush", gl=True)
            self.prepared = self.prepare()        # the next frame's Python, meanwhile
        self.window.flip()
        parts.mark("flip", gl=True)
        t_frame = _time.perf_counter() - now
        self.frame_times.append(t_frame)
        self.fps_smooth = t_frame if self.fps_smooth is None else 0.9 * self.fps_smooth + 0.1 * t_frame
        self.adaptive.update(t_frame)
        self.renderer.resize(*self.adaptive.internal_size(self.size))   # no-op unless it changed
        parts.mark("adaptive")
        # the adaptive resolution's record: the view's size, the frame's wall time and its
        # parts (the adaptive controller's and this record's own time count in the next frame)
        self.frames_log.append({**entry, "render_size": drawn,
                                "frame_ms": round(t_frame * 1e3, 3), "parts_ms": parts.entry()})
        return not last_frame and self.prepared is not False

    def prepare(self):
        """Frame :attr:`n_frame`'s input: events, steps, camera and frame description;
        ``(camera, description)``, or False when the events say quit."""
        now = _time.perf_counter()
        elapsed, self.last = now - self.last, now
        parts = self.parts
        if not self.handle_events():
            return False
        self.watch_files()
        parts.mark("events")
        self.advance(elapsed, now)
        parts.mark("step")
        camera = self.update_camera(elapsed)
        parts.mark("camera")
        description = frame_of(self.world, camera)
        parts.mark("scene")
        return camera, description

    def handle_events(self) -> bool:
        """Window events and due script events; False to quit."""
        running = True
        for kind, value in self.window.events():
            if kind == "quit":
                running, self.quit_requested = False, True
            elif kind == "drag":   # mouse moved with a button held: turn the camera
                if self.hooks is not None:
                    self.yaw += self.hooks.turn_of_drag(value)
            elif kind in ("move", "click"):
                pass
            elif kind == "resize":
                self.size = value
                self.renderer.resize(*self.adaptive.internal_size(value))
                self.hud.resize(value)
                self.ctx.screen.viewport = (0, 0, *value)
            elif kind == "down":
                self.held.add(value)
                running = self.key_down(value) and running
            else:
                self.held.discard(value)
        while self.script and self.script[0].frame <= self.n_frame:
            ev = self.script.pop(0)
            if ev.down:
                self.held.add(ev.key)
                running = self.key_down(ev.key) and running
            else:
                self.held.discard(ev.key)
        return running

    def advance(self, elapsed: float, now: float) -> None:
        """Turn the camera by Z / X and step the world (keys, or the replay's rows)."""
        dt = self.clock.dt if self.lockstep else elapsed
        # Increasing yaw turns the view to the right (d forward / d yaw = right).
        if any(k in self.held for k in ROTATE_LEFT_KEYS):
            self.yaw -= CAMERA_TURN_RATE * dt
        if any(k in self.held for k in ROTATE_RIGHT_KEYS):
            self.yaw += CAMERA_TURN_RATE * dt
        if self.paused:
            pass
        elif self.replay is not None:
            self.world = self.replay.play(self.world, self.clock, self.stepped)
        else:
            inputs = inputs_from_keys(self.held, self.yaw)
            n = self.clock.tick() if self.lockstep else self.clock.advance(elapsed)
            for _ in range(n):
                prev, self.world = self.world, step(self.world, inputs, self.clock.dt)
                self.stepped(prev, self.world)
        if self.end_at is None and (self.world.status != "playing"
                                    or (self.replay is not None and self.replay.done)):
            self.end_at = (self.n_frame, now)

    def stepped(self, prev, world) -> None:
        """After every game step (keys or replay): tell the hooks."""
        if self.hooks is not None:
            self.hooks.on_step(self, prev, world)

    def update_camera(self, elapsed: float):
        per_frame = self.replay.per_frame if self.replay is not None else 1
        cam_dt = self.clock.dt * per_frame if self.lockstep else elapsed
        level = self.arena.level
        ahead, focus = camera_focus(self.world)   # lead the motion, keep an aware guard in frame
        camera, self.prev_eye = follow_camera(camera_occluders(self.arena), self.world.player_pos,
                                              self.yaw, self.prev_eye, cam_dt,
                                              bounds=(level.world_min, level.world_max),
                                              ahead=ahead, focus=focus)
        return camera

    def draw(self, camera, description=None) -> str:
        """Render the frame and the HUD; returns the name of the view shown.

        The final view reaches the window in one pass that scales it up and writes every
        pixel (``Renderer.blit``: no clear), a debug view by the HUD's program; the HUD
        is blended over either, only on its tiles that hold anything. ``description``:
        the frame description of the world seen by ``camera``, if already made."""
        parts = self.parts
        self.renderer.output_size = tuple(self.size)   # sets the reduced AO's blur when upscaled
        if description is None:
            description = frame_of(self.world, camera)
            parts.mark("scene")
        view = DEBUG_VIEWS[self.view_idx]
        # the final view at window size: its last pass draws into the window (no copy)
        present = self.ctx.screen if self.present and view == "final" else None
        self.renderer.render(description, present=present)
        parts.mark("render", gl=True)
        shown = view if view in self.renderer.view_names() else "final"
        self.ctx.screen.use()
        if shown == "final":
            if not self.renderer.presented:
                self.renderer.blit(self.ctx.screen)
        else:
            self.ctx.clear(0.0, 0.0, 0.0, 1.0)
            targets = self.renderer.targets
            self.hud.show_view(self.ctx.screen, targets.get(shown), shown,
                               effects=targets.resolve(shown).startswith("effects"))
        parts.mark("window pass", gl=True)
        self.paint_hud(camera, view, shown)
        parts.mark("hud paint")
        self.hud.draw(self.ctx.screen)
        parts.mark("hud to screen", gl=True)
        return shown

    def paint_hud(self, camera, view: str, shown: str) -> None:
        """Paint this frame's HUD on its Surface (the hooks' drawing over it)."""
        fps = None if self.fps_smooth is None else 1.0 / self.fps_smooth
        msg = self.message if _time.perf_counter() < self.message_until else None
        extra = None
        if self.adaptive.enabled:   # the 3D view's internal size (the HUD is at window size)
            iw, ih = self.renderer.size
            extra = f"3D view {iw}x{ih} ({100.0 * iw / max(1, self.size[0]):.0f} %)"
        if self.replay is not None:
            extra = self.replay.status_line()
            if self.world.status == "playing" and self.replay.done:
                msg = msg or "replay ended (still playing)"
        draw_hud(self.hud.surface, self.hud.fonts, self.world, camera, self.size,
                 view=shown if shown == view else f"{view} (n/a)", message=msg, error=self.error,
                 paused=self.paused, fps=fps, extra=extra, show_sight=self.show_sight,
                 banner=self.end_banner, leave=self.opts.leave)
        if self.hooks is not None:
            self.hooks.overlay(self, self.hud.surface, camera)

    def is_last_frame(self, now: float) -> bool:
        """--frames reached, or --exit-on-end a little after the end."""
        last = self.opts.frames is not None and self.n_frame + 1 >= self.opts.frames
        if self.opts.exit_on_end and self.end_at is not None and not self.paused:
            last = last or (self.n_frame - self.end_at[0] >= END_HOLD_FRAMES if self.lockstep
                            else now - self.end_at[1] >= END_HOLD_SECONDS)
        return last

    def screenshot(self) -> str | None:
        self.window.counter += 1
        path = self.opts.screenshot_dir / f"umbra-{self.world.level.path.stem}-{self.window.counter:03d}.png"
        err = self.window.save_screen(path)
        if err is not None:   # e.g. the folder went away: say so, keep playing
            self.say(f"screenshot failed: {err}", 3.0)
            return None
        self.shots.append(str(path))
        return str(path)

    # -- the record -----------------------------------------------------------------------
    def frame_entry(self, shown: str) -> dict:
        w = self.world
        return {"frame": self.n_frame, "step": w.frame,
                "player": [round(float(v), 5) for v in w.player_pos],
                "exposure": round(float(w.exposure), 6),
                "meter": round(float(light_meter_fraction(w.exposure, w.tuning)), 6),
                "awareness": [round(float(a), 5) for a in w.awareness],
                "states": list(w.guard_state_names), "status": w.status,
                "yaw": round(float(self.yaw), 6), "view": shown}

    def log(self) -> dict:
        w, info = self.world, self.ctx.info
        steady = self.frame_times[min(10, len(self.frame_times) // 2):]
        return {"level": str(self.arena.level.path), "quality": self.opts.quality,
                "render_size": list(self.renderer.size),
                "size": list(self.size), "gl": info.get("GL_RENDERER", "?"),
                "gl_version": info.get("GL_VERSION", "?"), "frames": self.frames_log,
                "screenshots": self.shots, "status": w.status,
                # Full precision (JSON floats round-trip): compare with a headless run.
                "final": {"status": w.status, "frame": int(w.frame), "time": float(w.time),
                          "player": [float(v) for v in w.player_pos],
                          "guards": [[float(v) for v in p] for p in w.guard_pos],
                          "states": list(w.guard_state_names)},
                "replay": None if self.replay is None else self.replay.summary(),
                "fps": (len(steady) / sum(steady)) if steady and sum(steady) > 0 else None}

    def close(self, keep_window: bool = False) -> None:
        self.renderer.release()
        self.hud.release()
        if not keep_window:
            self.window.close()

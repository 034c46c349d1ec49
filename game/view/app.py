"""The game around the levels: title menu -> level -> results -> next level / retry /
menu, with saved progress and sound (``umbra play`` with no LEVEL).

One window for the whole game; each level is a :class:`umbra.game.view.session.Session`
in it, listened to through :class:`LevelHooks` (every step's events feed the sounds,
the noise rings and the run's statistics; the HUD gets the rings, the tutorial's hints
and, when caught, the catching guard's line of sight). The menu and the results screen
are drawn into a HUD surface (:class:`umbra.game.view.hud.HudLayer`).

Scripted runs (``--script`` with ``{"screens": [...]}``, :func:`umbra.game.view.keys.parse_flow`)
give each screen its own key events, counted from that screen's first frame, and
``--replay`` files are used by the levels in the order they start, so a whole game
plays the same on any machine. pygame and GL are imported inside functions.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from umbra.game.view.caught import catcher, caught_line, keep_in_view
from umbra.game.view.hud import light_meter_fraction
from umbra.game.view.level_hooks import LevelHooks, solo_hooks
from umbra.game.view.menu import Menu, draw_menu
from umbra.game.view.progress import ProgressStore, with_settings
from umbra.game.view.results import Result, campaign_place, draw_results, result_key

SCRIPT_IDLE_FRAMES = 300   # a scripted menu or results screen with no events left quits after this


@dataclass
class GameOptions:
    """What ``umbra play`` (no LEVEL) asked for; None takes the saved setting."""

    quality: str | None = None
    fps: float | None = None
    size: tuple[int, int] | None = None
    flow: list = field(default_factory=list)       # per-screen KeyEvent lists
    replays: list = field(default_factory=list)    # (T, 4) rows, one per level started
    steps_per_frame: int = 4
    screenshot_dir: Path = Path(".")
    seed: int = 0
    data_dir: Path | None = None
    log_path: Path | None = None


class Game:
    """The whole game in one window (see module)."""

    def __init__(self, opts: GameOptions, window, campaign):
        from umbra.game.view.hud import HudLayer
        from umbra.game.view.sound import Sound

        self.opts, self.window, self.campaign = opts, window, campaign
        self.store = ProgressStore(opts.data_dir)
        self.progress = self.store.load()
        s = self.progress.settings
        self.sound = Sound(s.volume, s.muted)
        self.sound.start_ambience()
        self.hud = HudLayer(window.ctx, window.size)
        self.warm = start_warm_up()
        self.flow = [list(s) for s in opts.flow]
        self.scripted = bool(opts.flow)
        self.replays = list(opts.replays)
        self.menu = Menu(campaign, self.progress, self.store.folder / "levels")
        self.screens: list[str] = []
        self.runs: list[dict] = []
        self.shots: list[str] = []
        self.quit = False

    # -- helpers -----------------------------------------------------------------------
    def kernels_ready(self, title: str) -> bool:
        """Wait for the kernels the menu began warming up (loading screen if not done);
        False when the window was closed meanwhile."""
        from umbra.game.view.loading import warm_up_on_screen

        if self.warm is None:
            return True
        ok = warm_up_on_screen(self.window, self.hud, title, self.warm)
        if ok:
            self.warm = None
        return ok

    def toggle_mute(self) -> bool:
        muted = self.sound.toggle_mute()
        self.progress = with_settings(self.progress, muted=muted)
        self.menu.progress = self.progress
        self.store.save(self.progress)
        return muted

    def next_script(self) -> list:
        return self.flow.pop(0) if self.flow else []

    def screenshot(self, name: str) -> None:
        self.window.counter += 1
        path = self.opts.screenshot_dir / f"umbra-{name}-{self.window.counter:03d}.png"
        if self.window.save_screen(path) is None:
            self.shots.append(str(path))

    def static_screen(self, name: str, draw, on_key, on_click=None, on_move=None):
        """Run a menu-like screen until ``on_key`` / ``on_click`` return an action."""
        import pygame

        self.screens.append(name)
        script, n, shot, clock = self.next_script(), 0, False, pygame.time.Clock()
        while True:
            events = self.window.events()
            while script and script[0].frame <= n:
                ev = script.pop(0)
                events.append(("down" if ev.down else "up", ev.key))
            for kind, value in events:
                action = None
                if kind == "quit":
                    self.quit = True
                    return None
                if kind == "resize":
                    self.hud.resize(value)
                    self.window.ctx.screen.viewport = (0, 0, *value)
                elif kind == "down" and value == "f12":
                    shot = True
                elif kind == "down" and value == "m":
                    self.toggle_mute()
                elif kind == "down":
                    action = on_key(value)
                elif kind == "click" and on_click is not None:
                    action = on_click(value)
                elif kind == "move" and on_move is not None:
                    on_move(value)
                if action is not None:
                    return action
            self.hud.surface.fill((0, 0, 0, 0))
            draw(self.hud.surface)
            self.window.ctx.screen.use()
            self.window.ctx.clear(0.0, 0.0, 0.0, 1.0)
            self.hud.draw(self.window.ctx.screen)
            if shot:
                self.screenshot(name)
                shot = False
            self.window.flip()
            n += 1
            if self.scripted and not script and n > SCRIPT_IDLE_FRAMES:
                self.quit = True
                return None
            if not self.scripted:
                clock.tick(60)

    # -- screens -------------------------------------------------------------------------
    def menu_screen(self):
        m = self.menu
        m.progress = self.progress
        action = self.static_screen(
            "menu", lambda s: draw_menu(s, self.hud.fonts, m, self.window.size, self.store.warnings),
            m.key, m.click, m.hover)
        if m.changed:
            self.progress, m.changed = m.progress, False
            self.sound.volume, self.sound.muted = self.progress.settings.volume, self.progress.settings.muted
            self.sound.refresh()
            self.store.save(self.progress)
        return action

    def results_screen(self, result: Result, last):
        """The results over ``last``: the run's last frame and its sight line (see :meth:`grab`)."""
        background, avoid = last
        return self.static_screen(
            "results", lambda s: draw_results(s, self.hud.fonts, result, self.window.size, background, avoid),
            lambda k: result_key(result, k))

    def play_level(self, path: Path, key: str, entry=None):
        """Play one level; returns a :class:`Result`, or None (left to the menu / quit)."""
        from umbra.engine.gl.settings import PRESETS
        from umbra.game.level import LevelError, load_level
        from umbra.game.view.session import PlayOptions, Session
        from umbra.game.world import Arena

        try:
            level = load_level(path)
        except LevelError as exc:
            self.menu.message = exc.errors[0]
            return None
        s = self.progress.settings
        quality = self.opts.quality or s.quality
        fps = s.fps if self.opts.fps is None else self.opts.fps
        replay = self.replays.pop(0) if self.replays else None
        popts = PlayOptions(level_path=path, quality=quality, size=self.window.size,
                            script=self.next_script(), screenshot_dir=self.opts.screenshot_dir,
                            seed=self.opts.seed, replay=replay,
                            steps_per_frame=self.opts.steps_per_frame if replay is not None else 1,
                            exit_on_end=True, fps=fps, leave="go back to the menu")
        settings = PRESETS[quality].with_(width=self.window.size[0], height=self.window.size[1])
        hooks = LevelHooks(self.sound, entry.hints if entry is not None else (),
                           lambda: self.progress.settings.mouse_sensitivity, self.toggle_mute)
        self.screens.append(f"level:{key}")
        self.window.set_caption(f"Umbra - {level.name}")
        if not self.kernels_ready(f"Umbra - {level.name}"):
            self.quit = True
            return None
        session = Session(popts, self.window, settings, Arena.from_level(level), hooks)
        hooks.stats.peak_light = float(session.world.exposure)
        if entry is not None:
            session.say(entry.briefing, 5.0)
        try:
            while session.frame():
                pass
            last = self.grab(session)
        finally:
            log = session.log()
            session.close(keep_window=True)
        self.runs.append({k: log[k] for k in ("level", "status", "final", "fps", "render_size", "quality",
                                               "screenshots")} | {"frames": len(log["frames"])})
        self.shots += log["screenshots"]
        world = session.world
        if session.quit_requested:
            self.quit = True
        if world.status not in ("escaped", "caught"):
            return None
        return self.result_of(key, world, hooks.stats, last)

    def grab(self, session):
        """The run's last frame (HUD included, its CAUGHT / ESCAPED banner left out: the
        results panel says it) as a pygame surface, for the results, and what of the caught
        run's sight line the panel must leave in view (:func:`keep_in_view`; None otherwise)."""
        import pygame

        camera = session.update_camera(0.0)
        session.end_banner = False
        session.draw(camera)
        w, h = session.size
        data = self.window.ctx.screen.read(viewport=(0, 0, w, h), components=3, alignment=1)
        return (pygame.image.frombytes(data, (w, h), "RGB", True),
                keep_in_view(session.world, camera, (w, h), self.hud.fonts[0]))

    def result_of(self, key: str, world, stats, last):
        best_before, beaten = self.progress.record_run(key, world.status, float(world.time))
        self.store.save(self.progress)
        g = catcher(world)
        has_next, final_level = campaign_place(self.campaign, key)
        r = Result(key=key, name=world.level.name, status=world.status, time=round(float(world.time), 4),
                   times_seen=stats.times_seen,
                   peak_light=round(light_meter_fraction(stats.peak_light, world.tuning), 4),
                   noises=stats.noises, best_before=best_before, beaten=beaten,
                   caught_by=caught_line(world, g) if world.status == "caught" and g >= 0 else "",
                   has_next=has_next, campaign_done=final_level and world.status == "escaped")
        self.runs[-1]["result"] = r.to_json()
        return r, last

    # -- the loop ------------------------------------------------------------------------
    def run(self) -> None:
        action = None
        while not self.quit:
            if action is None:
                action = self.menu_screen()
                continue
            kind = action[0]
            if kind == "quit":
                break
            if kind == "play":
                entry = self.campaign.entry(action[1])
                out = self.play_level(entry.path, entry.key, entry)
            else:   # play_file: one of the player's own levels
                entry = None
                out = self.play_level(Path(action[1]), action[1])
            if out is None or self.quit:
                action = None
                continue
            result, last = out
            choice = self.results_screen(result, last)
            if choice == "next":
                action = ("play", self.campaign.next_after(result.key).key)
            elif choice != "retry":   # retry: the same action again
                action = None

    def log(self) -> dict:
        return {"screens": self.screens, "runs": self.runs, "screenshots": self.shots,
                "progress": str(self.store.path), "saved": self.store.can_save,
                "warnings": self.store.warnings, "sound": self.sound.enabled,
                "sound_off_reason": self.sound.reason, "muted": self.sound.muted,
                "volume": self.sound.volume, "sounds_played": dict(self.sound.played)}

    def close(self) -> None:
        self.sound.stop_ambience()
        self.hud.release()
        self.window.close()


def start_warm_up():
    """The compiled step's first compile (~15 s, then numba's disk cache) begun in a
    background thread as the title menu opens, so a level rarely waits for it; None with
    the reference step, which needs none."""
    from umbra.game.view.loading import WarmUp
    from umbra.game.world import update

    return None if update.STEP == "reference" else WarmUp().start()


def run_game(opts: GameOptions) -> dict:
    """Open the window on the title menu and play until Quit; returns the game's log.

    Raises
    ------
    umbra.game.view.window.NoDisplay
        When no window with an OpenGL 4.3+ core context can be opened.
    umbra.game.level.LevelError
        When the bundled campaign file is broken.
    """
    from umbra.engine.gl.settings import PRESETS
    from umbra.game.level.campaign import load_campaign
    from umbra.game.view.window import NoDisplay, has_display, open_window
    from umbra.paths import campaign_path

    if not has_display():
        raise NoDisplay("no display")
    campaign = load_campaign(campaign_path())
    opts.screenshot_dir.mkdir(parents=True, exist_ok=True)
    base = PRESETS[opts.quality or "medium"]
    window = open_window(opts.size or (base.width, base.height), "Umbra")
    game = Game(opts, window, campaign)
    try:
        game.run()
    finally:
        log = game.log()
        game.close()
    if opts.log_path is not None:
        opts.log_path.parent.mkdir(parents=True, exist_ok=True)
        opts.log_path.write_text(json.dumps(log))
    return log


__all__ = ["GameOptions", "Game", "LevelHooks", "run_game", "solo_hooks"]

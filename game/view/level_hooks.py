"""What a level's :class:`umbra.game.view.session.Session` tells the game every step, and
what it draws over the HUD: :class:`LevelHooks` (events -> sound, noise rings, the run's
statistics; the rings, the tutorial's hints and the catching guard's line of sight drawn),
and :func:`solo_hooks` for ``umbra play LEVEL``. Apart from :mod:`umbra.game.view.app`
so that the session, which the app drives, can build its own hooks without importing the
app (no import cycle). pygame is imported inside functions.
"""

from __future__ import annotations

from pathlib import Path

from umbra.game.view.caught import draw_caught
from umbra.game.view.events import RunStats, StepWatch
from umbra.game.view.noise_ring import NoiseRings, draw_rings
from umbra.game.view.progress import ProgressStore


class LevelHooks:
    """A level's listener: events -> sound, rings, statistics; extra HUD drawing."""

    def __init__(self, sound, hints=(), sensitivity=lambda: 0.5, toggle_mute=None):
        self.sound, self.hints = sound, tuple(hints)
        self.hint_cache: dict = {}
        self.sensitivity = sensitivity
        self.toggle_mute = toggle_mute or sound.toggle_mute
        self.reset()

    def reset(self) -> None:
        self.watch, self.stats, self.rings = StepWatch(), RunStats(), NoiseRings()
        self.last_frame = -1

    def on_step(self, session, prev, world) -> None:
        if world.frame <= self.last_frame:   # R restarted the level
            self.reset()
        self.last_frame = world.frame
        events = self.watch.events(prev, world)
        self.stats.add(world, events)
        for e in events:
            if e.kind == "noise":
                self.rings.add(e.pos, e.radius, world.time)
            self.sound.event(e, world.player_pos, session.yaw)

    def on_key(self, session, name: str) -> None:
        if name == "m":
            session.say("sound off" if self.toggle_mute() else "sound on", 1.5)

    def turn_of_drag(self, dx: int) -> float:
        return dx / 100.0 * self.sensitivity()

    def overlay(self, session, surface, camera) -> None:
        world, size = session.world, session.size
        draw_rings(surface, self.rings, world.time, camera, size)
        small = session.hud.fonts[0]
        if world.status == "caught":
            draw_caught(surface, small, world, camera, size)
        elif world.status == "playing":
            active = [h.text for h in self.hints if h.active(world.player_pos)]
            if active:
                draw_hint(surface, small, active[0], size, self.hint_cache)


def draw_hint(surface, font, text: str, size, cache=None) -> None:
    """A tutorial hint: a plate above the bottom edge, clear of the light meter
    (``cache`` keeps the rendered lines: the same hint shows for many frames)."""
    import pygame

    from umbra.game.view.levelmap import wrap_text

    w, h = size
    key = (text, w)
    if cache is None or key not in cache:
        rendered = [font.render(line, True, (255, 240, 200))
                    for line in wrap_text(font, text, min(w - 340, 620))]
        if cache is None:
            cache = {}
        cache[key] = rendered
    lines = cache[key]
    y = h - 40 - 24 * len(lines)
    # One centre for all the lines (the window's, or further right where the widest
    # would reach the light meter), so a wrapped hint reads as one block.
    cx = max(w // 2, 290 + max(t.get_width() for t in lines) // 2)
    for i, t in enumerate(lines):
        x = cx - t.get_width() // 2
        pygame.draw.rect(surface, (20, 30, 60, 200), (x - 10, y + 24 * i - 3, t.get_width() + 20, 24),
                         border_radius=5)
        surface.blit(t, (x, y + 24 * i))


def solo_hooks(level_path) -> LevelHooks:
    """The hooks of ``umbra play LEVEL``: sound at the saved volume, the campaign's hints
    when it is a campaign level; nothing saved."""
    from umbra.game.level import LevelError
    from umbra.game.level.campaign import load_campaign
    from umbra.game.view.sound import Sound
    from umbra.paths import campaign_path

    settings = ProgressStore(warn=lambda line: None).load().settings
    hints = ()
    try:
        entry = load_campaign(campaign_path()).entry(Path(level_path).stem)
        if entry is not None and entry.path.resolve() == Path(level_path).resolve():
            hints = entry.hints
    except LevelError:
        pass
    return LevelHooks(Sound(settings.volume, settings.muted), hints,
                      lambda: settings.mouse_sensitivity)


__all__ = ["LevelHooks", "draw_hint", "solo_hooks"]

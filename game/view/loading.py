"""The loading screen: the compiled step's kernels warm up in a background thread while
the window shows what is happening.

On a fresh install the first step compiles the kernels for about 15 s (numba, then cached
on disk; later starts load them in about a second). :func:`warm_up_on_screen` runs
:func:`umbra.game.world.warm_up` in a thread and, until it is done, draws a title, the
stage being prepared and a progress bar a few times a second, and answers the window's
close button. pygame and moderngl are imported inside functions only.
"""

from __future__ import annotations

import threading

TITLE_COLOR = (235, 225, 200)
TEXT_COLOR = (190, 190, 200)
BAR_COLOR = (230, 180, 90)
FRAME_SECONDS = 0.1     # the loading screen redraws this often


class WarmUp:
    """:func:`umbra.game.world.warm_up` in a daemon thread; its progress and outcome."""

    def __init__(self, warm=None):
        from umbra.game.world import warm_up

        self.done, self.total, self.stage = 0, 1, "starting"
        self.error: BaseException | None = None
        self.seconds = 0.0
        self._warm = warm or warm_up
        self.thread = threading.Thread(target=self._run, name="umbra-warm-up", daemon=True)

    def _run(self) -> None:
        try:
            self.seconds = self._warm(self._progress)
        except BaseException as exc:   # re-raised in the window's thread (finish)
            self.error = exc

    def _progress(self, done: int, total: int, stage: str) -> None:
        self.done, self.total, self.stage = done, total, stage

    def start(self) -> "WarmUp":
        self.thread.start()
        return self

    @property
    def running(self) -> bool:
        return self.thread.is_alive()

    def line(self) -> str:
        """What the screen says now, e.g. ``preparing rules: lights (2 of 4)``."""
        return (f"preparing rules: {self.stage} ({min(self.done + 1, self.total)} "
                f"of {self.total})")


def draw_loading(window, hud, title: str, warm: WarmUp) -> None:
    """One loading frame: the title, the current stage and a bar of the stages done."""
    import pygame

    ctx = window.ctx
    ctx.screen.use()
    ctx.clear(0.04, 0.04, 0.05)
    hud.resize(window.size)
    s = hud.surface
    s.fill((0, 0, 0, 0))
    W, H = hud.size
    small, big = hud.fonts
    t = big.render(title, True, TITLE_COLOR)
    s.blit(t, t.get_rect(center=(W // 2, H // 2 - 40)))
    line = small.render(warm.line(), True, TEXT_COLOR)
    s.blit(line, line.get_rect(center=(W // 2, H // 2 + 4)))
    bw, bh = min(360, W - 40), 8
    x0, y0 = (W - bw) // 2, H // 2 + 26
    pygame.draw.rect(s, TEXT_COLOR, pygame.Rect(x0 - 2, y0 - 2, bw + 4, bh + 4), 1)
    pygame.draw.rect(s, BAR_COLOR, pygame.Rect(x0, y0, round(bw * warm.done / max(warm.total, 1)), bh))
    hud.draw(ctx.screen)
    window.flip()


def warm_up_on_screen(window, hud, title: str, warm: WarmUp | None = None) -> bool:
    """Warm the kernels up in the background while the window shows the loading screen.

    Returns False when the window was closed meanwhile (the thread, a daemon, is left
    to finish or die with the process), True once the kernels are ready. An error in
    the warm-up is raised here.
    """
    warm = (warm or WarmUp()).start()
    while warm.running:
        if any(kind == "quit" for kind, _ in window.events()):
            return False
        draw_loading(window, hud, title, warm)
        warm.thread.join(FRAME_SECONDS)
    if warm.error is not None:
        raise warm.error
    return True

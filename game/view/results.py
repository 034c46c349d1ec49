"""The results screen after every end: escaped or caught, time, times seen, peak light,
noise made, the best time and whether this run beat it; who caught you and from where.

:class:`Result` holds the numbers (from :class:`umbra.game.view.events.RunStats` and the
saved progress), :func:`result_key` maps keys to what to do next, :func:`draw_results`
paints it over the run's last frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Result:
    """One ended run, as the results screen shows it."""

    key: str                  # progress key of the level
    name: str
    status: str               # 'escaped' or 'caught'
    time: float
    times_seen: int
    peak_light: float         # light meter fill 0..1 (the HUD's scale)
    noises: int
    best_before: float | None
    beaten: bool
    caught_by: str = ""       # "<guard> saw you from <d> m"
    has_next: bool = False
    campaign_done: bool = False   # the campaign's last level escaped: nothing is left

    @property
    def best(self) -> float | None:
        return self.time if self.beaten else self.best_before

    def lines(self) -> list[str]:
        out = [f"time {self.time:.2f} s", f"times seen {self.times_seen}",
               f"peak light {self.peak_light:.2f}", f"noise made {self.noises}"]
        if self.status == "escaped":
            out.append("new best time!" if self.beaten else f"best {self.best:.2f} s")
            if self.campaign_done:
                out.append("campaign complete: every level escaped")
        elif self.best_before is not None:
            out.append(f"best {self.best_before:.2f} s")
        if self.caught_by:
            out.append(self.caught_by)
        return out

    def keys_line(self) -> str:
        nxt = "Enter / A: next level   " if self.status == "escaped" and self.has_next else ""
        return f"{nxt}R: retry   Esc / B: menu"

    def to_json(self) -> dict:
        return {"level": self.key, "status": self.status, "time": self.time,
                "times_seen": self.times_seen, "peak_light": self.peak_light,
                "noises": self.noises, "best_before": self.best_before, "beaten": self.beaten,
                "caught_by": self.caught_by}


def campaign_place(campaign, key: str) -> tuple[bool, bool]:
    """(has_next, campaign_done) of an escape from level ``key``: a campaign level
    with one after it, or the campaign's last (every level before it is finished,
    which is what unlocked it). A level of the player's own has neither."""
    in_campaign = campaign.index_of(key) is not None
    has_next = campaign.next_after(key) is not None
    return has_next, in_campaign and not has_next


def result_key(result: Result, name: str) -> str | None:
    """'next', 'retry' or 'menu' for key ``name``, or None."""
    if name in ("return", "space", "n") and result.status == "escaped" and result.has_next:
        return "next"
    if name == "r" or (name in ("return", "space") and result.status != "escaped"):
        return "retry"
    if name in ("escape", "return", "space"):
        return "menu"
    return None


def panel_x(size, pw: int, ph: int, avoid=None) -> int:
    """Left edge of a ``pw`` x ``ph`` panel centred vertically: the middle of the screen,
    or, when that would cover ``avoid``, the middle, right or left place that covers least
    of it (the earlier on a tie).

    ``avoid``: screen pixels, either a segment's two ends ((2, 2), sampled along it) or
    points (N, 2) as :func:`umbra.game.view.caught.keep_in_view` gives (the catching
    guard's sight line and its label)."""
    w, h = size
    middle = w // 2 - pw // 2
    if avoid is None:
        return middle
    avoid = np.asarray(avoid, float)
    pts = np.linspace(avoid[0], avoid[1], 17) if len(avoid) == 2 else avoid
    py = h // 2 - ph // 2
    covered = []
    for px in (middle, w - pw - 24, 24):
        inside = ((pts[:, 0] > px - 12) & (pts[:, 0] < px + pw + 12)
                  & (pts[:, 1] > py - 12) & (pts[:, 1] < py + ph + 12))
        covered.append((int(inside.sum()), len(covered), px))
    return min(covered)[2]


def draw_results(surface, fonts, result: Result, size, background=None, avoid=None) -> None:
    """Paint the screen: the last frame darkened, a panel with the numbers and the keys.

    ``avoid``: what of the caught run must stay in view (see :func:`panel_x`); the panel
    moves aside to leave it uncovered."""
    import pygame

    w, h = size
    small, big = fonts
    if background is not None:
        surface.blit(background, (0, 0))
        shade = pygame.Surface(size, pygame.SRCALPHA)
        shade.fill((0, 0, 0, 140))
        surface.blit(shade, (0, 0))
    else:
        surface.fill((12, 12, 16, 255))
    escaped = result.status == "escaped"
    head = big.render("ESCAPED" if escaped else "CAUGHT", True, (120, 230, 120) if escaped else (240, 80, 60))
    lines = [small.render(result.name, True, (220, 215, 200))] + [
        small.render(l, True, (255, 215, 120) if "best time!" in l else (235, 230, 220))
        for l in result.lines()]
    keys = small.render(result.keys_line(), True, (190, 185, 170))
    pw = max([head.get_width(), keys.get_width()] + [t.get_width() for t in lines]) + 60
    ph = head.get_height() + 26 * len(lines) + keys.get_height() + 60
    px, py = panel_x(size, pw, ph, avoid), h // 2 - ph // 2
    mid = px + pw // 2
    pygame.draw.rect(surface, (10, 10, 14, 215), (px, py, pw, ph), border_radius=8)
    pygame.draw.rect(surface, (120, 110, 90, 230), (px, py, pw, ph), 2, border_radius=8)
    y = py + 18
    surface.blit(head, (mid - head.get_width() // 2, y))
    y += head.get_height() + 10
    for t in lines:
        surface.blit(t, (mid - t.get_width() // 2, y))
        y += 26
    surface.blit(keys, (mid - keys.get_width() // 2, y + 12))

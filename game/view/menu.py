"""The title menu: Continue, Levels (locks, best times, the player's own level folder),
Settings (quality, frame-rate target, volume, mouse sensitivity, the key list), Quit.

:class:`Menu` is the state and the keys (pure: it returns what to do, the app does it);
:func:`draw_menu` paints it into a pygame surface and returns each item's rectangle,
which is how the mouse picks (hover selects, click activates).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from umbra.game.view.gamepad import key_list
from umbra.game.view.progress import FPS_TARGETS, QUALITIES, Progress, with_settings

UP_KEYS, DOWN_KEYS = ("up", "w"), ("down", "s")
LEFT_KEYS, RIGHT_KEYS = ("left", "a"), ("right", "d")
OK_KEYS = ("return", "space")
SENSITIVITIES = (0.25, 0.5, 1.0, 2.0)


@dataclass(frozen=True)
class Item:
    """One menu line: ``label`` (with ``value`` right of it), what choosing it does."""

    label: str
    action: tuple
    value: str = ""
    enabled: bool = True
    note: str = ""


def _time(t) -> str:
    return "--" if t is None else f"{t:.2f} s"


@dataclass
class Menu:
    """Menu state over a campaign, the saved progress and the player's level folder."""

    campaign: object
    progress: Progress
    user_dir: Path
    page: str = "main"
    index: int = 0
    changed: bool = False                 # settings changed since the app last saved
    rects: list = field(default_factory=list)
    message: str = ""

    def user_levels(self) -> list[Path]:
        try:
            return sorted(self.user_dir.glob("*.toml"))
        except OSError:
            return []

    def items(self) -> list[Item]:
        return {"main": self.main_items, "levels": self.level_items,
                "settings": self.settings_items}[self.page]()

    def main_items(self) -> list[Item]:
        nxt = self.campaign.first_unfinished(self.progress.finished)
        return [Item("Continue", ("play", nxt.key), nxt.path.stem),
                Item("Levels", ("page", "levels")), Item("Settings", ("page", "settings")),
                Item("Quit", ("quit",))]

    def level_items(self) -> list[Item]:
        out = []
        unlocked = self.campaign.unlocked(self.progress.finished)
        for i, (c, ok) in enumerate(zip(self.campaign.levels, unlocked)):
            rec = self.progress.record_of(c.key)
            value = ("done  " if rec.finished else "") + f"best {_time(rec.best_time)}" if ok else "locked"
            out.append(Item(f"{i + 1}. {c.key.capitalize()}", ("play", c.key), value, ok, c.briefing))
        for p in self.user_levels():
            rec = self.progress.record_of(str(p))
            out.append(Item(f"   {p.stem}", ("play_file", str(p)), f"best {_time(rec.best_time)}",
                            True, f"your level: {p}"))
        out.append(Item("Back", ("page", "main")))
        return out

    def settings_items(self) -> list[Item]:
        s = self.progress.settings
        return [Item("Quality", ("cycle", "quality"), s.quality),
                Item("Frame-rate target", ("cycle", "fps"), "off" if s.fps == 0 else f"{s.fps:g} fps"),
                Item("Volume", ("cycle", "volume"), "muted" if s.muted else f"{round(100 * s.volume)} %"),
                Item("Mouse-look sensitivity", ("cycle", "mouse_sensitivity"), f"{s.mouse_sensitivity:g}"),
                Item("Back", ("page", "main"))]

    # -- input ---------------------------------------------------------------------------
    def key(self, name: str):
        """Handle a key; returns an action tuple for the app (``("play", key)``,
        ``("play_file", path)``, ``("quit",)``) or None."""
        items = self.items()
        if name in UP_KEYS + DOWN_KEYS:
            step = -1 if name in UP_KEYS else 1
            for _ in range(len(items)):          # skip locked lines
                self.index = (self.index + step) % len(items)
                if items[self.index].enabled:
                    break
        elif name in LEFT_KEYS + RIGHT_KEYS and items[self.index].action[0] == "cycle":
            self.cycle(items[self.index].action[1], -1 if name in LEFT_KEYS else 1)
        elif name in OK_KEYS:
            return self.choose(self.index)
        elif name == "escape":
            if self.page == "main":
                return ("quit",)
            self.open("main")
        return None

    def choose(self, i: int):
        items = self.items()
        if not 0 <= i < len(items):
            return None
        self.index = i
        item = items[i]
        if not item.enabled:
            self.message = "locked: finish the level before it first"
            return None
        kind = item.action[0]
        if kind == "page":
            self.open(item.action[1])
            return None
        if kind == "cycle":
            self.cycle(item.action[1], 1)
            return None
        return item.action

    def hover(self, pos) -> None:
        i = self.hit(pos)
        if i is not None and self.items()[i].enabled:
            self.index = i

    def click(self, pos):
        i = self.hit(pos)
        return None if i is None else self.choose(i)

    def hit(self, pos):
        for i, (x, y, w, h) in enumerate(self.rects):
            if x <= pos[0] < x + w and y <= pos[1] < y + h:
                return i
        return None

    def open(self, page: str) -> None:
        self.page, self.index, self.message = page, 0, ""

    def cycle(self, name: str, direction: int) -> None:
        s = self.progress.settings
        if name == "quality":
            v = QUALITIES[(QUALITIES.index(s.quality) + direction) % len(QUALITIES)]
        elif name == "fps":
            opts = FPS_TARGETS
            v = opts[(opts.index(s.fps) + direction) % len(opts)] if s.fps in opts else opts[2]
        elif name == "volume":
            v = round(min(1.0, max(0.0, s.volume + 0.1 * direction)), 2)
            if s.muted:
                self.progress = with_settings(self.progress, muted=False)
        else:
            opts = SENSITIVITIES
            v = opts[(opts.index(s.mouse_sensitivity) + direction) % len(opts)] \
                if s.mouse_sensitivity in opts else opts[1]
        self.progress = with_settings(self.progress, **{name: v})
        self.changed = True


# -- drawing ------------------------------------------------------------------------------
TITLE = "UMBRA"
SUBTITLE = "stay in the dark"


def draw_menu(surface, fonts, menu: Menu, size, warnings=()) -> None:
    """Paint the menu (background included) and set ``menu.rects`` for the mouse."""
    w, h = size
    small, big = fonts
    _background(surface, size)
    title = big.render(TITLE, True, (235, 225, 200))
    surface.blit(title, (w // 2 - title.get_width() // 2, int(h * 0.12)))
    sub = small.render({"main": SUBTITLE, "levels": "levels", "settings": "settings"}[menu.page],
                       True, (170, 160, 140))
    surface.blit(sub, (w // 2 - sub.get_width() // 2, int(h * 0.12) + title.get_height() + 4))
    items = menu.items()
    y0 = int(h * 0.12) + title.get_height() + 40
    footer_top = h - 26
    # Room for the list, keeping two note lines under it: a longer list (a folder of
    # the player's own levels) scrolls to keep the selected line in view.
    avail = footer_top - 14 - 2 * 22 - y0
    row = max(24, min(34, avail // max(1, len(items))))
    shown = max(1, min(len(items), avail // row))
    first = min(max(0, menu.index - shown // 2), len(items) - shown)
    _draw_items(surface, small, menu, items, (w // 2 - min(560, w - 40) // 2, y0, min(560, w - 40), row),
                first, shown)
    y = y0 + shown * row + 14
    if menu.page == "settings":
        y = _draw_key_table(surface, small, w, y, footer_top)
    lines = []
    sel = items[menu.index] if items else None
    if sel is not None and sel.note:
        lines.append(sel.note)
    if menu.page == "levels":
        lines.append(f"your own levels: put .toml files in {menu.user_dir}")
    if menu.message:
        lines.append(menu.message)
    lines += list(warnings)[-2:]
    for line in lines:
        if y + LINE_H > footer_top:      # never over the footer's key hint
            break
        t = small.render(line, True, (190, 180, 160))
        surface.blit(t, (max(8, w // 2 - t.get_width() // 2), y))
        y += 22
    hint = small.render("arrows / stick: choose   Enter / A: select   left / right: change   Esc / B: back",
                        True, (140, 132, 118))
    surface.blit(hint, (max(8, w // 2 - hint.get_width() // 2), footer_top))


def _draw_items(surface, small, menu, items, box, first: int, shown: int) -> None:
    """The menu's lines ``first`` .. ``first + shown`` in the column ``box`` = (x, y,
    width, row height), a marker where more lie above or below; sets ``menu.rects``
    (an empty rectangle for each line scrolled out, so the mouse cannot pick it)."""
    import pygame

    x0, y0, col_w, row = box
    menu.rects = []
    for i, it in enumerate(items):
        if not first <= i < first + shown:
            menu.rects.append((0, 0, 0, 0))
            continue
        y = y0 + (i - first) * row
        rect = (x0, y, col_w, row - 4)
        menu.rects.append(rect)
        if i == menu.index:
            pygame.draw.rect(surface, (80, 70, 50, 210), rect, border_radius=5)
        colour = (245, 235, 210) if it.enabled else (120, 115, 105)
        surface.blit(small.render(it.label, True, colour), (x0 + 12, y + (row - 22) // 2))
        if it.value:
            v = small.render(it.value, True, (200, 190, 160) if it.enabled else (120, 115, 105))
            surface.blit(v, (x0 + col_w - v.get_width() - 12, y + (row - 22) // 2))
    cx = x0 + col_w + 14
    if first > 0:                       # more above
        pygame.draw.polygon(surface, (200, 190, 160), [(cx - 6, y0 + 14), (cx + 6, y0 + 14), (cx, y0 + 4)])
    if first + shown < len(items):      # more below
        yb = y0 + shown * row - 4
        pygame.draw.polygon(surface, (200, 190, 160), [(cx - 6, yb - 14), (cx + 6, yb - 14), (cx, yb - 4)])


LINE_H = 18
"""Height of one line of the small font (pygame's default font at 24 px)."""


def _draw_key_table(surface, font, w, y, bottom) -> int:
    """The Settings page's key table (action, keyboard, gamepad columns) from ``y``,
    rows that would reach ``bottom`` left out; returns the y below it."""
    rows = [("", "keyboard", "gamepad")] + key_list()
    col_a = max(font.size(r[0])[0] for r in rows)
    col_k = max(font.size(r[1])[0] for r in rows)
    col_p = max(font.size(r[2])[0] for r in rows)
    gap = 24
    x0 = max(8, w // 2 - (col_a + col_k + col_p + 2 * gap) // 2)
    xs = (x0 + col_a, x0 + col_a + gap, x0 + col_a + col_k + 2 * gap)
    for i, (action, keys, pad) in enumerate(rows):
        if y + LINE_H > bottom - 6:
            break
        head = i == 0
        colour = (150, 142, 125) if head else (190, 180, 160)
        a = font.render(action, True, colour)
        surface.blit(a, (xs[0] - a.get_width(), y))     # actions right-aligned to the keys
        surface.blit(font.render(keys, True, (150, 142, 125) if head else (225, 215, 190)), (xs[1], y))
        surface.blit(font.render(pad, True, colour), (xs[2], y))
        y += LINE_H
    return y + 4


def _background(surface, size) -> None:
    """A dark vertical gradient with a pool of warm light, as if under a lamp."""
    import pygame

    w, h = size
    surface.fill((12, 12, 16, 255))
    for i in range(12, 0, -1):
        r = int(min(w, h) * 0.06 * i)
        c = int(10 + 3.2 * (12 - i))
        pygame.draw.ellipse(surface, (c + 6, c + 2, c - 4, 255),
                            (w // 2 - r * 2, int(h * 0.2) - r // 2, r * 4, r))

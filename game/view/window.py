"""The pygame window with an OpenGL 4.3 core context: open, events, flip, screenshot.

pygame, moderngl and :mod:`umbra.engine.gl` are imported inside :func:`open_window`, so
importing this module needs neither a display nor OpenGL.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field

from umbra.game.view.keys import canonical_key

SOFTWARE_GL = ("llvmpipe", "softpipe", "swrast")
"""GL_RENDERER substrings of software rasterisers."""


class NoDisplay(RuntimeError):
    """No window can be opened here (no display server, or no OpenGL 4.3 for it)."""


def has_display() -> bool:
    """Whether a window system is reachable (X11 / Wayland on Linux; assumed elsewhere)."""
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


@dataclass
class Window:
    """An open game window: its moderngl context and size; screenshots are numbered."""

    ctx: object
    size: tuple[int, int]
    counter: int = 0
    pads: object = None        # umbra.game.view.gamepad.Gamepad: joystick -> key events
    joysticks: list = field(default_factory=list)   # kept open, or pygame stops their events

    @property
    def gl_renderer(self) -> str:
        return self.ctx.info.get("GL_RENDERER", "")

    @property
    def software(self) -> bool:
        """Whether OpenGL is a software rasteriser (llvmpipe and friends)."""
        return any(k in self.gl_renderer.lower() for k in SOFTWARE_GL)

    def events(self):
        """This frame's window events as ``(kind, value)``: ``("quit", None)``,
        ``("resize", (w, h))``, ``("down", key)`` or ``("up", key)`` with canonical key names
        (a gamepad's stick and buttons arrive as keys too, :mod:`umbra.game.view.gamepad`),
        ``("move", (x, y))`` and ``("click", (x, y))`` for the mouse, ``("drag", dx)`` for
        horizontal motion with a button held."""
        import pygame

        out = []
        for ev in pygame.event.get():
            if ev.type in (pygame.JOYAXISMOTION, pygame.JOYBUTTONDOWN, pygame.JOYBUTTONUP,
                           pygame.JOYHATMOTION, pygame.JOYDEVICEADDED):
                out += self.pad_events(ev)
            elif ev.type == pygame.MOUSEMOTION:
                out.append(("move", tuple(ev.pos)))
                if any(ev.buttons) and ev.rel[0]:
                    out.append(("drag", int(ev.rel[0])))
            elif ev.type == pygame.MOUSEBUTTONDOWN and ev.button == 1:
                out.append(("click", tuple(ev.pos)))
            elif ev.type == pygame.QUIT:
                out.append(("quit", None))
            elif ev.type == pygame.VIDEORESIZE:
                self.size = (max(ev.w, 1), max(ev.h, 1))
                out.append(("resize", self.size))
            elif ev.type in (pygame.KEYDOWN, pygame.KEYUP):
                name = canonical_key(pygame.key.name(ev.key))
                out.append(("down" if ev.type == pygame.KEYDOWN else "up", name))
        return out

    def pad_events(self, ev) -> list:
        """A joystick event as key events (a newly plugged pad is opened)."""
        import pygame

        from umbra.game.view.gamepad import Gamepad

        if self.pads is None:
            self.pads = Gamepad()
        if ev.type == pygame.JOYDEVICEADDED:
            self.joysticks.append(pygame.joystick.Joystick(ev.device_index))
            return []
        if ev.type == pygame.JOYAXISMOTION:
            return self.pads.axis(ev.axis, ev.value)
        if ev.type == pygame.JOYHATMOTION:
            return self.pads.hat_motion(ev.value) if ev.hat == 0 else []
        return self.pads.button(ev.button, ev.type == pygame.JOYBUTTONDOWN)

    def save_screen(self, path) -> str | None:
        """Write the back buffer to ``path`` (PNG); returns an error message or None."""
        import pygame

        w, h = self.size
        data = self.ctx.screen.read(viewport=(0, 0, w, h), components=3, alignment=1)
        img = pygame.image.frombytes(data, (w, h), "RGB", True)
        try:
            pygame.image.save(img, str(path))
        except pygame.error as exc:
            return str(exc).strip()
        return None

    def set_caption(self, caption: str) -> None:
        import pygame

        pygame.display.set_caption(caption)

    def flip(self) -> None:
        import pygame

        pygame.display.flip()

    def close(self) -> None:
        import pygame

        pygame.quit()


def open_window(size: tuple[int, int], caption: str) -> Window:
    """A resizable double-buffered window with an OpenGL 4.3 core context.

    Raises
    ------
    NoDisplay
        When pygame cannot open it or the context is too old (the message says why).
    """
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    import moderngl
    import pygame

    try:
        pygame.display.init()   # fails when $DISPLAY names no running server
        pygame.font.init()
        pygame.joystick.init()  # pads plugged in now or later arrive as JOYDEVICEADDED
        # The pipeline's shaders are GLSL 4.30 (umbra.engine.gl.context.REQUIRED_GL).
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MAJOR_VERSION, 4)
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MINOR_VERSION, 3)
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_PROFILE_MASK, pygame.GL_CONTEXT_PROFILE_CORE)
        pygame.display.gl_set_attribute(pygame.GL_DOUBLEBUFFER, 1)
        pygame.display.set_mode(size, pygame.OPENGL | pygame.DOUBLEBUF | pygame.RESIZABLE)
        pygame.display.set_caption(caption)
        from umbra.engine.gl.context import from_window

        ctx = from_window()
    except (pygame.error, moderngl.Error, RuntimeError) as exc:  # no GLX, too old a GL, ...
        pygame.quit()
        raise NoDisplay(f"cannot open an OpenGL 4.3 core window "
                        f"({str(exc).strip() or type(exc).__name__})") from None
    return Window(ctx=ctx, size=tuple(size))

"""The pygame window with an OpenGL 4.1 core context: open, events, flip, screenshot.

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
    """No window can be opened here (no display server, or no OpenGL 4.1 for it)."""


class OldOpenGL(NoDisplay):
    """The machine's OpenGL is older than the game needs (the message names both)."""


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

    def flush(self) -> None:
        """Hand the GL commands queued so far to the driver without waiting (``glFlush``):
        llvmpipe starts rasterising the window's scene now instead of inside the flip,
        while the caller goes on with Python work. A no-op where no GL library is found."""
        fn = gl_flush_function()
        if fn is not None:
            fn()

    def close(self) -> None:
        import pygame

        pygame.quit()


_GL_FLUSH = []   # [glFlush or None], looked up once


def gl_flush_function():
    """``glFlush`` of the process's OpenGL library (ctypes), or None where none is found.

    The window's context is current in this thread (pygame made it), so the entry point
    of the system's GL library reaches it (libGL on Linux, dispatched by GLVND to the
    current GLX context; OpenGL.framework on macOS; opengl32 on Windows)."""
    if not _GL_FLUSH:
        import ctypes
        import ctypes.util

        fn = None
        names = {"darwin": ["OpenGL"], "win32": ["opengl32"]}.get(sys.platform, ["libGL.so.1", "GL"])
        for name in names:
            path = name if name.endswith(".1") else ctypes.util.find_library(name)
            if not path:
                continue
            try:
                lib = ctypes.WinDLL(path) if sys.platform == "win32" else ctypes.CDLL(path)
                fn = lib.glFlush
            except (OSError, AttributeError):
                continue
            fn.restype, fn.argtypes = None, []
            break
        _GL_FLUSH.append(fn)
    return _GL_FLUSH[0]


def gl_version_text(code: int) -> str:
    """``410`` -> ``"4.1"`` (moderngl's ``version_code``)."""
    return f"{code // 100}.{code % 100 // 10}"


def too_old_message(found: int, renderer: str = "") -> str:
    """The one line ``umbra play`` says on a machine whose OpenGL is below 4.1 core."""
    from umbra.engine.gl.context import WINDOW_GL

    what = f" ({renderer})" if renderer else ""
    return (f"OpenGL {gl_version_text(found)} found{what}, "
            f"OpenGL {gl_version_text(WINDOW_GL)} core needed")


def _found_version() -> tuple[int, str]:
    """Version and renderer of the context pygame makes when asked for nothing."""
    import moderngl
    import pygame

    for attr in (pygame.GL_CONTEXT_MAJOR_VERSION, pygame.GL_CONTEXT_MINOR_VERSION,
                 pygame.GL_CONTEXT_PROFILE_MASK):
        pygame.display.gl_set_attribute(attr, 0)
    pygame.display.set_mode((64, 64), pygame.OPENGL | pygame.HIDDEN)
    ctx = moderngl.create_context()
    return int(ctx.version_code), ctx.info.get("GL_RENDERER", "")


def open_window(size: tuple[int, int], caption: str) -> Window:
    """A resizable double-buffered window with an OpenGL 4.1 core context.

    The game's render path uses nothing beyond OpenGL 4.1 core
    (:data:`umbra.engine.gl.context.WINDOW_GL`, the last version macOS has).

    Raises
    ------
    NoDisplay
        When pygame cannot open it (the message says why); :class:`OldOpenGL` when the
        machine's OpenGL is older than 4.1 (the message names both versions).
    """
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    import moderngl
    import pygame

    from umbra.engine.gl.context import WINDOW_GL, from_window

    try:
        pygame.display.init()   # fails when $DISPLAY names no running server
        pygame.font.init()
    except pygame.error as exc:
        pygame.quit()
        raise NoDisplay(f"cannot open a window ({str(exc).strip()})") from None
    try:
        pygame.joystick.init()  # pads plugged in now or later arrive as JOYDEVICEADDED
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MAJOR_VERSION, WINDOW_GL // 100)
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MINOR_VERSION, WINDOW_GL % 100 // 10)
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_PROFILE_MASK, pygame.GL_CONTEXT_PROFILE_CORE)
        pygame.display.gl_set_attribute(pygame.GL_DOUBLEBUFFER, 1)
        pygame.display.set_mode(size, pygame.OPENGL | pygame.DOUBLEBUF | pygame.RESIZABLE)
        pygame.display.set_caption(caption)
        ctx = from_window()
    except (pygame.error, moderngl.Error, RuntimeError) as exc:  # no GLX, too old a GL, ...
        try:   # what is there, to say so
            found, renderer = _found_version()
        except (pygame.error, moderngl.Error, RuntimeError):
            found, renderer = 0, ""
        pygame.quit()
        if 0 < found < WINDOW_GL:
            raise OldOpenGL(too_old_message(found, renderer)) from None
        raise NoDisplay(f"cannot open an OpenGL {gl_version_text(WINDOW_GL)} core window "
                        f"({str(exc).strip() or type(exc).__name__})") from None
    return Window(ctx=ctx, size=tuple(size))

"""OpenGL context creation: headless EGL (tests, ``umbra render``) or the current window."""

from __future__ import annotations

import moderngl

REQUIRED_GL = 430  # headless: the parity tests' compute shaders are GLSL 4.30; llvmpipe gives 4.5
WINDOW_GL = 410    # the game's window: its render path is OpenGL 4.1 core (macOS's last)


def create_headless() -> moderngl.Context:
    """Create a standalone OpenGL 4.3+ core context without any window.

    Uses EGL first (works with no X server, e.g. Mesa llvmpipe), then the platform default.
    """
    errors = []
    for kwargs in ({"backend": "egl"}, {}):
        try:
            return moderngl.create_standalone_context(require=REQUIRED_GL, **kwargs)
        except Exception as exc:  # each backend fails with its own exception type
            errors.append(f"{kwargs.get('backend', 'default')}: {exc}")
    raise RuntimeError("no headless OpenGL 4.3 context available (" + "; ".join(errors) + ")")


def from_window() -> moderngl.Context:
    """Wrap the OpenGL 4.1+ context of the current window (pygame with OPENGL flag)."""
    return moderngl.create_context(require=WINDOW_GL)

"""Shader source loading: ``#include`` resolution and ``#define`` injection.

Shaders live in ``shaders/`` (a checkout) or in the installed ``umbra.shaders`` data
package. Shared code lives in ``shaders/common/*.glsl`` and is pulled in with
``#include "common/name.glsl"``. Each file is included at most once per program, so
includes need no guards of their own (they may still carry them). Constants that Python
and GLSL must agree on are injected as ``#define`` lines instead of being written twice.
"""

from __future__ import annotations

import re
from functools import lru_cache

import moderngl

from umbra.paths import shader_dir

GLSL_VERSION = "410 core"      # the game's render path: OpenGL 4.1 core (macOS stops there)
COMPUTE_VERSION = "430 core"   # compute shaders: the parity tests only
PACKING_EXTENSION = "GL_ARB_shading_language_packing"

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.MULTILINE)


class ShaderError(RuntimeError):
    """A shader failed to load or compile; the message names the files involved."""


@lru_cache(maxsize=None)
def _read(name: str) -> str:
    path = shader_dir() / name
    if not path.is_file():
        raise ShaderError(f"shader file not found: {path}")
    return path.read_text()


def _expand(name: str, seen: set[str]) -> str:
    if name in seen:
        return f"// {name} already included\n"
    seen.add(name)
    text = _read(name)

    def repl(m: re.Match) -> str:
        return _expand(m.group(1), seen)

    return f"// begin {name}\n" + _INCLUDE.sub(repl, text) + f"\n// end {name}\n"


def _format_define(key: str, value) -> str:
    if isinstance(value, bool):
        value = int(value)
    if isinstance(value, float):
        value = repr(float(value))
        if "e" not in value and "." not in value:
            value += ".0"
    return f"#define {key} {value}"


def load_source(name: str, defines: dict | None = None, version: str = GLSL_VERSION,
                builtin_packing: bool = True) -> str:
    """Return the full source of a shader file, includes expanded.

    Parameters
    ----------
    name : str
        Path relative to the shader directory, e.g. ``"gbuffer.frag"``.
    defines : dict, optional
        Constants injected as ``#define KEY VALUE`` right after ``#version``.
        Booleans become 0/1, floats always carry a decimal point.
    version : str
        The ``#version`` line's argument.
    builtin_packing : bool
        At :data:`GLSL_VERSION`, enable :data:`PACKING_EXTENSION` (used where the driver
        has it); False: leave it out and define ``UMBRA_NO_PACKING_EXT``, so
        ``shaders/common/packing.glsl`` uses its own arithmetic, as on a driver without
        the extension (the tests compile every shader both ways).
    """
    body = _expand(name, set())
    lines = [f"#version {version}"]
    if version == GLSL_VERSION and builtin_packing:
        # GLSL 4.20's packing built-ins where the driver has them as an extension
        # (shaders/common/packing.glsl falls back to integer arithmetic without).
        lines.append(f"#extension {PACKING_EXTENSION} : enable")
    elif version == GLSL_VERSION:
        lines.append("#define UMBRA_NO_PACKING_EXT 1")
    for key, value in (defines or {}).items():
        lines.append(_format_define(key, value))
    return "\n".join(lines) + "\n" + body


def program(ctx: moderngl.Context, vert: str, frag: str | None = None,
            defines: dict | None = None, builtin_packing: bool = True) -> moderngl.Program:
    """Compile and link a vertex (+ fragment) program from shader files (GLSL 4.10 core;
    ``builtin_packing``: see :func:`load_source`)."""
    try:
        return ctx.program(
            vertex_shader=load_source(vert, defines, builtin_packing=builtin_packing),
            fragment_shader=load_source(frag, defines, builtin_packing=builtin_packing) if frag else None,
        )
    except moderngl.Error as exc:  # carry the file names into the message
        raise ShaderError(f"{vert} / {frag}: {exc}") from exc


def compute(ctx: moderngl.Context, comp: str, defines: dict | None = None) -> moderngl.ComputeShader:
    """Compile a compute shader from a shader file."""
    try:
        return ctx.compute_shader(load_source(comp, defines, COMPUTE_VERSION))
    except moderngl.Error as exc:
        raise ShaderError(f"{comp}: {exc}") from exc

"""FXAA-style anti-aliasing: ``ldr`` (the resolve's tone-mapped image) -> ``final``.

One fullscreen draw of ``shaders/fxaa.frag`` (edge direction from four diagonal luma
taps, then a directional average, Lottes' cheapest FXAA variant). Runs only with
``RenderSettings.fxaa``; the resolve then writes ``ldr`` instead of ``final``. Its
constants are :data:`FXAA_DEFINES`. Cost: see ``docs/benchmarks.md`` (``bench/frame.py``).
"""

from __future__ import annotations

from umbra.engine.gl import shaders
from umbra.engine.gl.geometry import fullscreen_vao
from umbra.engine.gl.passes.base import Pass, bind_textures

#: Local contrast below max(EDGE_MIN, EDGE_REL x local max luma) is not an edge; the
#: direction is normalised by its smaller component plus max(REDUCE_MUL x mean luma,
#: REDUCE_MIN) and the search spans at most SPAN_MAX texels (the usual FXAA values).
FXAA_DEFINES = {"FXAA_EDGE_MIN": 1.0 / 24.0, "FXAA_EDGE_REL": 1.0 / 8.0,
                "FXAA_REDUCE_MUL": 1.0 / 8.0, "FXAA_REDUCE_MIN": 1.0 / 128.0, "FXAA_SPAN_MAX": 8.0}


class FXAAPass(Pass):
    """Anti-alias ``ldr`` into ``final`` (RGBA8, linear filtering); disabled unless
    ``settings.fxaa``.

    Parameters
    ----------
    ctx : moderngl.Context
    targets : TargetPool
    settings : RenderSettings
    """
    name = "fxaa"
    reads = ("ldr",)
    writes = ("final",)

    def __init__(self, ctx, targets, settings):
        super().__init__(ctx, targets, settings)
        self.enabled = bool(getattr(settings, "fxaa", False))
        self.prog = self.vao = None
        if self.enabled:
            self.prog = shaders.program(ctx, "fullscreen.vert", "fxaa.frag", defines=FXAA_DEFINES)
            self.vao = fullscreen_vao(ctx, self.prog)

    def resize(self, w, h):
        """(Re)create ``final`` at (w, h) when enabled (else the resolve owns it)."""
        if self.enabled:
            self.targets.ensure("final", (w, h), 4, "f1", filter_linear=True)

    def execute(self, frame, view):
        """Draw ``final`` from ``ldr``."""
        self.targets.framebuffer(("final",)).use()
        bind_textures(self.prog, self.targets, u_src="ldr")
        self.vao.render()

    def release(self):
        """Free the shader program and its vertex array."""
        if self.prog is not None:
            self.vao.release(), self.prog.release()

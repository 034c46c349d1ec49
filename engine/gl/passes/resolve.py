"""Resolve: albedo x (ambient x AO + direct) + volumetric, tone mapped, sRGB -> ``final``.

``volumetric`` is optional: a pass inserted after ``spotlights`` may write it (linear
HDR radiance, any resolution: it is sampled filtered); when it is missing or that pass
is disabled, it counts as 0. ``final`` is RGBA8 holding sRGB-encoded colour.
"""

from __future__ import annotations


from engine.gl import shaders
from engine.gl.geometry import fullscreen_vao
from engine.gl.passes.base import Pass, bind_textures, set_uniforms

EXPOSURE = 1.0


class ResolvePass(Pass):
    """Compose the final image: albedo x (ambient x AO + direct) + volumetric -> ``final``.

    Tone mapped with exposure :data:`EXPOSURE` and sRGB encoded into ``final`` (RGBA8,
    linear filtering). ``volumetric`` is optional: it counts as 0 when that target is
    missing or ``use_volumetric`` is False (the renderer clears it when the volumetric
    pass is disabled).

    Parameters
    ----------
    ctx : moderngl.Context
    targets : TargetPool
    settings : RenderSettings
    """
    name = "resolve"
    reads = ("albedo", "ao", "direct", "volumetric?")
    writes = ("final",)

    def __init__(self, ctx, targets, settings):
        super().__init__(ctx, targets, settings)
        self.prog = shaders.program(ctx, "fullscreen.vert", "resolve.frag")
        self.vao = fullscreen_vao(ctx, self.prog)
        self.use_volumetric = True   # the renderer turns this off when that pass is off

    def resize(self, w, h):
        """(Re)create ``final`` (RGBA8, linear filtering) at (w, h)."""
        self.targets.ensure("final", (w, h), 4, "f1", filter_linear=True)

    def execute(self, frame, view):
        """Draw ``final`` for one frame; ``frame.ambient`` scales the AO term."""
        fbo = self.targets.framebuffer(("final",))
        fbo.use()
        has_vl = self.use_volumetric and self.targets.has("volumetric")
        samplers = dict(u_albedo="albedo", u_ao="ao", u_direct="direct")
        if has_vl:
            samplers["u_volumetric"] = "volumetric"
        bind_textures(self.prog, self.targets, **samplers)
        if not has_vl and "u_volumetric" in self.prog:
            self.prog["u_volumetric"].value = 0  # never sampled; keep the unit valid
        set_uniforms(self.prog, u_has_volumetric=int(has_vl), u_ambient=float(frame.ambient),
                     u_exposure=EXPOSURE)
        self.vao.render()

    def release(self):
        """Free the shader program and its vertex array."""
        self.vao.release(), self.prog.release()

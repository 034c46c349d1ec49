"""Resolve: albedo x (ambient x AO + direct) + volumetric, tone mapped, sRGB -> ``final``.

``volumetric`` is optional: a pass inserted after ``spotlights`` may write it (linear
HDR radiance, any resolution: it is sampled filtered); when it is missing or that pass
is disabled, it counts as 0. ``final`` is RGBA8 holding sRGB-encoded colour.

Reduced-resolution pipeline (``RenderSettings.effects_scale`` 2): AO and volumetric light
come from the half-resolution effects texels (target alias ``effects``), upsampled per
pixel by ``shaders/common/upsample.glsl`` (bilinear weights times how well the pixel lies
on each texel's tangent plane and shares its normal, so nothing bleeds across a depth
edge). ``RenderSettings.ambient_hemi`` > 0 makes the ambient term depend on the normal.
``RenderSettings.upsample_normals`` off makes the upsample compare depths alone (then,
without the hemisphere ambient, the full-resolution normal is not fetched).
With ``RenderSettings.fxaa`` the resolve writes ``ldr`` and the FXAA pass ``final``.
"""

from __future__ import annotations


from umbra.engine.gl import shaders
from umbra.engine.gl.geometry import fullscreen_vao
from umbra.engine.gl.passes.base import Pass, bind_textures, set_uniforms

import numpy as np

EXPOSURE = 1.0
# Sky axis of the hemisphere ambient: tilted off vertical so that the four side faces of
# a box also differ from each other (the diagonal in x and z gives each its own shade).
AMBIENT_AXIS = tuple(np.array([0.35, 0.8, 0.5]) / np.linalg.norm([0.35, 0.8, 0.5]))


def resolve_defines(settings) -> dict:
    """The #defines of resolve.frag: ``UP_NORMALS``, ``RESOLVE_EFFECTS``, ``AMBIENT_HEMI_ON``,
    ``AMBIENT_HEMI``, ``AMBIENT_AXIS`` (a GLSL vec3 literal) for ``settings``."""
    hemi = float(getattr(settings, "ambient_hemi", 0.0))
    if not 0.0 <= hemi <= 1.0:
        raise ValueError(f"ambient_hemi must be in [0, 1], got {hemi!r}")
    return {
        "UP_NORMALS": int(bool(getattr(settings, "upsample_normals", True))),
        "RESOLVE_EFFECTS": int(getattr(settings, "effects_scale", 1) > 1),
        "AMBIENT_HEMI_ON": int(hemi > 0.0),
        "AMBIENT_HEMI": hemi,
        "AMBIENT_AXIS": "vec3(%r, %r, %r)" % tuple(float(x) for x in AMBIENT_AXIS),
    }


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
        self.defines = resolve_defines(settings)
        self.effects = bool(self.defines["RESOLVE_EFFECTS"])
        self.prog = shaders.program(ctx, "fullscreen.vert", "resolve.frag", defines=self.defines)
        self.vao = fullscreen_vao(ctx, self.prog)
        self.use_volumetric = True   # the renderer turns this off when that pass is off
        self.output = "ldr" if getattr(settings, "fxaa", False) else "final"

    def resize(self, w, h):
        """(Re)create ``final`` (RGBA8, linear filtering) at (w, h) (``ldr`` with FXAA)."""
        self.targets.ensure(self.output, (w, h), 4, "f1", filter_linear=True)

    def execute(self, frame, view):
        """Draw ``final`` for one frame; ``frame.ambient`` scales the AO term."""
        fbo = self.targets.framebuffer((self.output,))
        fbo.use()
        if self.effects:
            has_vl = self.use_volumetric and self.targets.resolve("effects") == "effects_vl_tmp"
            samplers = dict(u_albedo="albedo", u_direct="direct", u_effects="effects",
                            u_effects_depth="effects_depth", u_depth="depth")
            if self.defines["UP_NORMALS"] or self.defines["AMBIENT_HEMI_ON"]:
                samplers["u_normal"] = "normal"
        else:
            has_vl = self.use_volumetric and self.targets.has("volumetric")
            samplers = dict(u_albedo="albedo", u_ao="ao", u_direct="direct")
            if self.defines["AMBIENT_HEMI_ON"]:
                samplers["u_normal"] = "normal"
            if has_vl:
                samplers["u_volumetric"] = "volumetric"
        bind_textures(self.prog, self.targets, **samplers)
        if not has_vl and "u_volumetric" in self.prog:
            self.prog["u_volumetric"].value = 0  # never sampled; keep the unit valid
        set_uniforms(self.prog, u_has_volumetric=int(has_vl), u_ambient=float(frame.ambient),
                     u_exposure=EXPOSURE, u_inv_view=view.inv_view, u_far=float(view.far),
                     **(view.ray_uniforms() if self.effects else {}))
        self.vao.render()

    def release(self):
        """Free the shader program and its vertex array."""
        self.vao.release(), self.prog.release()

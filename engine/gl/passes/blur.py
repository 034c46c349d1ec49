"""Depth-aware separable Gaussian on the raw AO: ``ao_raw`` -> ``ao``.

One shader (``blur_bilateral.frag``), run once per axis through ``ao_blur_tmp``.
A tap counts only when it lies near the centre pixel's tangent plane (tolerance
``BLUR_PLANE_TOL`` x depth) and has a similar normal, so obscurance does not bleed
across silhouettes or around creases. With blur off, ``ao`` is a copy of ``ao_raw``;
with AO off, 1.
"""

from __future__ import annotations

from engine.gl import shaders
from engine.gl.geometry import fullscreen_vao
from engine.gl.passes.base import Pass, bind_textures, set_uniforms

BLUR_PLANE_TOL = 0.02      # plane distance / depth; about 10x the depth error of ao_raw taps


def blur_defines(settings) -> dict:
    """The #defines of blur_bilateral.frag for ``settings``.

    Parameters
    ----------
    settings : RenderSettings
        Supplies ``ao_blur_radius`` (pixels).

    Returns
    -------
    dict
        ``BLUR_RADIUS`` (int, at least 1), ``BLUR_SIGMA`` (``max(0.5, radius / 2)``
        pixels) and ``BLUR_PLANE_TOL`` (:data:`BLUR_PLANE_TOL`, plane distance / depth).
    """
    r = max(1, int(settings.ao_blur_radius))
    return {"BLUR_RADIUS": r, "BLUR_SIGMA": max(0.5, r / 2.0),
            "BLUR_PLANE_TOL": BLUR_PLANE_TOL}


class BlurPass(Pass):
    """Depth- and normal-aware separable Gaussian: ``ao_raw`` -> ``ao``.

    Two passes (horizontal into ``ao_blur_tmp``, vertical into ``ao``). With
    ``settings.ao_blur`` off ``ao`` is a copy of ``ao_raw``; with ``settings.ao`` off it is
    cleared to 1.

    Parameters
    ----------
    ctx : moderngl.Context
    targets : TargetPool
    settings : RenderSettings
        The radius is compiled into the shader (:func:`blur_defines`).
    """
    name = "blur"
    reads = ("ao_raw", "depth", "normal")
    writes = ("ao",)

    def __init__(self, ctx, targets, settings):
        super().__init__(ctx, targets, settings)
        self.prog = shaders.program(ctx, "fullscreen.vert", "blur_bilateral.frag",
                                    defines=blur_defines(settings))
        self.vao = fullscreen_vao(ctx, self.prog)

    def resize(self, w, h):
        """(Re)create ``ao_blur_tmp`` and ``ao`` (both R16F) at (w, h)."""
        self.targets.ensure("ao_blur_tmp", (w, h), 1, "f2")
        self.targets.ensure("ao", (w, h), 1, "f2")

    def execute(self, frame, view):
        """Fill ``ao`` for one frame: blurred, copied or cleared as the settings say."""
        out = self.targets.framebuffer(("ao",))
        if not self.settings.ao:
            out.use()
            out.clear(1.0, 1.0, 1.0, 1.0)
            return
        if not self.settings.ao_blur:
            self.ctx.copy_framebuffer(out, self.targets.framebuffer(("ao_raw",)))
            return
        w, h = view.size
        set_uniforms(self.prog, u_inv_proj=view.inv_proj, u_size=(float(w), float(h)),
                     u_far=float(view.far))
        for src, dst, axis in (("ao_raw", "ao_blur_tmp", (1, 0)), ("ao_blur_tmp", "ao", (0, 1))):
            fbo = self.targets.framebuffer((dst,))
            fbo.use()
            bind_textures(self.prog, self.targets, u_src=src, u_depth="depth", u_normal="normal")
            self.prog["u_axis"].value = axis
            self.vao.render()

    def release(self):
        """Free the shader program and its vertex array."""
        self.vao.release(), self.prog.release()

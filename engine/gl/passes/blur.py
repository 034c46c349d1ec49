"""Depth-aware separable Gaussian on the raw AO: ``ao_raw`` -> ``ao``.

One shader (``blur_bilateral.frag``) in three stages: a pack draw puts each pixel's
AO, depth and normal losslessly into one RGBA32UI texel (``ao_blur_pack_tmp``), then
one run per axis (through ``ao_blur_tmp``, same format) fetches a single texel per tap
instead of three (29.0 -> 26.2 ms for both axes on the warehouse at 960x540, llvmpipe;
output within one half-float ulp of the three-fetch blur, tests/test_render_cache.py).
A tap counts only when it lies near the centre pixel's tangent plane (tolerance
``BLUR_PLANE_TOL`` x depth) and has a similar normal, so obscurance does not bleed
across silhouettes or around creases. With blur off, ``ao`` is a copy of ``ao_raw``;
with AO off, 1.

The reduced pipeline's blur while upscaled (``ao_upscale_blur`` without ``ao_blur``)
runs, with ``ao_upscale_blur_2d``, as one draw over the (2r+1)^2 effects texels around
each (``BLUR_STAGE 3``, sigma :data:`BLUR_2D_SIGMA` x r) instead of the separable pair:
at r 1 the same 8 neighbour fetches as the pair at r 2, one draw and no intermediate
target (9.5 -> 5.7 CPU ms at 672x384, ``docs/benchmarks.md``, issue 22).
"""

from __future__ import annotations

from umbra.engine.gl import shaders
from umbra.engine.gl.geometry import fullscreen_vao
from umbra.engine.gl.passes.ao import EFFECTS_DTYPE, blur_radius, effects_size
from umbra.engine.gl.passes.base import Pass, bind_textures, set_uniforms

BLUR_PLANE_TOL = 0.02      # plane distance / depth; about 10x the depth error of ao_raw taps


#: Gaussian sigma over radius of the one-pass 2D blur while upscaled (BLUR_STAGE 3): at
#: radius 1 a side texel keeps 0.61 and a corner 0.37 of the centre's weight, about what
#: the separable pair at radius 2 (sigma 1) gives its nearest taps.
BLUR_2D_SIGMA = 1.0


def blur_defines(settings, radius: int | None = None, two_d: bool = False) -> dict:
    """The #defines of blur_bilateral.frag for ``settings``.

    Parameters
    ----------
    settings : RenderSettings
        Supplies ``ao_blur_radius`` (pixels).
    radius : int, optional
        This radius instead (the reduced pipeline's blur while upscaled,
        ``ao_upscale_blur``).
    two_d : bool
        The one-pass 2D stage (``ao_upscale_blur_2d``): sigma :data:`BLUR_2D_SIGMA` x radius.

    Returns
    -------
    dict
        ``BLUR_RADIUS`` (int, at least 1), ``BLUR_SIGMA`` (``max(0.5, radius / 2)``
        pixels, or :data:`BLUR_2D_SIGMA` x radius in 2D) and ``BLUR_PLANE_TOL``
        (:data:`BLUR_PLANE_TOL`, plane distance / depth).
    """
    r = max(1, int(settings.ao_blur_radius if radius is None else radius))
    sigma = BLUR_2D_SIGMA * r if two_d else max(0.5, r / 2.0)
    return {"BLUR_RADIUS": r, "BLUR_SIGMA": sigma, "BLUR_PLANE_TOL": BLUR_PLANE_TOL}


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
        self.scale = int(settings.effects_scale)
        self._by_radius: dict = {}    # reduced pipeline: radius -> (programs, vaos)
        self._two_d: dict = {}        # reduced pipeline: radius -> (program, vao) of stage 3
        if self.scale > 1:
            if settings.ao_blur:
                self._stages(blur_radius(settings))
        else:
            d = blur_defines(settings)
            self.progs = [shaders.program(ctx, "fullscreen.vert", "blur_bilateral.frag",
                                          defines={**d, "BLUR_STAGE": k}) for k in range(3)]
            self.vaos = [fullscreen_vao(ctx, p) for p in self.progs]

    def _stages(self, radius: int):
        """The reduced pipeline's two axis programs at ``radius`` (index 1 and 2, as in
        the full pipeline: there is no pack stage), made when first needed."""
        if radius not in self._by_radius:
            d = {**blur_defines(self.settings, radius), "BLUR_EFFECTS": 1, "BLUR_SCALE": self.scale}
            progs = [shaders.program(self.ctx, "fullscreen.vert", "blur_bilateral.frag",
                                     defines={**d, "BLUR_STAGE": k}) for k in (1, 2)]
            progs.insert(0, progs[0])
            self._by_radius[radius] = (progs, [fullscreen_vao(self.ctx, p) for p in progs])
        return self._by_radius[radius]

    def _stage_2d(self, radius: int):
        """The reduced pipeline's one-pass 2D program at ``radius`` (BLUR_STAGE 3), made
        when first needed."""
        if radius not in self._two_d:
            d = {**blur_defines(self.settings, radius, two_d=True), "BLUR_EFFECTS": 1,
                 "BLUR_SCALE": self.scale, "BLUR_STAGE": 3}
            prog = shaders.program(self.ctx, "fullscreen.vert", "blur_bilateral.frag", defines=d)
            self._two_d[radius] = (prog, fullscreen_vao(self.ctx, prog))
        return self._two_d[radius]

    def resize(self, w, h):
        """(Re)create ``ao_blur_pack``, ``ao_blur_tmp`` (RGBA32UI) and ``ao`` (R16F) at (w, h)."""
        if self.scale > 1:
            size = effects_size(w, h, self.scale)
            self.targets.ensure("ao_blur_tmp", size, *EFFECTS_DTYPE)
            self.targets.ensure("effects_ao_tmp", size, 4, "f2", filter_linear=True)
            self.targets.alias("effects", "effects_ao_tmp")
            self.targets.alias("ao", "effects_ao_tmp")      # debug view: AO in red
            return
        self.targets.ensure("ao_blur_pack_tmp", (w, h), 4, "u4")
        self.targets.ensure("ao_blur_tmp", (w, h), 4, "u4")
        self.targets.ensure("ao", (w, h), 1, "f2")

    def execute(self, frame, view):
        """Fill ``ao`` for one frame: blurred, copied or cleared as the settings say."""
        if self.scale > 1:
            self._execute_effects(view)
            return
        out = self.targets.framebuffer(("ao",))
        if not self.settings.ao:
            out.use()
            out.clear(1.0, 1.0, 1.0, 1.0)
            return
        if not self.settings.ao_blur:
            self.ctx.copy_framebuffer(out, self.targets.framebuffer(("ao_raw",)))
            return
        w, h = view.size
        pack, horiz, vert = self.progs
        fbo = self.targets.framebuffer(("ao_blur_pack_tmp",))
        fbo.use()
        bind_textures(pack, self.targets, u_src="ao_raw", u_depth="depth", u_normal="normal")
        self.vaos[0].render()
        for prog, vao, src, dst, axis in ((horiz, self.vaos[1], "ao_blur_pack_tmp", "ao_blur_tmp", (1, 0)),
                                          (vert, self.vaos[2], "ao_blur_tmp", "ao", (0, 1))):
            set_uniforms(prog, u_inv_proj=view.inv_proj, u_size=(float(w), float(h)),
                         u_far=float(view.far), u_axis=axis)
            fbo = self.targets.framebuffer((dst,))
            fbo.use()
            bind_textures(prog, self.targets, u_pack=src)
            vao.render()

    def _execute_effects(self, view):
        w, h = view.size
        self.targets.alias("effects", "effects_ao_tmp")
        radius = blur_radius(self.settings, view.upscale)
        if radius == 0:
            return      # the AO pass wrote the effects values itself
        if not self.settings.ao_blur and getattr(self.settings, "ao_upscale_blur_2d", False):
            prog, vao = self._stage_2d(radius)      # the blur while upscaled, in one draw
            set_uniforms(prog, u_inv_proj=view.inv_proj, u_size=(float(w), float(h)),
                         u_far=float(view.far), u_axis=(1, 0))
            self.targets.framebuffer(("effects_ao_tmp",)).use()
            bind_textures(prog, self.targets, u_pack="ao_pack")
            vao.render()
            return
        progs, vaos = self._stages(radius)
        steps = [(1, "ao_pack", ("ao_blur_tmp",), (1, 0)), (2, "ao_blur_tmp", ("effects_ao_tmp",), (0, 1))]
        for k, src, dst, axis in steps:
            prog = progs[k]
            set_uniforms(prog, u_inv_proj=view.inv_proj, u_size=(float(w), float(h)),
                         u_far=float(view.far), u_axis=axis)
            self.targets.framebuffer(dst).use()
            bind_textures(prog, self.targets, u_pack=src)
            vaos[k].render()

    def release(self):
        """Free the shader programs and their vertex arrays."""
        made = list(self._by_radius.values()) if self.scale > 1 else [(self.progs, self.vaos)]
        for progs, vaos in made:
            for vao in vaos:
                vao.release()
            for prog in {id(p): p for p in progs}.values():   # the reduced list holds one twice
                prog.release()
        for prog, vao in self._two_d.values():
            vao.release(), prog.release()
        self._by_radius, self._two_d = {}, {}

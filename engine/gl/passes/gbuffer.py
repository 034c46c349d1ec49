"""G-buffer: albedo, view-space normal and linear view depth of the nearest surface.

Targets: ``albedo`` RGBA8 (alpha: 1, or with ``RenderSettings.hemi_in_albedo`` the
hemisphere ambient's ``0.5 + 0.5 dot(n_world, AMBIENT_AXIS)``), ``normal`` RGBA16F (xyz view-space unit normal, w = 1 on
geometry), ``depth`` R32F linear depth in metres (background = camera far), and the
hardware depth buffer ``zbuffer`` that the deferred spotlights test their volumes
against. Depth is stored linear and in 32 bits because AO and the lights rebuild
positions from it: the hyperbolic z-buffer loses metres of precision far away.

With ``RenderSettings.albedo_in_depth`` (:func:`albedo_in_depth`) ``albedo`` is RG32F
instead: the linear depth again (but for its lowest bit) and the albedo and the
hemisphere input bit-packed (``shaders/common/albedo_depth.glsl``; :func:`unpack_albedo`
is its numpy form, which ``Renderer.read("albedo")`` applies), so the resolve fetches
one texel for both; the other passes keep reading ``depth``, whose single channel costs
them less per fetch than two.
"""

from __future__ import annotations

import moderngl
import numpy as np

from umbra.engine.gl import shaders
from umbra.engine.gl.passes.base import Pass, set_uniforms
from umbra.engine.gl.targets import DEPTH

# Sky axis of the hemisphere ambient (RenderSettings.ambient_hemi): tilted off vertical so
# that the four side faces of a box also differ from each other (the diagonal in x and z
# gives each its own shade). The resolve applies it; with RenderSettings.hemi_in_albedo
# the G-buffer writes dot(n_world, AMBIENT_AXIS) into albedo's alpha.
AMBIENT_AXIS = tuple(float(x) for x in np.array([0.35, 0.8, 0.5]) / np.linalg.norm([0.35, 0.8, 0.5]))
ALL, NONE = (True,) * 4, (False,) * 4     # an attachment's colour mask


def albedo_in_depth(settings) -> bool:
    """True when ``settings`` put the albedo into the linear depth's texel.

    ``RenderSettings.albedo_in_depth`` in the reduced-resolution pipeline
    (``effects_scale`` > 1), where the resolve fetches the depth anyway: ``albedo`` is
    then RG32F, the linear depth and the albedo and the hemisphere input packed into the
    two floats' bits (``shaders/common/albedo_depth.glsl``), and the resolve fetches one
    texel for both.

    Parameters
    ----------
    settings : RenderSettings

    Returns
    -------
    bool
    """
    return bool(getattr(settings, "albedo_in_depth", False)) and int(getattr(settings, "effects_scale", 1)) > 1


def unpack_albedo(packed: np.ndarray) -> np.ndarray:
    """The albedo of packed texels (``albedo`` with ``RenderSettings.albedo_in_depth``).

    Parameters
    ----------
    packed : ndarray of float32, shape (..., 2)
        Packed texels (``pack_albedo_depth`` of ``shaders/common/albedo_depth.glsl``).

    Returns
    -------
    ndarray of float32, shape (..., 4)
        Red, green, blue and the hemisphere input in [0, 1], multiples of 1/255: what an
        RGBA8 ``albedo`` reads back as (a cleared texel reads as black).
    """
    u = np.ascontiguousarray(packed, np.float32).view(np.uint32)
    x, y = u[..., 0], u[..., 1]
    rgb = np.stack([y & 255, (y >> 8) & 255, ((y >> 16) & 127) | ((y >> 24) & 128)], axis=-1)
    hemi = 2.0 * (((y >> 23) & 255).astype(np.float32) - 1.0) + (x & 1).astype(np.float32)
    return np.concatenate([rgb.astype(np.float32), hemi[..., None]], axis=-1) / np.float32(255.0)


class GBufferPass(Pass):
    """Rasterise the scene into ``albedo``, ``normal``, ``depth`` and ``zbuffer``.

    ``albedo`` RGBA8, ``normal`` RGBA16F (view-space unit normal, w = 1 on geometry),
    ``depth`` R32F linear view depth in metres (the camera's far distance on the
    background) and the hardware depth buffer ``zbuffer``.

    Parameters
    ----------
    ctx : moderngl.Context
    targets : TargetPool
    settings : RenderSettings
    """
    name = "gbuffer"
    reads = ()
    writes = ("albedo", "normal", "depth", "zbuffer")

    def __init__(self, ctx, targets, settings):
        super().__init__(ctx, targets, settings)
        defines = {}
        if getattr(settings, "hemi_in_albedo", False) and float(settings.ambient_hemi) > 0.0:
            defines = {"HEMI_IN_ALBEDO": 1, "AMBIENT_AXIS": "vec3(%r, %r, %r)" % AMBIENT_AXIS}
        # every scene vertex carries its face's normal: flat varyings, one interpolated
        defines["GBUFFER_FLAT"] = int(bool(getattr(settings, "gbuffer_flat", False)))
        # the albedo also packed into the depth texel's second channel (for the resolve)
        self.albedo_in_depth = albedo_in_depth(settings)
        defines["ALBEDO_IN_DEPTH"] = int(self.albedo_in_depth)
        self.prog = shaders.program(ctx, "gbuffer.vert", "gbuffer.frag", defines=defines)
        self.one_clear = bool(getattr(settings, "gbuffer_one_clear", False))
        self.cull = bool(getattr(settings, "gbuffer_cull", False))

    def resize(self, w, h):
        """(Re)create the four G-buffer targets at (w, h)."""
        t = self.targets
        if self.albedo_in_depth:
            t.ensure("albedo", (w, h), 2, "f4")   # (linear depth, packed albedo)
        else:
            t.ensure("albedo", (w, h), 4, "f1")
        t.ensure("normal", (w, h), 4, "f2")
        t.ensure("depth", (w, h), 1, "f4")
        t.ensure("zbuffer", (w, h), 1, DEPTH)

    def execute(self, frame, view):
        """Clear the G-buffer and draw the scene into it with depth test ``<``."""
        # Each target cleared once: the linear depth to "far" (the background must read as
        # far, not 0), the others to 0.
        gbuf = self.targets.framebuffer(("albedo", "normal", "depth"), "zbuffer")
        # (albedo_in_depth: the albedo's x is a linear depth too, cleared with it to far,
        # and its packed y to 0, which reads as black)
        far_albedo = self.albedo_in_depth
        if self.one_clear:
            # Both clears through the framebuffer that draws, its colour mask picking the
            # targets: llvmpipe keeps them and the draw in one scene, where a clear
            # through a framebuffer of its own is a scene of its own (issue 22: about
            # 1.2 of the pass's 11 CPU ms at 960x540).
            gbuf.color_mask = (NONE if far_albedo else ALL, ALL, NONE)
            gbuf.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            gbuf.color_mask = (ALL if far_albedo else NONE, NONE, ALL)
            gbuf.clear(float(view.far), 0.0, 0.0, 0.0, depth=1.0)
            gbuf.color_mask = (ALL, ALL, ALL)
        else:   # through two other framebuffers (the way before)
            zero, far = (("normal",), ("albedo", "depth")) if far_albedo else (("albedo", "normal"), ("depth",))
            self.targets.framebuffer(zero, "zbuffer").clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            self.targets.framebuffer(far).clear(float(view.far), 0.0, 0.0, 0.0)
        gbuf.use()
        ctx = self.ctx
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "<"
        set_uniforms(self.prog, u_view=view.view, u_proj=view.proj)
        # less the boxes cut away for the camera; with gbuffer_cull, their back faces too
        view.scene.draw(self.prog, camera=True, cull_boxes=self.cull)
        ctx.disable(moderngl.DEPTH_TEST)

"""Deferred spotlights: each visible light's lit volume adds its direct light.

Per light, the bounding cone (``umbra.engine.gl.geometry.cone_volume``, height R, radius
R tan(outer)) is drawn with back faces only and depth test ``>=`` against the G-buffer's
``zbuffer``: a fragment survives only where the visible surface lies in front of the
volume's back side, which works with the camera inside the volume too (no front faces
to lose at the near plane). The fragment shader evaluates the shared light model of
``common/cone.glsl`` and the shadow map and blends additively into HDR targets:

- ``direct`` RGBA16F: sum of colour * E(x) * max(0, n.l) * visibility (rgb).
- ``shadow`` RG16F: x = sum of shadow visibility, y = number of lit volumes covering
  the pixel (debug view and tests).
"""

from __future__ import annotations

import moderngl
import numpy as np

from umbra.engine.frame import cross3
from umbra.engine.gl import shaders
from umbra.engine.gl.geometry import cone_volume
from umbra.engine.gl.light_batch import LIGHT_SLOTS
from umbra.engine.gl.passes.ao import effects_size
from umbra.engine.gl.passes.base import Pass, bind_textures, set_uniforms

SHADOW_NORMAL_OFFSET = 1.5  # shadow texels
VOLUME_MARGIN = 1.02        # the drawn cone is this much larger than the bound


def direct_scale(settings) -> int:
    """Downscale of the ``direct`` target: ``RenderSettings.direct_scale`` in the
    reduced-resolution pipeline with the deferred lighting (the effects' grid, which the
    resolve upsamples), else 1."""
    scale = int(getattr(settings, "direct_scale", 1))
    if scale not in (1, 2):
        raise ValueError(f"direct_scale must be 1 or 2, got {scale!r}")
    if int(getattr(settings, "effects_scale", 1)) != 2 or getattr(settings, "lighting", "deferred") != "deferred":
        return 1
    return scale


def light_model_matrix(light, basis: np.ndarray) -> np.ndarray:
    """World matrix placing the unit cone of :func:`cone_volume` over ``light``'s volume.

    Parameters
    ----------
    light : Spotlight
        Supplies position, range and outer angle.
    basis : ndarray, shape (3, 3)
        Rows u, v, axis of the light frame (:func:`light_basis`).

    Returns
    -------
    ndarray, shape (4, 4)
        float64; scales the unit cone to height ``range * VOLUME_MARGIN`` and base
        radius ``height * tan(outer_angle)`` and moves its apex to the light.
    """
    r = float(light.range) * VOLUME_MARGIN
    rad = r * np.tan(float(light.outer_angle))
    m = np.eye(4)
    m[:3, 0] = basis[0] * rad
    m[:3, 1] = basis[1] * rad
    m[:3, 2] = basis[2] * r
    m[:3, 3] = np.asarray(light.position, float)
    return m


def light_basis(axis: np.ndarray) -> np.ndarray:
    """Rows u, v, axis of a right-handed orthonormal frame (any u, v: the cone is round).

    Parameters
    ----------
    axis : array_like, shape (3,)
        Any non-zero length; normalised here.

    Returns
    -------
    ndarray, shape (3, 3)
        float64 rows ``u, v, axis``. Not the same u, v as
        :meth:`umbra.engine.cone.Spotlight.basis`; only the axis matters for drawing the cone.
    """
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    h = np.array([0.0, 1.0, 0.0]) if abs(a[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = cross3(h, a)
    u /= np.linalg.norm(u)
    return np.array([u, cross3(a, u), a])


class SpotlightPass(Pass):
    """Deferred spotlights: each visible light's cone volume is drawn and shaded.

    Writes ``direct`` (RGBA16F, additive sum of every light's shadowed direct light) and,
    with ``settings.stats``, ``shadow`` (RG16F: visibility and coverage summed). The
    volume's back faces are drawn (front faces culled) with depth test ``>=`` against the G-buffer's ``zbuffer``, so only pixels whose surface lies in
    front of the volume's far side are shaded; the shader discards the rest (background,
    and points inside the bounding cone but outside the lit volume).

    Parameters
    ----------
    ctx : moderngl.Context
    targets : TargetPool
    settings : RenderSettings
        ``shadow_pcf`` is compiled into the shader.
    """
    name = "spotlights"
    reads = ("depth", "normal", "zbuffer", "shadow_map0")
    writes = ("direct", "shadow")

    def __init__(self, ctx, targets, settings):
        super().__init__(ctx, targets, settings)
        # ``shadow`` (visibility, coverage) only with RenderSettings.stats
        self.stats = bool(getattr(settings, "stats", True))
        self.outputs = ("direct", "shadow") if self.stats else ("direct",)
        self.prog = shaders.program(ctx, "spot_deferred.vert", "spot_deferred.frag", defines={
            "SHADOW_PCF": int(settings.shadow_pcf),
            "SHADOW_NORMAL_OFFSET": float(SHADOW_NORMAL_OFFSET),
            "SPOT_STATS": int(self.stats),
            "SHADOW_GATHER": int(bool(getattr(settings, "shadow_gather", False))),
            "DIRECT_SCALE": direct_scale(settings),
        })
        self.scale = direct_scale(settings)
        # One-pass lighting: the resolve shades the first LIGHT_SLOTS lights itself; this
        # pass draws only the ones beyond (engine/gl/light_batch.py).
        self.first = LIGHT_SLOTS if getattr(settings, "lighting", "deferred") == "one_pass" else 0
        self.vbo = ctx.buffer(cone_volume().tobytes())
        self.vao = ctx.vertex_array(self.prog, [(self.vbo, "3f", "in_position")])

    def resize(self, w, h):
        """(Re)create ``direct`` (RGBA16F) and, with stats, ``shadow`` (RG16F) at (w, h),
        or on the effects' grid (linear filtering: the resolve upsamples it) with
        ``direct_scale`` 2."""
        size = (w, h) if self.scale == 1 else effects_size(w, h, self.scale)
        self.targets.ensure("direct", size, 4, "f2", filter_linear=self.scale > 1)
        if self.stats:
            self.targets.ensure("shadow", size, 2, "f2")

    def execute(self, frame, view):
        """Clear ``direct`` (and ``shadow``), then add the light of every ``view.lights``
        (with one-pass lighting: of those beyond the resolve's batch, if any)."""
        lights = view.lights[self.first:]
        if self.first and not lights:
            return      # the resolve lights every one of them and reads no ``direct``
        # Clear through a colour-only framebuffer: the zbuffer belongs to the G-buffer.
        self.targets.framebuffer(self.outputs).clear(0.0, 0.0, 0.0, 0.0)
        # On the effects' grid there is no z-buffer of its size: every fragment of the
        # volume is shaded, the shader discards what the lit volume misses.
        half = self.scale > 1
        fbo = self.targets.framebuffer(self.outputs, None if half else "zbuffer")
        fbo.use()
        if not lights:
            return
        ctx = self.ctx
        w, h = view.size
        ctx.enable(moderngl.BLEND | moderngl.CULL_FACE | (0 if half else moderngl.DEPTH_TEST))
        ctx.depth_func = ">="
        ctx.cull_face = "front"
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        fbo.depth_mask = False
        try:
            set_uniforms(self.prog, u_inv_proj=view.inv_proj, u_inv_view=view.inv_view,
                         u_size=(float(w), float(h)), u_far=float(view.far))
            view_proj = view.proj.astype(float) @ view.view.astype(float)   # (P V) M, as before
            for lv in lights:
                light = lv.light
                model = light_model_matrix(light, light_basis(light.direction))
                bind_textures(self.prog, self.targets, u_depth="depth", u_normal="normal",
                              u_shadow_map=lv.shadow_map)
                fov = 2.0 * np.arctan(1.0 / lv.proj[1, 1])
                set_uniforms(
                    self.prog,
                    u_model_view_proj=view_proj @ model,
                    u_light_view_proj=lv.view_proj,
                    u_light_pos=lv.position_view, u_light_axis=lv.axis_view,
                    u_cos_outer=float(np.cos(light.outer_angle)),
                    u_cos_inner=float(np.cos(light.inner_angle)),
                    u_range=float(light.range), u_intensity=float(light.intensity),
                    u_color=np.asarray(light.color, float),
                    u_texel_angle=float(2.0 * np.tan(fov / 2.0) / (lv.shadow_size or self.settings.shadow_size)),
                )
                self.vao.render(moderngl.TRIANGLES)
        finally:
            fbo.depth_mask = True
            ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
            ctx.cull_face = "back"

    def release(self):
        """Free the shader program, the cone's vertex buffer and vertex array."""
        self.vao.release(), self.vbo.release(), self.prog.release()

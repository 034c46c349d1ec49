"""Depth-aware cross filter of the volumetric buffer (``shaders/cross_filter.frag``).

The seed blurred its noisy volumetric buffer with a cross-shaped kernel, which also
makes strong lights bleed out into a cross. Here the cross is Gaussian along its arms,
normalised and depth-aware (taps at another depth are ignored), and upsamples a
half-resolution march in the same pass. ``RenderSettings.vl_filter`` is its strength:
the Gaussian width in source texels is ``SIGMA_PER_STRENGTH * vl_filter``; 0 keeps only
the depth-aware upsampling.

Used by :class:`umbra.engine.gl.passes.volumetric.VolumetricPass` (it is not a pass of its own:
the renderer composites ``volumetric`` only when the pass that writes it is enabled).
"""

from __future__ import annotations

import math

from umbra.engine.gl import shaders
from umbra.engine.gl.geometry import fullscreen_vao
from umbra.engine.gl.passes.base import bind_textures

SIGMA_PER_STRENGTH = 2.0   # source texels of Gaussian width per unit of vl_filter
RADIUS_SIGMAS = 2.5        # arm length in Gaussian widths
MAX_TAPS = 12              # taps per arm; longer arms space their taps out
DEPTH_SIGMA = 0.04         # relative depth difference that weights a tap by exp(-1)


def filter_defines(settings, scale: int, effects: bool = False) -> dict:
    """``#define`` constants of cross_filter.frag for ``settings`` and the source ``scale``
    (``effects``: the effects-texel variant of the reduced-resolution pipeline)."""
    strength = max(0.0, float(settings.vl_filter))
    sigma = SIGMA_PER_STRENGTH * strength
    reach = int(math.ceil(RADIUS_SIGMAS * sigma))
    if reach == 0 and scale > 1:
        reach, sigma = 1, 0.5    # upsampling still looks at the neighbours
    step = max(1, int(math.ceil(reach / MAX_TAPS)))
    return {
        "CF_EFFECTS": int(effects),
        "CF_SCALE": int(scale),
        "CF_RADIUS": reach // step,
        "CF_STEP": step,
        "CF_SIGMA": float(max(sigma, 1e-3)),
        "CF_DEPTH_SIGMA": float(DEPTH_SIGMA),
    }


class CrossFilter:
    """The filter's program; :meth:`apply` filters one target into another.

    Parameters
    ----------
    ctx : moderngl.Context
    targets : umbra.engine.gl.targets.TargetPool
    settings : RenderSettings
    """

    def __init__(self, ctx, targets, settings):
        self.ctx = ctx
        self.targets = targets
        self.settings = settings
        self._progs: dict[int, tuple] = {}

    def _program(self, scale: int, effects: bool = False):
        key = (scale, effects)
        if key not in self._progs:
            prog = shaders.program(self.ctx, "fullscreen.vert", "cross_filter.frag",
                                   defines=filter_defines(self.settings, scale, effects))
            self._progs[key] = (prog, fullscreen_vao(self.ctx, prog))
        return self._progs[key]

    def apply(self, view, src: str, dst: str, scale: int) -> None:
        """Filter target ``src`` (``scale`` times smaller than ``dst``) into ``dst``."""
        prog, vao = self._program(scale)
        fbo = self.targets.framebuffer((dst,))
        fbo.use()
        bind_textures(prog, self.targets, u_src=src, u_depth="depth")
        vao.render()

    def apply_effects(self, src: str, base: str, dst: tuple[str, str], scale: int) -> None:
        """Filter volumetric effects texels ``src`` (``scale`` times smaller than ``base``)
        into a copy of the effects values ``base`` (AO kept, light filled in):
        ``dst`` = (effects values, RGBA16F light alone)."""
        prog, vao = self._program(scale, effects=True)
        self.targets.framebuffer(dst).use()
        bind_textures(prog, self.targets, u_src=src, u_dst=base, u_dst_depth="effects_depth")
        vao.render()

    def release(self):
        """Free every compiled filter program and its vertex array."""
        for prog, vao in self._progs.values():
            vao.release(), prog.release()
        self._progs.clear()

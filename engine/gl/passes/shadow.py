"""Shadow maps: scene depth from each spotlight that can reach the view.

Lights the renderer culled get no map at all. Each visible light ``i`` renders into
target ``shadow_map{i}`` (depth24, square, ``settings.shadow_size``) through the light's
perspective camera from :class:`~engine.gl.passes.base.LightView`. A slope-scaled
polygon offset biases the stored depth where surfaces are steep to the light; the
maps then carry comparison sampling (``sampler2DShadow``) with linear filtering so each
lookup is already a 2x2 PCF (``shaders/common/shadow.glsl``).
"""

from __future__ import annotations

import moderngl

from engine.gl import shaders
from engine.gl.passes.base import Pass, set_uniforms
from engine.gl.targets import DEPTH

# glPolygonOffset(factor, units): factor scales with the depth slope, units are
# minimum resolvable depth steps. Chosen on the warehouse floor at grazing light.
POLYGON_OFFSET = (2.0, 4.0)


def shadow_map_name(index: int) -> str:
    """Target name of the shadow map of visible light ``index``.

    Parameters
    ----------
    index : int
        Index among the lights that reach the view (:class:`LightView.index`).

    Returns
    -------
    str
        ``"shadow_map{index}"``.
    """
    return f"shadow_map{index}"


class ShadowPass(Pass):
    """One depth map per visible spotlight: targets ``shadow_map0``, ``shadow_map1``, ...

    Each map is a square depth24 texture of ``settings.shadow_size`` texels, rendered
    through the light's perspective camera (:class:`LightView`) with polygon offset
    :data:`POLYGON_OFFSET`, and left set up for comparison sampling (``<=``, linear
    filtering: a 2x2 PCF per lookup). Lights the renderer culled get no map.

    Parameters
    ----------
    ctx : moderngl.Context
    targets : TargetPool
    settings : RenderSettings
    """

    name = "shadow"
    reads = ()
    writes = ("shadow_map0",)   # and shadow_map1, ... one per visible light

    def __init__(self, ctx, targets, settings):
        super().__init__(ctx, targets, settings)
        self.prog = shaders.program(ctx, "shadow.vert", "shadow.frag")

    def execute(self, frame, view):
        """Render the depth map of every light in ``view.lights``.

        The polygon offset and depth test are restored even if drawing fails."""
        size = (self.settings.shadow_size, self.settings.shadow_size)
        ctx = self.ctx
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "<"
        ctx.polygon_offset = POLYGON_OFFSET
        try:
            for lv in view.lights:
                tex = self.targets.ensure(lv.shadow_map, size, 1, DEPTH)
                fbo = self.targets.framebuffer((), lv.shadow_map)
                fbo.use()
                fbo.clear(depth=1.0)
                set_uniforms(self.prog, u_light_view_proj=lv.view_proj)
                view.scene.draw(self.prog)
                tex.compare_func = "<="      # sampler2DShadow: 1 where lit
                tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
        finally:
            ctx.polygon_offset = (0.0, 0.0)
            ctx.disable(moderngl.DEPTH_TEST)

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
without the hemisphere ambient, the full-resolution normal is not fetched);
``RenderSettings.upsample_nearest_depth`` then keeps the bilinear weights of the texels
within 5 % of the pixel's depth (the nearest-depth texel where none is) instead of
Gaussian ones.
With ``RenderSettings.fxaa`` the resolve writes ``ldr`` and the FXAA pass ``final``.
"""

from __future__ import annotations


import moderngl

from umbra.engine.gl import shaders
from umbra.engine.gl.geometry import fullscreen_vao
from umbra.engine.gl.light_batch import BLOCK_BYTES, LIGHT_SLOTS, light_rows, pack_block, tile_groups
from umbra.engine.gl.passes.base import Pass, bind_textures, set_uniforms
from umbra.engine.gl.passes.gbuffer import AMBIENT_AXIS, albedo_in_depth
from umbra.engine.gl.passes.spotlights import SHADOW_NORMAL_OFFSET, direct_scale

import numpy as np

EXPOSURE = 1.0
#: ``RenderSettings.fast_srgb``: the sRGB curve above 0.0031308 as A c^(1/2) + B c^(1/4) +
#: C c^(1/8) + D c^(1/16) + E c + F (``linear_to_srgb_fast`` in shaders/common/tonemap.glsl).
#: Fitted by least squares on [0.0031308, 1], reweighted towards the largest errors: at
#: most 0.0007 of an 8-bit level from the exact curve (``tests/test_fast_srgb.py``).
SRGB_FIT = (0.5323271216128967, 1.2921210324433754, -1.7905707871988734, 1.3163084349079233,
            -0.00810468273674414, -0.34208385655289697)


def srgb_fast(c: np.ndarray) -> np.ndarray:
    """The numpy form of the shader's ``linear_to_srgb_fast`` (:data:`SRGB_FIT`).

    Parameters
    ----------
    c : ndarray
        Linear values; clamped to [0, 1].

    Returns
    -------
    ndarray
        sRGB-encoded values, float64.
    """
    c = np.clip(np.asarray(c, float), 0.0, 1.0)
    roots = [np.sqrt(c)]
    for _ in range(3):
        roots.append(np.sqrt(roots[-1]))
    a, b, k, d, e, f = SRGB_FIT
    hi = a * roots[0] + b * roots[1] + k * roots[2] + d * roots[3] + e * c + f
    return np.where(c < 0.0031308, 12.92 * c, hi)


def resolve_defines(settings) -> dict:
    """The #defines of resolve.frag: ``LIGHTS_INLINE`` (with ``LIGHT_SLOTS``, ``SHADOW_PCF``,
    ``SHADOW_NORMAL_OFFSET``), ``UP_NORMALS``, ``UP_NEAREST_DEPTH``, ``RESOLVE_EFFECTS``,
    ``AMBIENT_HEMI_ON``, ``AMBIENT_HEMI``, ``AMBIENT_AXIS`` (a GLSL vec3 literal), ``SRGB_FAST`` (with
    ``SRGB_FIT_A`` .. ``F``, :data:`SRGB_FIT`), ``DIRECT_HALF``, ``ALBEDO_IN_DEPTH`` for ``settings``."""
    hemi = float(getattr(settings, "ambient_hemi", 0.0))
    if not 0.0 <= hemi <= 1.0:
        raise ValueError(f"ambient_hemi must be in [0, 1], got {hemi!r}")
    inline = getattr(settings, "lighting", "deferred") == "one_pass"
    return {
        "HEMI_IN_ALBEDO": int(hemi > 0.0 and bool(getattr(settings, "hemi_in_albedo", False))),
        "LIGHTS_INLINE": int(inline),
        "LIGHT_SLOTS": LIGHT_SLOTS,
        "SHADOW_PCF": int(settings.shadow_pcf),
        "SHADOW_NORMAL_OFFSET": float(SHADOW_NORMAL_OFFSET),
        "UP_NORMALS": int(bool(getattr(settings, "upsample_normals", True))),
        "UP_NEAREST_DEPTH": int(bool(getattr(settings, "upsample_nearest_depth", False))),
        "RESOLVE_EFFECTS": int(getattr(settings, "effects_scale", 1) > 1),
        "AMBIENT_HEMI_ON": int(hemi > 0.0),
        "AMBIENT_HEMI": hemi,
        "AMBIENT_AXIS": "vec3(%r, %r, %r)" % tuple(float(x) for x in AMBIENT_AXIS),
        "SRGB_FAST": int(bool(getattr(settings, "fast_srgb", False))),
        "DIRECT_HALF": int(direct_scale(settings) > 1),
        "ALBEDO_IN_DEPTH": int(albedo_in_depth(settings)),
        **{f"SRGB_FIT_{k}": float(v) for k, v in zip("ABCDEF", SRGB_FIT)},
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
        self.inline = bool(self.defines["LIGHTS_INLINE"])
        # One-pass lighting reads ``direct`` only when the spotlight pass drew the lights
        # beyond the batch (a second program, made when first needed).
        self._progs = {}
        self.ubo = self.tiles = None
        if self.inline:
            align = max(16, int(ctx.info.get("GL_UNIFORM_BUFFER_OFFSET_ALIGNMENT", 256)))
            self.stride = -(-BLOCK_BYTES // align) * align    # each group's block, aligned
            self.ubo = ctx.buffer(reserve=8 * self.stride)
            self.tiles = ctx.buffer(reserve=6 * 8 * 4 * 64)
            self.last_groups = 0
        else:
            self.prog, self.vao = self._program(read_direct=True)
        self.use_volumetric = True   # the renderer turns this off when that pass is off
        self.output = "ldr" if getattr(settings, "fxaa", False) else "final"

    def _program(self, read_direct: bool, count: int | None = None):
        """The full-screen program, or (one-pass lighting) the tiles' program for ``count``
        lights; made when first needed."""
        key = (read_direct, count)
        got = self._progs.get(key)
        if got is None:
            defines = {**self.defines, "READ_DIRECT": int(read_direct)}
            if count is None:
                prog = shaders.program(self.ctx, "fullscreen.vert", "resolve.frag", defines=defines)
                vao = fullscreen_vao(self.ctx, prog)
            else:
                prog = shaders.program(self.ctx, "tiles.vert", "resolve.frag",
                                       defines={**defines, "LIGHT_COUNT": count})
                vao = self.ctx.vertex_array(prog, [(self.tiles, "2f", "in_px")])
            got = self._progs[key] = (prog, vao)
        return got

    def resize(self, w, h):
        """(Re)create ``final`` (RGBA8, linear filtering) at (w, h) (``ldr`` with FXAA)."""
        self.targets.ensure(self.output, (w, h), 4, "f1", filter_linear=True)

    def execute(self, frame, view):
        """Draw ``final`` for one frame; ``frame.ambient`` scales the AO term."""
        fbo = self.targets.framebuffer((self.output,))
        fbo.use()
        read_direct = not self.inline or len(view.lights) > LIGHT_SLOTS
        samplers = dict(u_albedo="albedo", u_direct="direct") if read_direct else dict(u_albedo="albedo")
        if self.effects:
            has_vl = self.use_volumetric and self.targets.resolve("effects") == "effects_vl_tmp"
            samplers.update(u_effects="effects", u_effects_depth="effects_depth", u_depth="depth")
            hemi_normal = self.defines["AMBIENT_HEMI_ON"] and not self.defines["HEMI_IN_ALBEDO"]
            if self.defines["UP_NORMALS"] or hemi_normal or self.inline:
                samplers["u_normal"] = "normal"
        else:
            has_vl = self.use_volumetric and self.targets.has("volumetric")
            samplers["u_ao"] = "ao"
            if (self.defines["AMBIENT_HEMI_ON"] and not self.defines["HEMI_IN_ALBEDO"]) or self.inline:
                samplers["u_normal"] = "normal"
            if self.inline:
                samplers["u_depth"] = "depth"
            if has_vl:
                samplers["u_volumetric"] = "volumetric"
        values = dict(u_has_volumetric=int(has_vl), u_ambient=float(frame.ambient),
                      u_exposure=EXPOSURE, u_inv_view=view.inv_view, u_far=float(view.far),
                      **(view.ray_uniforms() if self.effects or self.inline else {}))
        if self.inline:
            self._draw_tiles(view, samplers, values, read_direct)
            return
        bind_textures(self.prog, self.targets, **samplers)
        if not has_vl and "u_volumetric" in self.prog:
            self.prog["u_volumetric"].value = 0  # never sampled; keep the unit valid
        set_uniforms(self.prog, **values)
        self.vao.render()

    def _draw_tiles(self, view, samplers: dict, values: dict, read_direct: bool) -> None:
        """One-pass lighting: one draw per group of tiles reached by the same lights."""
        lights = view.lights[:LIGHT_SLOTS]
        vec, mats = light_rows(view, lights, int(self.settings.shadow_size))
        groups = tile_groups(vec[3], view.size)
        self.last_groups = len(groups)
        blocks = b"".join(pack_block(vec, mats, which, self.stride) for which, _ in groups)
        if len(blocks) > self.ubo.size:
            self.ubo.orphan(2 * len(blocks))
        self.ubo.write(blocks)
        verts = np.concatenate([v for _, v in groups])
        if verts.nbytes > self.tiles.size:
            self.tiles.orphan(2 * verts.nbytes)    # the vertex arrays keep the buffer
        self.tiles.write(verts.tobytes())
        first = 0
        for k, (which, v) in enumerate(groups):
            prog, vao = self._program(read_direct, len(which))
            bind_textures(prog, self.targets, **samplers)
            if "u_volumetric" in prog and "u_volumetric" not in samplers:
                prog["u_volumetric"].value = 0   # never sampled; keep the unit valid
            unit = len(samplers)
            for j, i in enumerate(which):
                self.targets.get(lights[i].shadow_map).use(location=unit + j)
            if which:   # (moderngl takes a one-element array as a scalar)
                units = tuple(range(unit, unit + len(which)))
                prog["u_shadow"].value = units if len(units) > 1 else units[0]
            self.ubo.bind_to_uniform_block(0, offset=k * self.stride, size=BLOCK_BYTES)
            if "Lights" in prog:
                prog["Lights"].binding = 0
            set_uniforms(prog, u_size=tuple(float(x) for x in view.size), **values)
            vao.render(moderngl.TRIANGLES, vertices=len(v), first=first)
            first += len(v)

    def release(self):
        """Free the shader programs, their vertex arrays and the light and tile buffers."""
        for prog, vao in self._progs.values():
            vao.release(), prog.release()
        for buf in (self.ubo, self.tiles):
            if buf is not None:
                buf.release()

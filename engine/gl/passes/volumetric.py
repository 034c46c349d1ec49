"""Volumetric spotlights: single scattering in each visible light's lit volume.

Per visible light, the light's bounding cone (``umbra.engine.gl.geometry.cone_volume``) is drawn
with front faces culled and no depth test, so every pixel whose view ray can meet the
lit volume gets one fragment, also with the camera inside the cone (or, when the
camera is within a near-plane margin of the volume, one fullscreen triangle: the near
plane could otherwise clip the back faces). The fragment shader
(``shaders/volumetric.frag``) turns the view ray into the light's frame, intersects it
with the lit volume (``common/cone.glsl``), clips the segment to the G-buffer's linear
depth and marches only that segment, with the estimator chosen by
``RenderSettings.vl_method``. Results blend additively:

- ``volumetric_raw`` RGBA16F, half or full resolution (``vl_half_res``): linear HDR
  in-scattered radiance, rgb; alpha > 0 where a light moved or was last frame (the
  temporal accumulation's flag; 0 without it).
- ``volumetric_count`` R32F, same size, only with ``RenderSettings.stats``: samples
  taken per pixel, summed over lights (the benchmark and tests read it back; see
  :meth:`VolumetricPass.sample_stats`).
- ``volumetric`` RGBA16F, full resolution: ``volumetric_raw`` after the depth-aware
  cross filter (:mod:`umbra.engine.gl.passes.cross_filter`), added by the resolve pass.

The numpy reference of what a pixel should hold is :mod:`umbra.engine.volumetric_ref`.

Reduced-resolution pipeline (``RenderSettings.effects_scale`` 2): the march runs at
``1 / vl_scale`` resolution (``volumetric_count`` is then RG32F, y: the same flag as
``volumetric_raw``'s alpha); ``vl_accumulate.frag`` packs it with depth and normal into
effects texels (``vl_history{0,1}_tmp``), blending last frame's reprojected history with
``RenderSettings.temporal``; the cross filter then filters those texels and writes them
into the half-resolution effects values the AO blur left (``effects_vl_tmp``, alias
``effects``; ``volumetric`` is its light alone, half resolution, for the debug view).
With ``vl_scale`` 2 and ``vl_filter`` 0 the accumulation writes ``effects_vl_tmp``
itself and no filter runs (temporal accumulation is the denoiser); ``volumetric`` is
then an alias of it. With ``RenderSettings.vl_skip_unlit`` there, the march also writes
the depth of every fragment it keeps into ``vl_mask_tmp`` (march resolution, cleared to
1), the accumulation is drawn at depth 1 with the test ``>`` (only where a volume was
marched: llvmpipe tests depth before shading and skips blocks that fail) and a second
draw with ``<=`` writes the AO with no light and an empty history texel elsewhere.
"""

from __future__ import annotations

import math

import moderngl
import numpy as np

from umbra.engine.gl import shaders
from umbra.engine.gl.geometry import FULLSCREEN, cone_volume, fullscreen_vao
from umbra.engine.gl.passes.ao import EFFECTS_DTYPE, effects_size, unlit_from_ao
from umbra.engine.gl.passes.base import Pass, bind_textures, set_uniforms
from umbra.engine.gl.passes.cross_filter import CrossFilter
from umbra.engine.gl.targets import DEPTH

METHODS = {"naive": 0, "clipped": 1, "jittered": 2, "equiangular": 3}
"""``RenderSettings.vl_method`` -> the shader's ``VL_METHOD`` code."""

FALLOFFS = {"design": 0, "soft": 1, "inverse_square": 2}
"""``RenderSettings.vl_falloff`` -> ``VL_FALLOFF`` (names as in umbra.engine.volumetric_ref)."""

MIN_STEPS = 2          # adaptive budgets never go below this (one sample cannot stratify)
VOLUME_MARGIN = 1.02   # the drawn cone is this much larger than the lit volume's bound
NEAR_MARGIN = 4.0      # camera within this many near distances of the volume: fullscreen


def _setting(settings, name, default):
    return getattr(settings, name, default)


def shader_defines(settings) -> dict:
    """The ``#define`` constants of ``volumetric.frag`` for ``settings``."""
    method = _setting(settings, "vl_method", "equiangular")
    falloff = _setting(settings, "vl_falloff", "design")
    if method not in METHODS:
        raise ValueError(f"vl_method must be one of {sorted(METHODS)}, got {method!r}")
    if falloff not in FALLOFFS:
        raise ValueError(f"vl_falloff must be one of {sorted(FALLOFFS)}, got {falloff!r}")
    steps = max(1, int(settings.vl_steps))
    effects = int(_setting(settings, "effects_scale", 1)) > 1
    if effects and int(settings.vl_scale) not in (2, 4):
        raise ValueError(f"vl_scale must be 2 or 4, got {settings.vl_scale!r}")
    scale = int(settings.vl_scale) if effects else (2 if settings.vl_half_res else 1)
    extra = {"VL_TEMPORAL": 1} if effects and bool(_setting(settings, "temporal", False)) else {}
    return {**extra,
        "VL_METHOD": METHODS[method],
        "VL_STEPS": steps,
        "VL_MIN_STEPS": min(MIN_STEPS, steps),
        "VL_SCALE": scale,
        "VL_FALLOFF": FALLOFFS[falloff],
        "VL_SHADOWS": bool(_setting(settings, "vl_shadows", True)),
        "VL_PHASE_HG": float(settings.vl_phase_g) != 0.0,
        "VL_EXTINCTION": float(settings.vl_extinction) > 0.0,
    }


def _light_numbers(light) -> tuple:
    """A spotlight's position, direction and colour as plain floats (cheap to compare)."""
    return tuple(float(v) for part in (light.position, light.direction, light.color) for v in part)


def same_light(a, b) -> bool:
    """True when spotlights ``a`` and ``b`` light the same volume the same way.

    Position and direction within 1e-6, colour within 1e-9, angles, range and intensity
    within 1e-9; in plain floats, since it runs for every pair of this and last frame's
    lights (numpy's ``allclose`` made it ~5 ms a frame at 6 lights).
    """
    if (abs(a.outer_angle - b.outer_angle) >= 1e-9 or abs(a.inner_angle - b.inner_angle) >= 1e-9
            or abs(a.range - b.range) >= 1e-9 or abs(a.intensity - b.intensity) >= 1e-9):
        return False
    na, nb = _light_numbers(a), _light_numbers(b)
    return (all(abs(x - y) <= 1e-6 for x, y in zip(na[:6], nb[:6]))
            and all(abs(x - y) <= 1e-9 for x, y in zip(na[6:], nb[6:])))


def _light_rows(lights) -> np.ndarray:
    """(n, 13) float64: outer, inner angle, range, intensity, position, direction, colour."""
    rows = [[l.outer_angle, l.inner_angle, l.range, l.intensity, *l.position, *l.direction, *l.color]
            for l in lights]
    return np.asarray(rows, float).reshape(len(rows), 13)


def light_matches(a, b) -> np.ndarray:
    """:func:`same_light` of every pair: (len(a), len(b)) bool, in one numpy comparison.

    The march asks it of last and this frame's lights (which ones moved, which ones went
    away): two Python loops over the pairs cost ~0.5 ms a frame at 6 lights.
    """
    if not len(a) or not len(b):
        return np.zeros((len(a), len(b)), bool)
    d = np.abs(_light_rows(a)[:, None, :] - _light_rows(b)[None, :, :])
    tol = np.array([1e-9] * 4 + [1e-6] * 6 + [1e-9] * 3)
    # the angles, range and intensity must differ by less than 1e-9 (same_light rejects
    # at >= 1e-9), the rest by at most their tolerance
    return ~(d[..., :4] >= tol[:4]).any(axis=2) & (d[..., 4:] <= tol[4:]).all(axis=2)


def camera_near_volume(light, eye, margin: float) -> bool:
    """True if ``eye`` lies inside the light's bounding cone grown by ``margin`` metres.

    Then the back faces of the cone may be closer than the near plane somewhere; the
    pass draws a fullscreen triangle instead (the ray/cone test in the shader rejects
    the pixels that miss).
    """
    # in plain floats (numpy's small-array calls were most of the pass's Python per light):
    # z along the unit axis, r from the offset's length (the light frame is orthonormal)
    p, a = light.position.tolist(), light.direction.tolist()
    d0, d1, d2 = (float(e) - q for e, q in zip(eye, p))
    z = a[0] * d0 + a[1] * d1 + a[2] * d2
    r = math.sqrt(max(d0 * d0 + d1 * d1 + d2 * d2 - z * z, 0.0))
    rng = float(light.range) * VOLUME_MARGIN
    # distance to the cone surface measured perpendicular to it is >= (r - z tan) cos
    side = (r - max(z, 0.0) * math.tan(light.outer_angle)) * math.cos(light.outer_angle)
    return -margin <= z <= rng + margin and side <= margin


class VolumetricPass(Pass):
    """Volumetric in-scattering of every visible spotlight, then the cross filter."""

    name = "volumetric"
    reads = ("depth", "shadow_map0")
    writes = ("volumetric_raw", "volumetric_count", "volumetric")

    def __init__(self, ctx, targets, settings):
        super().__init__(ctx, targets, settings)
        self.enabled = bool(settings.vl)
        self.defines = shader_defines(settings)
        # the samples-per-pixel target only with RenderSettings.stats
        self.count = bool(getattr(settings, "stats", True))
        self.defines["VL_COUNT"] = int(self.count)
        self.prog = shaders.program(ctx, "volumetric.vert", "volumetric.frag",
                                    defines=self.defines)
        self.cone_vbo = ctx.buffer(cone_volume().tobytes())
        self.cone_vao = ctx.vertex_array(self.prog, [(self.cone_vbo, "3f", "in_position")])
        tri = np.column_stack([FULLSCREEN.reshape(3, 2), np.zeros(3)]).astype(np.float32)
        self.tri_vbo = ctx.buffer(tri.tobytes())
        self.tri_vao = ctx.vertex_array(self.prog, [(self.tri_vbo, "3f", "in_position")])
        self.filter = CrossFilter(ctx, targets, settings)
        self.fullscreen_draws = 0   # of the last frame (tests look at it)
        self.effects = int(settings.effects_scale) > 1
        self.temporal = self.effects and bool(settings.temporal)
        self.skip_unlit = False
        if self.effects:
            # march at the effects' resolution and no filter: the accumulation writes the
            # effects values itself (no filter pass)
            self.direct = self.scale == int(settings.effects_scale) and float(settings.vl_filter) == 0.0
            acc = {"VL_SCALE": self.scale, "VL_TEMPORAL": int(self.temporal), "VL_DIRECT": int(self.direct),
                   "VL_TEMPORAL_N": max(1, int(settings.temporal_frames))}
            # vl_skip_unlit: the march marks the texels it draws in a depth mask; the
            # accumulation is drawn at the far end, depth-tested early against it, and a
            # one-fetch draw covers the texels no volume reached (llvmpipe shades no
            # block that fails the test: the reprojection was most of this pass's time)
            self.skip_unlit = self.direct and bool(getattr(settings, "vl_skip_unlit", False))
            if self.skip_unlit:
                acc["FULLSCREEN_Z"] = 1.0
                self.unlit_prog = shaders.program(ctx, "fullscreen.vert", "vl_accumulate.frag",
                                                  defines={**acc, "VL_UNLIT": 1})
                self.unlit_vao = fullscreen_vao(ctx, self.unlit_prog)
            self.acc_prog = shaders.program(ctx, "fullscreen.vert", "vl_accumulate.frag", defines=acc)
            self.acc_vao = fullscreen_vao(ctx, self.acc_prog)
            # vl_unlit_from_ao: the accumulation that adds its light to the AO pass's
            # values (made when first needed)
            self._acc_defines = acc
            self._blend_acc = None

    @property
    def scale(self) -> int:
        """Downscale factor of the ray march (``VL_SCALE``).

        Returns
        -------
        int
            The march runs at ``ceil(w / scale) x ceil(h / scale)``.
        """
        return int(self.defines["VL_SCALE"])

    def resize(self, w, h):
        """(Re)create ``volumetric_raw`` (RGBA16F) and ``volumetric_count`` (R32F) at
        ``ceil(size / scale)`` and ``volumetric`` (RGBA16F) at (w, h)."""
        s = self.scale
        raw = (max(1, (w + s - 1) // s), max(1, (h + s - 1) // s))
        self.targets.ensure("volumetric_raw", raw, 4, "f2")
        if self.effects:
            half = effects_size(w, h, int(self.settings.effects_scale))
            if self.count:
                self.targets.ensure("volumetric_count", raw, 2, "f4")
            for k in range(2 if self.temporal else 1):
                self.targets.ensure(f"vl_history{k}_tmp", raw, *EFFECTS_DTYPE)
            self.targets.ensure("effects_vl_tmp", half, 4, "f2", filter_linear=True)
            if self.skip_unlit:
                self.targets.ensure("vl_mask_tmp", raw, 1, DEPTH)
            if self.direct:   # debug view: the effects values, light in green-blue-alpha
                self.targets.alias("volumetric", "effects_vl_tmp")
            else:
                self.targets.ensure("volumetric", half, 4, "f2")
            return
        if self.count:
            self.targets.ensure("volumetric_count", raw, 1, "f4")
        self.targets.ensure("volumetric", (w, h), 4, "f2")

    def execute(self, frame, view):
        """March the lights at reduced resolution, then filter up into ``volumetric``."""
        self.march(frame, view)
        if self.effects:
            self._accumulate_and_filter(view)
            return
        self.filter.apply(view, "volumetric_raw", "volumetric", self.scale)

    def _accumulate_and_filter(self, view):
        k = view.frame_index % 2 if self.temporal else 0
        cur, prev = f"vl_history{k}_tmp", f"vl_history{1 - k}_tmp"
        w, h = view.size
        outs = (cur, "effects_vl_tmp") if self.direct else (cur,)
        fbo = self.targets.framebuffer(outs, "vl_mask_tmp" if self.skip_unlit else None)
        fbo.depth_mask = not self.skip_unlit   # the draws test the mask, never write it
        fbo.use()
        from_ao = self.skip_unlit and unlit_from_ao(self.settings, view.upscale)
        prog, vao = self._blend_program() if from_ao else (self.acc_prog, self.acc_vao)
        samplers = dict(u_raw="volumetric_raw", u_depth="depth", u_normal="normal")
        if self.direct and not from_ao:
            samplers["u_ao_values"] = "effects_ao_tmp"
        if self.temporal:
            samplers["u_history"] = prev
        bind_textures(prog, self.targets, **samplers)
        set_uniforms(prog, u_inv_proj=view.inv_proj, u_size=(float(w), float(h)),
                     u_far=float(view.far), u_has_history=int(view.history), **view.ray_uniforms(),
                     **(view.temporal_uniforms() if self.temporal else {}))
        if from_ao:
            self._blended_draw(vao)
        elif self.skip_unlit:
            self._masked_draws()
        else:
            self.acc_vao.render()
        if not self.direct:
            src_scale = self.scale // int(self.settings.effects_scale)
            self.filter.apply_effects(cur, "effects_ao_tmp", ("effects_vl_tmp", "volumetric"), src_scale)
        self.targets.alias("effects", "effects_vl_tmp")

    def _blend_program(self):
        """The accumulation that adds (0, light) to the AO pass's effects values."""
        if self._blend_acc is None:
            prog = shaders.program(self.ctx, "fullscreen.vert", "vl_accumulate.frag",
                                   defines={**self._acc_defines, "VL_AO_BLEND": 1})
            self._blend_acc = (prog, fullscreen_vao(self.ctx, prog))
        return self._blend_acc

    def _blended_draw(self, vao) -> None:
        """vl_unlit_from_ao: the accumulation where the march's mask is set, added to the
        values the AO pass wrote (the history texel replaced: blending skips integer
        targets); elsewhere the AO pass's values and empty history stay."""
        ctx = self.ctx
        ctx.enable(moderngl.DEPTH_TEST | moderngl.BLEND)
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        try:
            ctx.depth_func = ">"
            vao.render()
        finally:
            ctx.depth_func = "<"
            ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND)

    def _masked_draws(self) -> None:
        """vl_skip_unlit: the accumulation where the march's mask is set (its depth < 1,
        the draw's 1), the AO copy where it is not; neither writes the mask."""
        ctx = self.ctx
        ctx.enable(moderngl.DEPTH_TEST)
        try:
            ctx.depth_func = ">"
            self.acc_vao.render()
            bind_textures(self.unlit_prog, self.targets, u_ao_values="effects_ao_tmp")
            ctx.depth_func = "<="
            self.unlit_vao.render()
        finally:
            ctx.depth_func = "<"
            ctx.disable(moderngl.DEPTH_TEST)

    def march(self, frame, view) -> None:
        """Fill ``volumetric_raw`` (and ``volumetric_count``; no filter); with
        ``vl_skip_unlit`` also mark the texels drawn in ``vl_mask_tmp``."""
        fbo = self.targets.framebuffer(("volumetric_raw", "volumetric_count") if self.count
                                       else ("volumetric_raw",),
                                       "vl_mask_tmp" if self.effects and self.skip_unlit else None)
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        self.fullscreen_draws = 0
        flag_only = ()
        # last frame's lights against this frame's (light_matches: same_light of each pair)
        matches = (light_matches(view.prev_lights, [lv.light for lv in view.lights])
                   if self.temporal and view.history else None)
        if matches is not None:
            flag_only = tuple(p for p, m in zip(view.prev_lights, matches.any(axis=1)) if not m)
        if not view.lights and not flag_only:
            return
        st = self.settings
        ctx = self.ctx
        mask = self.effects and self.skip_unlit
        if mask:   # every fragment drawn writes its depth (< 1): the mask
            ctx.enable(moderngl.DEPTH_TEST)
            ctx.depth_func = "1"
        else:
            ctx.disable(moderngl.DEPTH_TEST)
        ctx.enable(moderngl.BLEND | moderngl.CULL_FACE)
        ctx.cull_face = "front"   # back faces: one fragment per pixel, camera inside too
        ctx.blend_func = moderngl.ONE, moderngl.ONE
        w, h = view.size
        set_uniforms(self.prog, u_inv_proj=view.inv_proj, u_inv_view=view.inv_view,
                     u_view_proj=view.view_proj, u_depth_size=(float(w), float(h)),
                     u_eye=np.asarray(view.eye, float), u_density=float(st.vl_density),
                     u_extinction=float(st.vl_extinction), u_phase_g=float(st.vl_phase_g),
                     u_time=float(view.time), u_seed_shift=tuple(float(x) for x in view.seed_shift))
        stayed = matches.any(axis=0) if matches is not None else np.zeros(len(view.lights), bool)
        draws = [(lv.light, lv.shadow_map, lv.view_proj, False, bool(k))
                 for lv, k in zip(view.lights, stayed)]
        draws += [(light, None, np.eye(4, dtype=np.float32), True, False) for light in flag_only]
        if flag_only:   # never sampled (flags only), but the unit must hold a depth texture
            dummy = self.targets.ensure("vl_dummy_shadow_tmp", (1, 1), 1, "depth24")
            dummy.compare_func = "<="
        # the depth on unit 0 for every light, each light's shadow map on unit 1 (bound
        # once each: a light's own uniforms are the only other change between draws)
        bind_textures(self.prog, self.targets, u_depth="depth",
                      u_shadow_map=draws[0][1] or "vl_dummy_shadow_tmp")
        eye = tuple(float(v) for v in view.eye)
        margin = NEAR_MARGIN * view.near
        try:
            for light, shadow_map, light_vp, only, same in draws:
                self.targets.get(shadow_map or "vl_dummy_shadow_tmp").use(location=1)
                # a light that matches one of last frame's stayed (flag-only lights: moved)
                moved = self.temporal and not (view.history and same)
                rng = float(light.range) * VOLUME_MARGIN
                rad = rng * float(np.tan(light.outer_angle))
                near = camera_near_volume(light, eye, margin)
                set_uniforms(
                    self.prog,
                    u_flag_only=int(only), u_moved=float(moved or only),
                    u_light_view_proj=light_vp,
                    u_light_pos=tuple(light.position.tolist()),
                    u_light_axis=tuple(light.direction.tolist()),
                    u_volume_scale=(rad, rad, rng), u_fullscreen=int(near),
                    u_cos_outer=light.cos_outer, u_cos_inner=light.cos_inner,
                    u_sin_outer=float(np.sin(light.outer_angle)),
                    u_range=float(light.range), u_intensity=float(light.intensity),
                    u_color=tuple(light.color.tolist()),
                )
                if near:
                    self.fullscreen_draws += 1
                    ctx.disable(moderngl.CULL_FACE)
                    self.tri_vao.render(moderngl.TRIANGLES)
                    ctx.enable(moderngl.CULL_FACE)
                else:
                    self.cone_vao.render(moderngl.TRIANGLES)
        finally:
            ctx.disable(moderngl.BLEND | moderngl.CULL_FACE)
            ctx.cull_face = "back"
            if mask:
                ctx.disable(moderngl.DEPTH_TEST)
                ctx.depth_func = "<"

    def sample_stats(self, mask: np.ndarray | None = None) -> dict:
        """Samples per pixel of the last frame over the pixels that took any.

        Parameters
        ----------
        mask : (H, W) bool, optional
            Restrict to these pixels of ``volumetric_count``.

        Returns
        -------
        dict
            ``mean``, ``max`` (samples per pixel, summed over lights) and ``pixels``.

        Raises
        ------
        RuntimeError
            The pass was made without ``RenderSettings.stats`` (no ``volumetric_count``).
        """
        if not self.count:
            raise RuntimeError("sample_stats needs RenderSettings.stats (no volumetric_count)")
        count = self.targets.read("volumetric_count")[..., 0]
        sel = count > 0 if mask is None else (mask & (count > 0))
        if not np.any(sel):
            return {"mean": 0.0, "max": 0.0, "pixels": 0}
        return {"mean": float(count[sel].mean()), "max": float(count[sel].max()),
                "pixels": int(sel.sum())}

    def release(self):
        """Free the filter, shader program, vertex buffers and vertex arrays."""
        self.filter.release()
        for obj in (self.cone_vao, self.tri_vao, self.cone_vbo, self.tri_vbo, self.prog):
            obj.release()
        if self.effects:
            self.acc_vao.release(), self.acc_prog.release()
        if self.skip_unlit:
            self.unlit_vao.release(), self.unlit_prog.release()
        if self.effects and self._blend_acc is not None:
            self._blend_acc[1].release(), self._blend_acc[0].release()

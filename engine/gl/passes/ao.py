"""Alchemy ambient obscurance (raw, noisy): target ``ao_raw`` (R16F, 1 = unoccluded).

The estimator and its constants are in ``shaders/ao_alchemy.frag``; here they are
injected as ``#define`` from :class:`~umbra.engine.gl.settings.RenderSettings`:

- ``ao_samples`` s (seed: 12), ``ao_sigma`` (1.0), ``ao_beta`` (0.005),
  ``ao_epsilon`` (0.01): as in the seed report.
- ``ao_radius`` r: world-space radius of the sampled ball (metres). Larger r darkens
  wider creases but needs more samples for the same noise.
- ``ao_contrast`` k: exponent on the result; k > 1 deepens mid-tones of the
  obscurance without changing what is fully open (1) or fully closed (0).
- ``ao_pattern``: where the s samples go (``AO_PATTERN``). ``"seed"``: the seed's
  literal version, each sample independent and uniform over the disc (radius
  r_px sqrt(x.x), angle 2 pi x.y). ``"stratified"``: sample i uniform inside the i-th of
  s equal-area annuli (radius r_px sqrt((i + x.x) / s)) on a golden-angle spiral
  rotated per pixel by the first value's x.y. Both take every random number from the
  seed's chained ``seed_random2`` sequence started at the pixel position (noise
  stationary on screen) and have the same expectation; the stratified pattern has
  about half the noise at equal s (``bench/ao.py``, ``docs/benchmarks.md``).

With AO off the target is cleared to 1 and nothing is sampled.

Reduced-resolution pipeline (``RenderSettings.effects_scale`` 2): the estimator runs once
per 2x2 block (for the block's top-left full-resolution pixel, its disc still measured in
full-resolution pixels) and writes the block's effects texel (``common/pack.glsl``:
depth, AO, normal) for the half-resolution blur, and its depth into ``effects_depth``
(R32F, half resolution, which the upsample gathers); with ``ao_blur`` off it writes the
half-resolution effects values ``effects_ao_tmp`` (ao, 0, 0, 0) itself. There is no
``ao_raw`` in that pipeline. With ``RenderSettings.temporal`` the effects texels are the history:
two targets ``ao_history{0,1}_tmp`` alternate, last frame's is reprojected and blended
(``common/temporal.glsl``), and the seed's input is shifted by ``ViewInfo.seed_shift``
each frame so the blend averages different sample patterns. ``ao_pack`` is an alias of
this frame's effects texels.

While the view is drawn at least :data:`UPSCALE_BLUR_FROM` times smaller than its
output (``ViewInfo.upscale``, the adaptive resolution's settled scales), the reduced
pipeline blurs its AO (``RenderSettings.ao_upscale_blur``, :func:`blur_radius`) even
without ``ao_blur``: the AO pass then leaves ``effects_ao_tmp`` to the blur.
"""

from __future__ import annotations

from umbra.engine.gl import shaders
from umbra.engine.gl.geometry import fullscreen_vao
from umbra.engine.gl.passes.base import Pass, bind_textures, set_uniforms

EFFECTS_DTYPE = (4, "u4")   # the effects texel: RGBA32UI (common/pack.glsl)


def effects_size(w: int, h: int, scale: int) -> tuple[int, int]:
    """Size of a target with one texel per ``scale`` x ``scale`` block of a (w, h) frame."""
    return max(1, (w + scale - 1) // scale), max(1, (h + scale - 1) // scale)


#: Upscale factor (output / view side) from which the reduced pipeline blurs its AO
#: without ``ao_blur``: below it a half-resolution AO texel covers about two window
#: pixels, as at window size, where the temporal accumulation alone is the denoiser.
UPSCALE_BLUR_FROM = 1.1


def blur_radius(settings, upscale: float = 1.0) -> int:
    """Radius (texels) of this frame's AO blur, 0 for none.

    Parameters
    ----------
    settings : RenderSettings
    upscale : float
        Output side over the view's side (``ViewInfo.upscale``).

    Returns
    -------
    int
        ``ao_blur_radius`` with ``ao_blur``; else, in the reduced pipeline,
        ``ao_upscale_blur`` once ``upscale`` >= :data:`UPSCALE_BLUR_FROM`; else 0.
    """
    if settings.ao_blur:
        return max(1, int(settings.ao_blur_radius))
    if int(settings.effects_scale) > 1 and upscale >= UPSCALE_BLUR_FROM:
        return max(0, int(getattr(settings, "ao_upscale_blur", 0)))
    return 0


def unlit_from_ao(settings, upscale: float = 1.0) -> bool:
    """True when this frame's AO pass writes the volumetric accumulation's effects values
    and empty volumetric history texels itself (``RenderSettings.vl_unlit_from_ao``).

    Needs the volumetric pass's masked accumulation (``vl_skip_unlit``: the march at the
    effects' resolution, no cross filter) and no AO blur this frame (:func:`blur_radius`:
    the AO pass then writes the AO values). The accumulation adds its light where a
    volume was marched and no draw covers the rest
    (:mod:`umbra.engine.gl.passes.volumetric`).
    """
    return (bool(getattr(settings, "vl_unlit_from_ao", False)) and bool(settings.vl)
            and bool(getattr(settings, "vl_skip_unlit", False)) and int(settings.effects_scale) == 2
            and int(settings.vl_scale) == 2 and float(settings.vl_filter) == 0.0
            and blur_radius(settings, upscale) == 0)


#: ``RenderSettings.ao_pattern`` -> ``AO_PATTERN`` of ao_alchemy.frag.
AO_PATTERNS = {"seed": 0, "stratified": 1}


def ao_defines(settings) -> dict:
    """The #defines of ao_alchemy.frag for ``settings``.

    Parameters
    ----------
    settings : RenderSettings
        Supplies ``ao_samples``, ``ao_sigma``, ``ao_beta``, ``ao_epsilon``,
        ``ao_contrast``, ``ao_radius`` and ``ao_pattern``.

    Returns
    -------
    dict
        ``AO_SAMPLES`` (int) and ``AO_SIGMA``, ``AO_BETA``, ``AO_EPSILON``,
        ``AO_CONTRAST``, ``AO_RADIUS`` (float, the radius in metres) and ``AO_PATTERN``
        (int, :data:`AO_PATTERNS`), ``AO_STRAIGHT`` (``ao_straight``), ``AO_SPIRAL_STEP``
        (``ao_spiral_step``).

    Raises
    ------
    ValueError
        ``ao_pattern`` is not a key of :data:`AO_PATTERNS`.
    """
    if settings.ao_pattern not in AO_PATTERNS:
        raise ValueError(f"ao_pattern must be one of {sorted(AO_PATTERNS)}, "
                         f"not {settings.ao_pattern!r}")
    return {
        "AO_SAMPLES": int(settings.ao_samples),
        "AO_SIGMA": float(settings.ao_sigma),
        "AO_BETA": float(settings.ao_beta),
        "AO_EPSILON": float(settings.ao_epsilon),
        "AO_CONTRAST": float(settings.ao_contrast),
        "AO_RADIUS": float(settings.ao_radius),
        "AO_PATTERN": AO_PATTERNS[settings.ao_pattern],
        "AO_STRAIGHT": int(bool(getattr(settings, "ao_straight", False))),
        "AO_SPIRAL_STEP": int(bool(getattr(settings, "ao_spiral_step", False))),
    }


class AOPass(Pass):
    """Raw Alchemy ambient obscurance: ``depth`` and ``normal`` -> ``ao_raw``.

    Target ``ao_raw`` is R16F at frame size, 1 = unoccluded. With ``settings.ao`` off it
    is cleared to 1 and nothing is sampled.

    Parameters
    ----------
    ctx : moderngl.Context
    targets : TargetPool
    settings : RenderSettings
        The AO constants are compiled into the shader as ``#define`` (:func:`ao_defines`),
        so changing them needs a new pass.
    """
    name = "ao"
    reads = ("depth", "normal")
    writes = ("ao_raw",)

    def __init__(self, ctx, targets, settings):
        super().__init__(ctx, targets, settings)
        self.scale = int(settings.effects_scale)
        if self.scale not in (1, 2):
            raise ValueError(f"effects_scale must be 1 or 2, not {settings.effects_scale!r}")
        self.temporal = bool(settings.temporal) and self.scale > 1
        self.defines = ao_defines(settings)
        if self.scale > 1:
            self.defines.update(AO_SCALE=self.scale, AO_TEMPORAL=int(self.temporal),
                                AO_TEMPORAL_N=max(1, int(settings.temporal_frames)))
            if not settings.ao:
                self.defines["AO_SAMPLES"] = 0    # still write depth and normal for the upsample
        # reduced pipeline: one program writing the effects values (no blur this frame),
        # one leaving them to the blur; each made when first needed
        # (and, with ``ao_fresh_frames`` > 1, the same two for a frame without history)
        self.fresh = max(1, int(getattr(settings, "ao_fresh_frames", 1))) if self.temporal else 1
        # (and, with ``temporal_same_view``, for a frame whose camera did not move)
        self.same_view = self.temporal and bool(getattr(settings, "temporal_same_view", False))
        self.moving_n = max(0, int(getattr(settings, "temporal_frames_moving", 0)))
        self._progs: dict = {}
        self.prog, self.vao = self._program(not settings.ao_blur)

    def _program(self, write_values: bool, fresh: bool = False, same_camera: bool = False,
                 clear_vl: bool = False):
        fresh = bool(fresh) and self.fresh > 1
        same_view = bool(same_camera) and self.same_view
        # the camera moved: a shorter history (temporal_frames_moving) blurs less under
        # the reprojection's resampling
        short = self.moving_n if self.temporal and not same_camera else 0
        key = (bool(write_values), fresh, same_view, short, bool(clear_vl)) if self.scale > 1 else None
        if key not in self._progs:
            defines = dict(self.defines)
            if self.scale > 1:
                defines["AO_WRITE_VALUES"] = int(write_values)
                defines["AO_SAME_VIEW"] = int(same_view)
                defines["AO_CLEAR_VL"] = int(bool(clear_vl))
            if short:
                defines["AO_TEMPORAL_N"] = short
            if fresh:
                # a reset history: ao_fresh_frames frames' worth of samples, counted as
                # that many frames (the history length the texel starts from)
                defines.update(AO_SAMPLES=defines["AO_SAMPLES"] * self.fresh, AO_FIRST_K=self.fresh)
            prog = shaders.program(self.ctx, "fullscreen.vert", "ao_alchemy.frag", defines=defines)
            self._progs[key] = (prog, fullscreen_vao(self.ctx, prog))
        return self._progs[key]

    def resize(self, w, h):
        """(Re)create ``ao_raw`` (R16F) at (w, h), or at half size with the effects texels."""
        if self.scale == 1:
            self.targets.ensure("ao_raw", (w, h), 1, "f2")
            return
        size = effects_size(w, h, self.scale)
        self.targets.ensure("effects_depth", size, 1, "f4")
        for k in range(2 if self.temporal else 1):
            self.targets.ensure(f"ao_history{k}_tmp", size, *EFFECTS_DTYPE)
        self.targets.alias("ao_pack", "ao_history0_tmp")

    def execute(self, frame, view):
        """Render ``ao_raw`` for one frame (or clear it to 1 when AO is off)."""
        if self.scale > 1:
            self._execute_effects(frame, view)
            return
        fbo = self.targets.framebuffer(("ao_raw",))
        fbo.use()
        if not self.settings.ao:
            fbo.clear(1.0, 1.0, 1.0, 1.0)
            return
        w, h = view.size
        bind_textures(self.prog, self.targets, u_depth="depth", u_normal="normal")
        set_uniforms(self.prog, u_inv_proj=view.inv_proj, u_size=(float(w), float(h)),
                     u_proj_scale=float(view.proj[1, 1]) * h / 2.0, u_far=float(view.far))
        self.vao.render()

    def _execute_effects(self, frame, view):
        k = view.frame_index % 2 if self.temporal else 0
        cur, prev = f"ao_history{k}_tmp", f"ao_history{1 - k}_tmp"
        self.targets.alias("ao_pack", cur)
        write_values = blur_radius(self.settings, view.upscale) == 0
        # vl_unlit_from_ao: the values straight into the volumetric effects values, and
        # this frame's volumetric history texels cleared (the accumulation adds the light)
        clear_vl = unlit_from_ao(self.settings, view.upscale)
        self.prog, self.vao = self._program(write_values, fresh=not view.history,
                                            same_camera=view.same_camera(), clear_vl=clear_vl)
        if clear_vl:
            outs = (cur, "effects_depth", "effects_vl_tmp", f"vl_history{k}_tmp")
        else:
            outs = (cur, "effects_depth") + (("effects_ao_tmp",) if write_values else ())
        if self.targets.has("effects_ao_tmp"):   # the debug view: the AO in red
            self.targets.alias("ao", "effects_vl_tmp" if clear_vl else "effects_ao_tmp")
        fbo = self.targets.framebuffer(outs)
        fbo.use()
        w, h = view.size
        samplers = dict(u_depth="depth", u_normal="normal")
        if self.temporal:
            samplers["u_history"] = prev
        bind_textures(self.prog, self.targets, **samplers)
        set_uniforms(self.prog, u_inv_proj=view.inv_proj, u_size=(float(w), float(h)),
                     u_proj_scale=float(view.proj[1, 1]) * h / 2.0, u_far=float(view.far),
                     u_seed_shift=tuple(float(x) for x in view.seed_shift),
                     u_has_history=int(view.history), **view.ray_uniforms(),
                     **(view.temporal_uniforms() if self.temporal else {}))
        self.vao.render()

    def release(self):
        """Free the shader programs and their vertex arrays."""
        for prog, vao in self._progs.values():
            vao.release(), prog.release()
        self._progs = {}

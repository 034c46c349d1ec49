"""Renderer settings: every approximation's knob in one place, plus quality presets."""

from __future__ import annotations

from dataclasses import dataclass, replace


@dataclass(frozen=True)
class RenderSettings:
    """Knobs of the deferred pipeline.

    Attributes
    ----------
    width, height : int
        Output size in pixels.
    shadow_size : int
        Side of each spotlight's shadow map (texels).
    shadow_pcf : int
        PCF kernel radius in texels (0 = single hard lookup).
    shadow_gather : bool
        With ``shadow_pcf`` 1: the spotlights' 3x3 PCF from four comparison
        ``textureGather`` calls over the 4x4 texels it covers, weighted as the nine bilinear
        taps weigh them (the same visibility; ``common/shadow.glsl``). False: nine
        filtered taps.
    direct_scale : int
        Reduced-resolution pipeline with the deferred lighting: 2 draws the spotlights'
        direct light on the effects' half-resolution grid (each texel shaded for the
        block's top-left pixel, as the AO) and the resolve upsamples it with the effects'
        depth-aware weights, in one filtered fetch at their coordinate; 1 (default):
        at full resolution.
    gbuffer_flat : bool
        The G-buffer's normal, colour and hemisphere input as flat varyings (every
        scene vertex carries its face's normal, ``engine/gl/geometry.py``), the depth the
        one interpolated value (``GBUFFER_FLAT`` of gbuffer.vert); the same targets to
        float rounding. False: all interpolated, the normal renormalised per pixel.
    gbuffer_one_clear : bool
        The G-buffer's targets cleared through the framebuffer that draws them, its
        colour mask picking which (the linear depth to far, the others to 0), so that
        llvmpipe keeps the clears and the draw in one scene (issue 22: about 1.2 CPU ms
        less at 960x540); the same targets. False: through two framebuffers of their own
        (the way before).
    gbuffer_cull : bool
        The G-buffer draws the boxes' front faces only (back faces culled; every box is
        closed and wound outward, so its front faces cover its back ones, and a back face
        at a box's bottom no longer ties in depth with the floor under it); meshes keep
        both sides. A camera inside a box now sees through its walls instead of their
        inner side (the cutaway already hides the boxes between camera and player). On
        llvmpipe a culled face costs no shading (issue 22: the pass about 40 % less at
        960x540). False: both sides of everything (the way before).
    shadow_cull : bool
        The shadow maps draw the boxes' front faces only (back faces culled), for each
        light outside every box by more than its near plane's reach; a light inside a
        box (or that close to one) draws both sides, so the box keeps it in. From
        outside, a closed box's front faces cover its back ones, so the maps are the
        same but for ties between faces in one plane (``engine/gl/passes/shadow.py``:
        ``near_boxes``). Meshes keep both sides. False: both sides always (the way before).
    albedo_in_depth : bool
        In the reduced-resolution pipeline: the G-buffer's ``albedo`` is RG32F, the
        linear depth and the albedo and the hemisphere ambient's input bit-packed into
        its two floats (``shaders/common/albedo_depth.glsl``), so the resolve fetches one
        texel where it fetched ``albedo`` and ``depth`` (the other passes read ``depth``
        as before; ``Renderer.read("albedo")`` and the debug view unpack it). The same
        albedo and input to the bit; the resolve's depth differs from ``depth`` in its
        lowest bit at most. False: an RGBA8 ``albedo`` (the way before).
    vl_unlit_from_ao : bool
        With ``vl_skip_unlit`` (and no AO blur this frame): the AO pass writes its values
        into the volumetric accumulation's effects values and an empty volumetric history
        texel everywhere, and the accumulation, where a volume was marched, adds its light
        by blending (exact: the AO's light channels are 0); so it fetches no AO and the
        draw that copied the AO over the unlit texels goes. The same effects values.
    ao_straight : bool
        The AO estimator's sample loop without ``continue``: a sample off screen or
        outside the ball adds its term times 0 (its fetch clamped to the screen), the
        same sum to the bit; llvmpipe keeps execution masks for a loop that can
        continue (issue 22: the AO pass ~2.5 of 13 CPU ms less). False: the loop before.
    ao_spiral_step : bool
        With ``ao_pattern`` ``"stratified"``: each sample's direction on the spiral is the
        last one's turned by the golden angle (``AO_SPIRAL_STEP`` of ao_alchemy.frag), one
        cosine and sine per texel instead of one per sample; the same directions to float
        rounding. False: each sample's own (the way before).
    shadow_cache : bool
        Keep each light's shadow map across frames and re-render it only when the
        light's shadow camera or the geometry inside its shadow frustum changes
        (``engine/gl/passes/shadow.py``); the output is the same either way.
    shadow_reuse_texels : float
        Shadow hysteresis t: a light that moved less than about t shadow texels since
        its map was drawn keeps that map and the pose it was drawn from (its shadow
        stays where the light was, at most ~t texels off); 0 (default): every move
        re-renders (``Renderer._shadow_pose``).
    shadow_fit : float
        Texels per screen pixel of a moving light's shadow map: a light that moved in
        the last few frames gets a map about as wide as its lit volume on screen, times
        this, rounded up to a power of two and at most ``shadow_size``
        (:mod:`umbra.engine.gl.shadow_size`); 0 (default): every map is ``shadow_size``.
    ao : bool
        Enable Alchemy AO (otherwise AO = 1).
    ao_samples : int
        Samples per pixel ``s`` of the Alchemy estimator (seed: 12).
    ao_radius : float
        World-space sampling radius ``r`` in metres.
    ao_sigma, ao_beta, ao_epsilon, ao_contrast : float
        Alchemy's strength sigma, self-occlusion bias beta, epsilon and contrast k
        (seed values sigma = 1.0, beta = 0.005, epsilon = 0.01).
    ao_pattern : str
        Sample placement of the AO estimator (``AO_PATTERN`` of ao_alchemy.frag), both
        driven by the seed's chained ``fract(sin)`` sequence: ``"seed"`` (the report's
        independent uniform samples over the disc) or ``"stratified"`` (one sample per
        equal-area annulus on a per-pixel rotated golden-angle spiral; same
        expectation, lower noise).
    ao_blur : bool
        Depth-aware separable Gaussian on the raw AO.
    ao_blur_radius : int
        Gaussian half-width in pixels.
    vl : bool
        Enable volumetric spotlights.
    vl_steps : int
        Step budget of the volumetric march (max samples per pixel per light).
    vl_density : float
        Scattering density (per metre) of the air.
    vl_extinction : float
        Extinction coefficient (per metre); 0 disables attenuation.
    vl_phase_g : float
        Henyey-Greenstein asymmetry g (0 = isotropic).
    vl_half_res : bool
        March at half resolution.
    vl_filter : float
        Strength of the depth-aware cross filter (0 = off).
    vl_method : str
        Estimator of the volumetric march (``VL_METHOD`` of volumetric.frag):
        ``"naive"`` (uniform from the camera to the depth buffer), ``"clipped"``
        (uniform on the segment inside the lit volume), ``"jittered"`` (the seed's
        clipped, randomised, length-adaptive march) or ``"equiangular"`` (default:
        clipped, importance-sampled in 1/(d^2+1), angle-adaptive budget).
    vl_falloff : str
        Distance falloff of the volumetric integrand: ``"design"`` (the game's
        windowed inverse square), or the test switches ``"soft"`` (plain 1/(d^2+1))
        and ``"inverse_square"`` (plain 1/d^2) whose integral has a closed form.
    vl_shadows : bool
        Shadow-map visibility in the volumetric march (off only in tests).
    effects_scale : int
        1: every effect at full resolution, each with its own full-resolution output
        (the pipeline of the ``baseline`` preset). 2: the reduced-resolution pipeline:
        AO and its blur at half resolution, the volumetric march at ``vl_scale``, both
        merged into one half-resolution texel per pixel that the resolve pass upsamples
        (depth- and normal-aware, :mod:`umbra.engine.gl.passes.upsample`).
    vl_scale : int
        Downscale of the volumetric march in the reduced-resolution pipeline (2 or 4;
        with ``effects_scale`` 1 ``vl_half_res`` decides). The cross filter runs at the
        march's resolution there.
    temporal : bool
        Temporal accumulation of AO and volumetric light (reduced-resolution pipeline
        only): last frame's result is reprojected, rejected where depth or normal
        disagree or a light moved, and blended with this frame's, whose sample pattern
        is shifted every frame (:mod:`umbra.engine.gl.passes.temporal`).
    temporal_frames : int
        History length N: frame k (since the history started) is blended with weight
        ``1 / min(k, N)``, so a static view averages N frames' samples.
    ambient_hemi : float
        Strength h of the normal-dependent ambient: the ambient term is multiplied by
        ``1 + h * dot(n, AMBIENT_AXIS)`` (a two-colour hemisphere around a tilted sky
        axis; average 1 over the sphere), so faces lit only by ambient differ. 0: flat.
    upsample_normals : bool
        Reduced-resolution pipeline: the upsample weighs each half-resolution texel by
        its distance to the pixel's tangent plane (True) or by depth alone (False: no
        full-resolution normal fetch; ``shaders/common/upsample.glsl``).
    upsample_nearest_depth : bool
        Reduced-resolution pipeline with ``upsample_normals`` off: each of the four
        half-resolution texels around a pixel weighs its bilinear weight if its depth is
        within 5 % of the pixel's and 0 otherwise, and a pixel none of whose texels is
        takes the one nearest in depth (``UP_NEAREST_DEPTH`` of
        ``shaders/common/upsample.glsl``). False: each texel weighed by a Gaussian of its
        relative depth difference, the best-fitting one where none fits (the way before;
        about 2 CPU ms more of the resolve at 960x540 on llvmpipe, issue 22).
    fxaa : bool
        FXAA-style anti-aliasing of ``final`` (:mod:`umbra.engine.gl.passes.fxaa`).
    upscale : str
        How the 3D view reaches a window larger than it (the adaptive resolution,
        :mod:`umbra.engine.gl.upscale`): ``"sharp"`` (edge-aware, EASU-like, with a light
        RCAS-like sharpen) or ``"stretch"`` (bilinear, the upscale before). Equal sizes copy.
    upscale_sharp_from : float
        With ``upscale`` ``"sharp"``: the view is drawn sharp only from this upscale factor
        on (the window's side over the view's, the larger of the two) and stretched below
        it, where a texel covers under this many window pixels and the edge-aware pass
        costs about 1.7 CPU ms more per 960x540 frame on llvmpipe for little change
        (``docs/benchmarks.md``, issue 22). 1.0: sharp at every upscale (the way before).
    upscale_varying : bool
        The upscale finds each window pixel's place in the view from an interpolated
        varying (True) or from ``gl_FragCoord`` (False, the way before); the same
        picture to float rounding, about 1 CPU ms less per 960x540 draw on llvmpipe.
    ao_upscale_blur : int
        Reduced-resolution pipeline without ``ao_blur``: radius (half-resolution texels)
        of the depth-aware AO blur run while the view is drawn at least
        :data:`~umbra.engine.gl.passes.blur.UPSCALE_BLUR_FROM` times smaller than its
        output (``Renderer.output_size``), since each AO texel's noise then covers
        more window pixels (the dotted line along wall bases); 0: never.
    ao_upscale_blur_2d : bool
        That blur as one draw over the (2r+1)^2 texels around each (True; sigma r) or as
        the separable pair of axis draws (False, the way before; sigma max(0.5, r/2)).
    stats : bool
        Write the passes' statistics targets: the spotlights' shadow-map visibility and
        coverage (``shadow``: ``umbra render --view shadow``, tests) and the volumetric
        march's samples per pixel (``volumetric_count``: ``VolumetricPass.sample_stats``).
        Off in the presets: a second blended target per lit or marched fragment that a
        frame of the game never reads (the march's moved-light flag, which the temporal
        accumulation needs, travels in ``volumetric_raw``'s alpha either way).
    fast_srgb : bool
        The resolve's sRGB encoding from four square roots instead of ``pow``
        (``SRGB_FAST`` of resolve.frag, within 0.001 of an 8-bit level of the exact curve;
        :data:`~umbra.engine.gl.passes.resolve.SRGB_FIT`).
    hemi_in_albedo : bool
        With ``ambient_hemi``: the G-buffer writes the hemisphere ambient's
        ``dot(n_world, AMBIENT_AXIS)`` into ``albedo``'s alpha (8 bits), so the resolve
        takes the ambient's factor from the albedo texel it fetches anyway instead of
        fetching the normal and turning it into world space (the one-pass lighting and
        the upsample's plane fit still fetch it). False: the resolve computes it.
    vl_skip_unlit : bool
        Reduced-resolution pipeline with the march at the effects' resolution and no
        cross filter: the march marks the texels its light volumes cover (a depth mask at
        its resolution) and the temporal accumulation runs only there, depth-tested
        early (llvmpipe shades no block of pixels that fails); elsewhere one fetch copies
        the AO and the light is 0, as it would be. False: the accumulation runs on every
        texel.
    temporal_same_view : bool
        Reduced-resolution pipeline with ``temporal``: on a frame drawn from the same
        camera as the last (``ViewInfo.same_camera``) the AO pass takes each texel's
        history from that texel alone (one fetch, no reprojection; the same disocclusion
        tests, so a guard walking through still leaves no ghost), where the general path
        reprojects and weighs four texels. The same result (the four-texel weights of an
        unmoved camera fall on that texel). False: always the general path.
    temporal_frames_moving : int
        History length N of the AO on a frame whose camera moved (the general,
        reprojecting path); 0 (default): ``temporal_frames``. Every reprojection resamples
        the history bilinearly, so a long history blurs while the camera keeps moving
        (issue 22: on a 30-frame pan the error climbed from 0.163 to 0.220 at N = 16
        and stayed near 0.19 at N = 8); a still camera keeps ``temporal_frames``.
    ao_fresh_frames : int
        Reduced-resolution pipeline with ``temporal``: on a frame whose history was reset
        (the first frame, a cut, a resize, a reload) the AO pass takes this many frames'
        worth of samples (``ao_samples`` x this) and counts the result as that many
        frames of history, so the frames after a reset start from the noise of a
        history this long (``docs/benchmarks.md``, issue 22: the moving sequence's error
        was mostly its first frames' AO). 1 (default): a reset frame is an ordinary one.
    lighting : str
        ``"deferred"``: each spotlight's cone volume is drawn into ``direct``, which the
        resolve reads. ``"one_pass"``: the resolve shades every pixel with the visible
        spotlights itself, batched in one uniform buffer and skipped outside their screen
        rectangles, reading the G-buffer once (:mod:`umbra.engine.gl.light_batch`; lights
        beyond its slots still go through ``direct``).
    """

    width: int = 960
    height: int = 540
    shadow_size: int = 1024
    shadow_pcf: int = 1
    shadow_gather: bool = False
    direct_scale: int = 1
    gbuffer_flat: bool = False
    gbuffer_one_clear: bool = False
    gbuffer_cull: bool = False
    albedo_in_depth: bool = False
    shadow_cull: bool = False
    vl_unlit_from_ao: bool = False
    ao_straight: bool = False
    ao_spiral_step: bool = False
    shadow_cache: bool = True
    shadow_reuse_texels: float = 0.0
    shadow_fit: float = 0.0
    ao: bool = True
    ao_samples: int = 12
    ao_radius: float = 0.6
    ao_sigma: float = 1.0
    ao_beta: float = 0.005
    ao_epsilon: float = 0.01
    ao_contrast: float = 1.0
    ao_pattern: str = "stratified"
    ao_blur: bool = True
    ao_blur_radius: int = 4
    vl: bool = True
    vl_steps: int = 16
    vl_density: float = 0.25
    vl_extinction: float = 0.0
    vl_phase_g: float = 0.0
    vl_half_res: bool = True
    vl_filter: float = 1.0
    vl_method: str = "equiangular"
    vl_falloff: str = "design"
    vl_shadows: bool = True
    effects_scale: int = 1
    vl_scale: int = 2
    temporal: bool = False
    temporal_frames: int = 16
    ambient_hemi: float = 0.0
    upsample_normals: bool = True
    upsample_nearest_depth: bool = False
    fxaa: bool = False
    lighting: str = "deferred"
    upscale: str = "sharp"
    upscale_varying: bool = True
    upscale_sharp_from: float = 1.0
    ao_upscale_blur: int = 1
    ao_upscale_blur_2d: bool = True
    stats: bool = True
    fast_srgb: bool = False
    ao_fresh_frames: int = 1
    hemi_in_albedo: bool = False
    vl_skip_unlit: bool = False
    temporal_same_view: bool = False
    temporal_frames_moving: int = 0

    def __post_init__(self):
        if self.upscale not in ("sharp", "stretch"):
            raise ValueError(f"upscale must be 'sharp' or 'stretch', got {self.upscale!r}")
        if not float(self.upscale_sharp_from) >= 1.0:
            raise ValueError(f"upscale_sharp_from must be >= 1, got {self.upscale_sharp_from!r}")
        if int(self.ao_upscale_blur) < 0:
            raise ValueError(f"ao_upscale_blur must be >= 0, got {self.ao_upscale_blur!r}")
        if int(self.temporal_frames_moving) < 0:
            raise ValueError(f"temporal_frames_moving must be >= 0, got {self.temporal_frames_moving!r}")
        if int(self.ao_fresh_frames) < 1:
            raise ValueError(f"ao_fresh_frames must be >= 1, got {self.ao_fresh_frames!r}")
        if self.lighting not in ("deferred", "one_pass"):
            raise ValueError(f"lighting must be 'deferred' or 'one_pass', got {self.lighting!r}")

    def with_(self, **changes) -> "RenderSettings":
        """A copy with some fields changed."""
        return replace(self, **changes)


#: The ``medium`` pipeline before the reduced-resolution effects (issue 10): every effect
#: at full resolution, no temporal accumulation. Kept unchanged so that every speedup is
#: measured against it in the same run (``bench/frame.py``); a test keeps its buffers equal
#: to the ones stored before the change (``tests/data/frame_budget_baseline.npz``).
BASELINE = RenderSettings(width=960, height=540, shadow_size=1024, ao_samples=10, vl_steps=12)

# The presets run the reduced-resolution pipeline with temporal accumulation: AO at half
# resolution without a blur and the volumetric march at half resolution without the
# cross filter (the accumulation over frames is the denoiser), fewer samples per frame,
# and the normal-dependent ambient. bench/frame.py measures them against "baseline"
# (docs/benchmarks.md, "Frame budget"). The upsample weighs by depth alone: its plane
# fit cost the resolve about 12 % (docs/benchmarks.md, issue 22) for 0.002 of 255. A
# reset history starts from four frames' worth of AO samples: the first frames after a
# cut were most of the moving sequence's error (issue 22). The G-buffer carries the
# hemisphere ambient's input (no normal fetch in the resolve) and the volumetric
# accumulation runs only where a light's volume was marched; an unmoved camera's AO
# history is each texel's own, a moving one's at most 8 frames long; the window pass
# stretches a view upscaled less than 1.6x (960x540 from 600x336 up), sharp beyond; the
# upsample cuts texels off at 5 % of the pixel's depth instead of weighing them by a
# Gaussian, the G-buffer is cleared in its drawing scene and culls the boxes' back faces,
# and the AO's spiral directions come by rotation (issue 22).
_FAST = dict(effects_scale=2, vl_scale=2, temporal=True, ao_blur=False, vl_filter=0.0,
             ambient_hemi=0.5, shadow_reuse_texels=0.5, shadow_fit=1.0,
             stats=False, fast_srgb=True, upsample_normals=False, ao_fresh_frames=4,
             hemi_in_albedo=True, vl_skip_unlit=True, temporal_same_view=True,
             temporal_frames_moving=8, shadow_gather=True, direct_scale=2,
             gbuffer_flat=True, vl_unlit_from_ao=True, ao_straight=True,
             upscale_sharp_from=1.6, upsample_nearest_depth=True, gbuffer_one_clear=True,
             ao_spiral_step=True, gbuffer_cull=True, albedo_in_depth=True,
             shadow_cull=True)

PRESETS = {
    "baseline": BASELINE,
    "low": RenderSettings(width=640, height=360, shadow_size=512, shadow_pcf=0, ao_samples=4,
                          vl_steps=4, **_FAST),
    "medium": RenderSettings(width=960, height=540, shadow_size=1024, ao_samples=4, vl_steps=6,
                             **_FAST),
    # high keeps a 2-pixel blur on the half-resolution AO and adds FXAA.
    "high": RenderSettings(width=1280, height=720, shadow_size=2048, shadow_pcf=2, ao_samples=8,
                           vl_steps=12, **{**_FAST, "ao_blur": True}, ao_blur_radius=2, fxaa=True),
}
# ``medium`` with the one-pass lighting in the resolve (engine/gl/light_batch.py), so
# bench/frame.py compares both in one run. Not the default: on llvmpipe the cone volumes'
# rasterisation culls more tightly than screen tiles can (docs/benchmarks.md).
PRESETS["medium_one_pass"] = PRESETS["medium"].with_(lighting="one_pass")

"""The deferred renderer: an ordered list of passes over a pool of named targets.

::

    renderer = Renderer(ctx, settings)
    renderer.render(frame)                 # FrameDescription -> every target filled
    img = renderer.read("final")           # (H, W, 4) float32, row 0 at the top
    renderer.output_size = (1280, 720)     # shown larger (the adaptive resolution)
    renderer.blit(ctx.screen)              # "final" scaled to the window (every pixel)

The pass order is ``shadow, gbuffer, ao, blur, spotlights, resolve, fxaa``
(:data:`DEFAULT_PASSES`; ``fxaa`` runs only with ``RenderSettings.fxaa``); another pass goes in with :meth:`Renderer.insert_after`, e.g.
``renderer.insert_after("spotlights", VolumetricPass)``. Per frame the renderer builds
one :class:`~umbra.engine.gl.passes.base.ViewInfo`: camera matrices, and the spotlights that
can reach the view (bounding sphere of each lit volume against the view frustum, in
numpy); a culled light gets neither a shadow map nor a draw. With
``settings.shadow_cache`` (default) the shadow pass keeps each light's map across frames
and re-renders it only when the light's shadow camera or the geometry in its frustum
changes (``engine/gl/passes/shadow.py``).
"""

from __future__ import annotations

import dataclasses
import time as _time

import moderngl
import numpy as np

from umbra.engine.frame import Camera, FrameDescription
from umbra.engine.gl.geometry import SceneGeometry
from umbra.engine.gl.light_batch import spot_bounding_sphere  # noqa: F401 (re-exported)
from umbra.engine.gl.passes.ao import AOPass
from umbra.engine.gl.passes.base import LightView, Pass, ViewInfo
from umbra.engine.gl.passes.blur import BlurPass
from umbra.engine.gl.passes.fxaa import FXAAPass
from umbra.engine.gl.passes.gbuffer import GBufferPass, unpack_albedo
from umbra.engine.gl.passes.resolve import ResolvePass
from umbra.engine.gl.passes.shadow import ShadowPass, shadow_map_name
from umbra.engine.gl.passes.spotlights import SpotlightPass
from umbra.engine.gl.settings import RenderSettings
from umbra.engine.gl.shadow_size import MOVING_FRAMES, fitted_shadow_size, screen_diameter
from umbra.engine.gl.targets import TargetPool
from umbra.engine.gl.upscale import Upscaler

DEFAULT_PASSES = (ShadowPass, GBufferPass, AOPass, BlurPass, SpotlightPass, ResolvePass, FXAAPass)
SHADOW_FOV_MARGIN = np.radians(2.0)   # shadow frustum a little wider than the cone
# A camera that moves farther than this in one frame, or turns more, has cut: nothing
# of last frame is worth reprojecting (the game's camera moves ~0.1 m per frame).
CUT_DISTANCE = 2.0                    # metres
CUT_ANGLE = np.radians(30.0)
R2_STEP = np.array([0.7548776662466927, 0.5698402909980532])   # R2 sequence (Roberts 2018)
SEED_SHIFT_SCALE = 97.0               # pixels; any shift decorrelates the fract(sin) hash


def seed_shift(frame_index: int) -> np.ndarray:
    """Per-frame shift of the random generators' input: ``97 * frac(k * R2)``.

    Parameters
    ----------
    frame_index : int

    Returns
    -------
    ndarray, shape (2,), float32
        Low-discrepancy over frames, so successive frames' patterns differ evenly.
    """
    return (SEED_SHIFT_SCALE * np.modf(frame_index * R2_STEP)[0]).astype(np.float32)


def camera_cut(prev: ViewInfo, view: ViewInfo) -> bool:
    """True when the camera jumped (more than :data:`CUT_DISTANCE` or :data:`CUT_ANGLE`)."""
    if float(np.linalg.norm(view.eye - prev.eye)) > CUT_DISTANCE:
        return True
    f0, f1 = -prev.inv_view[:3, 2], -view.inv_view[:3, 2]
    return float(np.dot(f0, f1)) < np.cos(CUT_ANGLE)


# -- culling --------------------------------------------------------------------------
def frustum_planes(view_proj: np.ndarray) -> np.ndarray:
    """Inward frustum planes of a view-projection matrix (Gribb-Hartmann).

    Parameters
    ----------
    view_proj : array_like, shape (4, 4)
        Projection @ view, column-vector convention.

    Returns
    -------
    ndarray, shape (6, 4)
        Planes (a, b, c, d) in the order left, right, bottom, top, near, far, scaled so
        that (a, b, c) is a unit normal: ``(a, b, c) . x + d`` is the signed distance
        in world units, >= 0 inside.
    """
    m = np.asarray(view_proj, float)
    planes = np.array([m[3] + m[0], m[3] - m[0], m[3] + m[1], m[3] - m[1], m[3] + m[2], m[3] - m[2]])
    return planes / np.linalg.norm(planes[:, :3], axis=1, keepdims=True)


def light_reaches_view(light, planes: np.ndarray) -> bool:
    """False only when the light's lit volume lies entirely outside the view frustum.

    Conservative: tests the bounding sphere (:func:`spot_bounding_sphere`) against each
    plane, so a light near a frustum corner may be kept although it lights nothing.

    Parameters
    ----------
    light : Spotlight
    planes : ndarray, shape (6, 4)
        Normalised inward planes from :func:`frustum_planes`.

    Returns
    -------
    bool
    """
    centre, radius = spot_bounding_sphere(light)
    dist = planes[:, :3] @ centre + planes[:, 3]
    return bool(np.all(dist >= -radius))


def light_view(light, index: int, view: np.ndarray, shadow_pose=None, shadow_size: int = 0) -> LightView:
    """Shadow camera and view-space placement of a visible light.

    The shadow camera sits at the apex looking along the axis, with vertical field of
    view ``2 * outer_angle + SHADOW_FOV_MARGIN``, aspect 1, near ``max(0.02, range /
    500)`` and far = range.

    Parameters
    ----------
    light : Spotlight
    index : int
        Index among the visible lights; names the shadow map target (``shadow_map{index}``,
        an alias of a cache slot when the shadow cache is on).
    view : ndarray, shape (4, 4)
        The main camera's view matrix (world -> view space).
    shadow_pose : (position, direction), optional
        Build the shadow camera from this pose instead of the light's (the renderer's
        shadow hysteresis, ``RenderSettings.shadow_reuse_texels``); the lighting still
        uses the light's own pose.

    Returns
    -------
    LightView
        Matrices, position and axis in view space as float32.
    """
    p_light = np.asarray(light.position, float)
    axis_light = np.asarray(light.direction, float)
    axis_light = axis_light / np.linalg.norm(axis_light)
    p, axis = (p_light, axis_light) if shadow_pose is None else \
        (np.asarray(shadow_pose[0], float), np.asarray(shadow_pose[1], float))
    axis = axis / np.linalg.norm(axis)
    r = float(light.range)
    near = max(0.02, r / 500.0)
    fov = 2.0 * float(light.outer_angle) + SHADOW_FOV_MARGIN
    # Up must not be parallel to the axis (lamps often point straight down).
    up = (0.0, 1.0, 0.0) if abs(axis[1]) < 0.99 else (1.0, 0.0, 0.0)
    cam = Camera(eye=tuple(p), target=tuple(p + axis), up=up, fov_y=np.degrees(fov), near=near, far=r)
    lv, lp = cam.view_matrix(), cam.projection_matrix(1.0)
    f32 = np.float32
    return LightView(
        light=light, index=index, shadow_map=shadow_map_name(index),
        view=lv.astype(f32), proj=lp.astype(f32), view_proj=(lp @ lv).astype(f32),
        near=near, far=r,
        position_view=(view[:3, :3] @ p_light + view[:3, 3]).astype(f32),
        axis_view=(view[:3, :3] @ axis_light).astype(f32), shadow_size=int(shadow_size),
    )


class Renderer:
    """Deferred pipeline of :class:`~umbra.engine.gl.passes.base.Pass` objects.

    Parameters
    ----------
    ctx : moderngl.Context
    settings : RenderSettings, optional
        Output size and every knob; ``width``/``height`` give the initial size.
    passes : sequence of Pass subclasses, optional
        Pipeline order (default :data:`DEFAULT_PASSES`).

    Attributes
    ----------
    passes : list of Pass
        The pipeline, in execution order; edit it or use :meth:`insert_after`.
    targets : TargetPool
    size : (int, int)
    pass_times : dict
        Wall-clock seconds per pass of the last :meth:`render` with ``timed=True``.
    last_view : ViewInfo or None
    output_size : (int, int) or None
        The size the image is shown at (the window), when larger than :attr:`size`; it
        sets ``ViewInfo.upscale`` (None: shown 1:1). :meth:`blit` scales to its target.
    """

    def __init__(self, ctx: moderngl.Context, settings: RenderSettings | None = None,
                 passes=DEFAULT_PASSES):
        self.ctx = ctx
        self.settings = settings or RenderSettings()
        self.targets = TargetPool(ctx)
        self.scene = SceneGeometry(ctx)
        self.size = (int(self.settings.width), int(self.settings.height))
        self.passes: list[Pass] = [cls(ctx, self.targets, self.settings) for cls in passes]
        self.pass_times: dict[str, float] = {}
        self.last_view: ViewInfo | None = None
        self.upscaler = Upscaler(ctx, self.settings.upscale,
                                 varying=self.settings.upscale_varying,
                                 sharp_from=getattr(self.settings, "upscale_sharp_from", 1.0))
        self.output_size: tuple[int, int] | None = None
        self.presented = False    # the last render drew straight into its present framebuffer
        self.frame_index = 0
        self.history_frames = 0   # frames since the history (re)started
        self._shadow_poses: dict = {}   # light index -> pose of its shadow camera
        self._light_poses: dict = {}    # light index -> (position, direction, frame it last moved)
        self._prev: ViewInfo | None = None
        self._scene_key = None
        for p in self.passes:
            p.resize(*self.size)

    # -- pipeline editing -------------------------------------------------------------
    def get(self, name: str) -> Pass:
        """The pass called ``name`` (KeyError if none)."""
        for p in self.passes:
            if p.name == name:
                return p
        raise KeyError(f"no pass {name!r} (have: {', '.join(p.name for p in self.passes)})")

    def insert_after(self, after: str, pass_or_cls) -> Pass:
        """Insert a pass (class or instance) right after pass ``after``; returns it, resized."""
        p = pass_or_cls(self.ctx, self.targets, self.settings) if isinstance(pass_or_cls, type) else pass_or_cls
        i = self.passes.index(self.get(after))
        self.passes.insert(i + 1, p)
        p.resize(*self.size)
        return p

    def resize(self, w: int, h: int) -> None:
        """Change the output size; every pass recreates its targets."""
        w, h = max(1, int(w)), max(1, int(h))
        if (w, h) == self.size:
            return
        self.size = (w, h)
        self.reset_history()
        for p in self.passes:
            p.resize(w, h)

    def reset_history(self) -> None:
        """Forget last frame: the next frame's temporal passes start from scratch.

        Called on a resize; the game calls it on a level (re)load (or sets
        ``FrameDescription.cut``); a camera jump is detected by :func:`camera_cut`.
        """
        self._prev = None

    def view_names(self) -> list[str]:
        """Every target name a view can show: declared writes of all passes, then extras.

        The shadow cache's slots (``shadow_cache{k}``) are left out: the visible lights'
        maps are shown as ``shadow_map{i}`` (aliases of those slots); so are targets
        that do not exist at these settings and packed (RGBA32UI) ones."""
        names: list[str] = []
        for p in self.passes:
            for n in p.writes:
                if n not in names:
                    names.append(n)
        for n in self.targets.names():
            if n not in names and not n.endswith("_tmp") and not n.startswith("shadow_cache"):
                names.append(n)
        # only what exists and reads back as numbers (the packed RGBA32UI texels do not;
        # the reduced-resolution pipeline has no ao_raw)
        return [n for n in names if not self.targets.has(n) or self.targets.spec(n).dtype != "u4"
                if self.targets.has(n) or n.startswith("shadow_map")]

    # -- one frame --------------------------------------------------------------------
    def view_info(self, frame: FrameDescription) -> ViewInfo:
        """Camera matrices and the visible spotlights of ``frame`` at the current size."""
        w, h = self.size
        cam = frame.camera
        view = cam.view_matrix()
        proj = cam.projection_matrix(w / h)
        vp = proj @ view
        planes = frustum_planes(vp)
        owners = [j for j, l in enumerate(frame.spotlights) if light_reaches_view(l, planes)]
        visible = [frame.spotlights[j] for j in owners]
        sizes = [self._shadow_size(j, l, cam, h) for j, l in zip(owners, visible)]
        poses = [self._shadow_pose(j, l, n) for j, l, n in zip(owners, visible, sizes)]
        f32 = np.float32
        return ViewInfo(
            view=view.astype(f32), proj=proj.astype(f32), view_proj=vp.astype(f32),
            inv_view=np.linalg.inv(view).astype(f32), inv_proj=np.linalg.inv(proj).astype(f32),
            eye=np.asarray(cam.eye, f32), near=float(cam.near), far=float(cam.far), size=(w, h),
            lights=tuple(light_view(l, i, view, pose, n)
                         for i, (l, pose, n) in enumerate(zip(visible, poses, sizes))),
            culled=len(frame.spotlights) - len(visible), time=float(frame.time), scene=self.scene,
            upscale=self.upscale_factor(),
        )

    def upscale_factor(self) -> float:
        """How many times larger than :attr:`size` the image is shown (1: 1:1)."""
        if self.output_size is None:
            return 1.0
        (w, h), (ow, oh) = self.size, self.output_size
        return max(1.0, ow / w, oh / h)

    def _shadow_size(self, owner: int, light, cam: Camera, height: int) -> int:
        """Side of light ``owner``'s shadow map this frame.

        ``settings.shadow_size``, except for a light that moved within the last
        :data:`~umbra.engine.gl.shadow_size.MOVING_FRAMES` frames when
        ``settings.shadow_fit`` > 0: then about what its lit volume covers on screen
        (:func:`~umbra.engine.gl.shadow_size.fitted_shadow_size`), since its map is
        re-drawn every frame anyway.
        """
        full = int(self.settings.shadow_size)
        fit = float(getattr(self.settings, "shadow_fit", 0.0))
        pose = (tuple(np.asarray(light.position, float)), tuple(np.asarray(light.direction, float)))
        old = self._light_poses.get(owner)
        moved = -10 ** 9 if old is None else (old[2] if old[:2] == pose else self.frame_index)
        self._light_poses[owner] = (*pose, moved)
        if fit <= 0.0 or self.frame_index - moved > MOVING_FRAMES:
            return full
        centre, radius = spot_bounding_sphere(light)
        d = screen_diameter(centre, radius, cam.eye, np.radians(cam.fov_y), height)
        return fitted_shadow_size(d, fit, full)

    def _shadow_pose(self, owner: int, light, size: int = 0):
        """The pose to build light ``owner``'s shadow camera from (None: its own).

        With ``settings.shadow_reuse_texels`` t > 0, a light keeps the pose its shadow map
        was last built from while it moves less than t shadow texels: its apex less than
        t texel footprints at half its range, its axis less than t texel angles. The
        cached map then still fits and is not re-rendered; the shadow it casts is where
        the light stood, at most about t texels off. A change of angle or range, or a
        larger move, takes the new pose.
        """
        t = float(getattr(self.settings, "shadow_reuse_texels", 0.0))
        if t <= 0.0:
            return None
        p = np.asarray(light.position, float)
        a = np.asarray(light.direction, float)
        a = a / np.linalg.norm(a)
        shape = (float(light.outer_angle), float(light.range))
        old = self._shadow_poses.get(owner)
        fov = 2.0 * float(light.outer_angle) + SHADOW_FOV_MARGIN
        texels = float(size or self.settings.shadow_size)
        texel_angle = fov / texels
        footprint = 2.0 * (0.5 * float(light.range)) * np.tan(fov / 2.0) / texels
        if old is not None and old[2] == shape:
            moved = float(np.linalg.norm(p - old[0]))
            turned = float(np.arccos(np.clip(np.dot(a, old[1]), -1.0, 1.0)))
            if moved < t * footprint and turned < t * texel_angle:
                return old[0], old[1]
        self._shadow_poses[owner] = (p, a, shape)
        return None

    def render(self, frame: FrameDescription, timed: bool | str = False,
               present: moderngl.Framebuffer | None = None) -> ViewInfo:
        """Run every enabled pass on ``frame``; returns the frame's ViewInfo.

        Parameters
        ----------
        frame : FrameDescription
            What to draw.
        timed : bool or {"wall", "cpu", "gpu"}
            ``True`` / ``"wall"``: bracket each pass by ``ctx.finish()`` and store its
            wall-clock seconds in :attr:`pass_times` (the only honest clock on llvmpipe,
            whose timer queries report submission, not rasterisation). ``"cpu"``: the
            same brackets, but the process's CPU seconds (all of llvmpipe's threads: the
            work done, which other programs on a loaded machine do not inflate as they
            do the wall clock). ``"gpu"``: time each pass with a GL timer query instead
            (for real GPUs; no stall between passes), read back after the frame.
        present : moderngl.Framebuffer, optional
            The window's framebuffer: when the view is drawn at its size (no upscale,
            its viewport all of it), the last pass draws the final image straight into
            it instead of into ``final`` (:attr:`presented` True; then no :meth:`blit`:
            the window-sized copy, about 1.5 CPU ms at 960x540 under Xvfb, and its wait
            for the last pass are saved: ``bench/play_loop.py``). ``final`` then keeps
            the last frame drawn into it.
        """
        if timed not in (False, True, "wall", "cpu", "gpu"):
            raise ValueError(f"timed must be False, True, 'wall', 'cpu' or 'gpu', got {timed!r}")
        self.scene.update(frame)
        view = self._with_history(frame, self.view_info(frame))
        self.last_view = view
        vl = next((p for p in self.passes if "volumetric" in p.writes), None)
        resolve = next((p for p in self.passes if isinstance(p, ResolvePass)), None)
        if resolve is not None:
            resolve.use_volumetric = vl is not None and vl.enabled
        clock = _time.process_time if timed == "cpu" else _time.perf_counter
        queries = {}
        if timed:
            self.ctx.finish()
            self.pass_times = {}
        self.presented = self._can_present(present)
        self.targets.present = present if self.presented else None
        try:
            self._run_passes(frame, view, timed, clock, queries)
        finally:
            self.targets.present = None
        return view

    def _can_present(self, fbo) -> bool:
        """Whether the final image can be drawn into ``fbo`` directly (see :meth:`render`)."""
        if fbo is None:
            return False
        out = self.output_size if self.output_size is not None else self.size
        return (tuple(out) == tuple(self.size) and tuple(fbo.viewport) == (0, 0, *self.size)
                and tuple(fbo.size) == tuple(self.size))

    def _run_passes(self, frame, view, timed, clock, queries) -> None:
        wall = timed in (True, "wall", "cpu")
        for p in self.passes:
            if not p.enabled:
                continue
            t0 = clock()
            if timed == "gpu":
                queries[p.name] = q = self.ctx.query(time=True)
                with q:
                    p.execute(frame, view)
            else:
                p.execute(frame, view)
            if wall:
                self.ctx.finish()
                self.pass_times[p.name] = clock() - t0
        if queries:
            self.ctx.finish()
            self.pass_times = {name: q.elapsed * 1e-9 for name, q in queries.items()}

    def _with_history(self, frame: FrameDescription, view: ViewInfo) -> ViewInfo:
        """``view`` with the temporal fields: last frame's camera and lights, if valid."""
        key = (len(frame.box_min), tuple(m.key for m in frame.meshes),
               tuple(np.asarray(frame.floor_min, float)), tuple(np.asarray(frame.floor_max, float)))
        prev = self._prev
        ok = (prev is not None and not getattr(frame, "cut", False) and key == self._scene_key
              and prev.size == view.size and not camera_cut(prev, view))
        src = prev if ok else view
        k = self.frame_index
        self.frame_index += 1
        # The sample patterns follow the frames since the history began, so the frame
        # after a reset renders exactly what a new renderer's first frame does.
        self.history_frames = self.history_frames + 1 if ok else 0
        self._scene_key = key
        out = dataclasses.replace(
            view, frame_index=k, history=ok, prev_view=src.view, prev_proj=src.proj,
            prev_inv_proj=src.inv_proj, prev_far=src.far,
            prev_lights=tuple(lv.light for lv in prev.lights) if ok else (),
            seed_shift=seed_shift(self.history_frames) if self.settings.temporal else np.zeros(2, np.float32))
        self._prev = out
        return out

    # -- output -----------------------------------------------------------------------
    def read(self, name: str) -> np.ndarray:
        """Target ``name`` as float32 (H, W, C), top row first (``shadow_map`` = light 0's).

        ``albedo`` reads as RGBA in [0, 1] also where the G-buffer packs it beside the
        depth (``RenderSettings.albedo_in_depth``: unpacked by
        :func:`umbra.engine.gl.passes.gbuffer.unpack_albedo`)."""
        if name == "shadow_map":
            name = shadow_map_name(0)
        data = self.targets.read(name)
        if name == "albedo" and self.targets.spec(name).dtype == "f4":
            return unpack_albedo(data)
        return data

    @property
    def final_texture(self) -> moderngl.Texture:
        """The RGBA8 sRGB output of the last frame."""
        return self.targets.get("final")

    def blit(self, fbo: moderngl.Framebuffer | None = None, name: str = "final") -> str:
        """Draw target ``name`` (default the final image) over all of ``fbo`` (default the
        screen), scaled to its viewport by ``settings.upscale`` (:mod:`umbra.engine.gl.upscale`).

        Returns
        -------
        str
            The upscale mode drawn: ``"copy"``, ``"stretch"`` or ``"sharp"``.
        """
        fbo = fbo if fbo is not None else self.ctx.screen
        return self.upscaler.draw(fbo, self.targets.get(name), self.targets.framebuffer((name,)))

    def release(self) -> None:
        """Free every pass's GL objects, the scene's buffers and all targets."""
        for p in self.passes:
            p.release()
        self.upscaler.release()
        self.scene.release()
        self.targets.release()


# Passes that other modules provide, inserted when their module exists:
# (module, class name, insert after).
OPTIONAL_PASSES = (("umbra.engine.gl.passes.volumetric", "VolumetricPass", "spotlights"),)


def standard_renderer(ctx: moderngl.Context, settings: RenderSettings | None = None) -> Renderer:
    """The game's full pipeline: :data:`DEFAULT_PASSES` plus every available optional pass.

    Parameters
    ----------
    ctx : moderngl.Context
    settings : RenderSettings, optional
        Defaults to ``RenderSettings()`` (through :class:`Renderer`).

    Returns
    -------
    Renderer
        With each entry of ``OPTIONAL_PASSES`` whose module can be imported inserted
        after its named pass; a module that is missing is skipped.

    Raises
    ------
    ModuleNotFoundError
        When an optional pass's module exists but one of its own imports is missing.
    """
    import importlib

    r = Renderer(ctx, settings)
    for module, cls_name, after in OPTIONAL_PASSES:
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name == module:
                continue   # not written yet
            raise
        r.insert_after(after, getattr(mod, cls_name))
    return r

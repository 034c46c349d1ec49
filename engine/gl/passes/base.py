"""The pass interface of the deferred pipeline, and the per-frame :class:`ViewInfo`.

A pass is one stage of :class:`umbra.engine.gl.renderer.Renderer`, one module per pass. It
owns its programs and its output targets, reads other targets only by name from the
shared :class:`umbra.engine.gl.targets.TargetPool`, and never changes game state.

Writing a pass
--------------
::

    class MyPass(Pass):
        name = "volumetric"                 # unique; used by Renderer.insert_after/get
        reads = ("depth", "normal")         # targets it samples (documentation + checks)
        writes = ("volumetric",)            # targets it creates in resize() and fills

        def __init__(self, ctx, targets, settings):
            super().__init__(ctx, targets, settings)
            self.prog = shaders.program(ctx, "fullscreen.vert", "my.frag",
                                        defines={"STEPS": settings.vl_steps})

        def resize(self, w, h):
            self.targets.ensure("volumetric", (w, h), 4, "f2")

        def execute(self, frame, view):
            fbo = self.targets.framebuffer(("volumetric",))
            fbo.use(); fbo.clear(0, 0, 0, 0)
            ...

and insert it with ``renderer.insert_after("spotlights", MyPass)``. The resolve pass
adds target ``volumetric`` (RGB, linear HDR radiance) if it exists, else 0.

Conventions every pass can rely on
----------------------------------
- Target ``depth``: R32F **linear view depth in metres** (positive; background =
  ``view.far``). Target ``normal``: RGBA16F view-space unit normal in xyz (w = 1 on
  geometry, 0 on background). ``albedo``: RGBA8 linear albedo (with
  ``RenderSettings.albedo_in_depth`` RG32F, the depth and the albedo packed: read it
  through ``Renderer.read``). ``zbuffer``: the hardware depth buffer of the G-buffer
  (depth24), attachable for depth tests.
- ``direct``: RGBA16F additive HDR direct light from the spotlights (rgb).
- Shadow map of visible light ``i`` is target ``shadow_map{i}`` (depth24, comparison
  sampling enabled, bind it to a ``sampler2DShadow``), with its matrices in
  ``view.lights[i]``. ``shaders/common/shadow.glsl`` has ``shadow_visibility`` (one
  filtered tap, for per-sample use in a march) and ``shadow_visibility_pcf``.
- Matrices in :class:`ViewInfo` are float32 numpy arrays for column vectors
  (``x_view = view @ x_world``); write them to a uniform with :func:`mat_bytes`
  (GLSL is column-major).
- A pass leaves blending, depth test and culling disabled when it returns.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import moderngl
import numpy as np

from umbra.engine.frame import FrameDescription
from umbra.engine.gl.settings import RenderSettings
from umbra.engine.gl.targets import TargetPool


def mat_bytes(m: np.ndarray) -> bytes:
    """Bytes of a 4x4 / 3x3 matrix for a GLSL ``mat4``/``mat3`` uniform (column-major)."""
    # (the transposed view cast and read in C order: the same bytes, a quarter the time)
    return np.asarray(m).T.astype(np.float32).tobytes()


@dataclass(frozen=True, eq=False)
class LightView:
    """A spotlight that can reach the view, with its shadow map.

    Attributes
    ----------
    light : umbra.engine.cone.Spotlight
    index : int
        Index among the visible lights; its shadow map is target ``shadow_map{index}``.
    shadow_map : str
        Name of that target.
    view, proj, view_proj : (4, 4) float32
        The light's shadow camera (perspective from the apex along the axis, far = range).
    near, far : float
        Depth range of the shadow camera.
    position_view, axis_view : (3,) float32
        Apex and unit axis in the camera's view space (where the deferred passes work).
    shadow_size : int
        Side of this light's shadow map in texels (0: ``settings.shadow_size``); a moving
        light's is fitted to what it covers on screen (:mod:`umbra.engine.gl.shadow_size`).
    """

    light: object
    index: int
    shadow_map: str
    view: np.ndarray
    proj: np.ndarray
    view_proj: np.ndarray
    near: float
    far: float
    position_view: np.ndarray
    axis_view: np.ndarray
    shadow_size: int = 0


@dataclass(frozen=True, eq=False)
class ViewInfo:
    """Everything per frame that passes share; built once by the renderer.

    Attributes
    ----------
    view, proj, view_proj, inv_view, inv_proj : (4, 4) float32
        Camera matrices (column vectors).
    eye : (3,) float32
        Camera position in world space.
    near, far : float
        Clip planes (metres); ``far`` is also the linear depth of background pixels.
    size : (int, int)
        Framebuffer size (w, h).
    lights : tuple of LightView
        The spotlights that can reach the view, in frame order (culled lights are absent).
    culled : int
        How many spotlights of the frame were culled (cost nothing).
    time : float
        Game time in seconds.
    scene : umbra.engine.gl.geometry.SceneGeometry
        The frame's geometry already uploaded (boxes, floor, meshes) with draw helpers.
    frame_index : int
        Frames rendered by this renderer before this one (drives the per-frame shift of
        the sample patterns under temporal accumulation).
    history : bool
        True when last frame's buffers describe the same scene from a nearby camera at
        the same size, so temporal passes may reproject them; False on the first frame,
        after a camera cut, a resize, a level reload or :meth:`Renderer.reset_history`.
    prev_view, prev_proj, prev_inv_proj : (4, 4) float32
        Last frame's camera (this frame's when ``history`` is False).
    prev_far : float
    prev_lights : tuple of Spotlight
        Last frame's visible spotlights (empty without history).
    seed_shift : (2,) float32
        Shift of the random generators' input this frame (0 without temporal
        accumulation): an R2 low-discrepancy sequence of the number of frames since the
        history began, times 97 (so the first frame after a reset is a new renderer's).
    upscale : float
        How many times larger than ``size`` the image is shown (the larger of the two
        sides' ratios of ``Renderer.output_size`` to ``size``; 1 when drawn 1:1). The
        reduced pipeline blurs its AO from :data:`~umbra.engine.gl.passes.ao.UPSCALE_BLUR_FROM`.
    """

    view: np.ndarray
    proj: np.ndarray
    view_proj: np.ndarray
    inv_view: np.ndarray
    inv_proj: np.ndarray
    eye: np.ndarray
    near: float
    far: float
    size: tuple[int, int]
    lights: tuple[LightView, ...] = ()
    culled: int = 0
    time: float = 0.0
    scene: object = field(default=None, repr=False)
    frame_index: int = 0
    history: bool = False
    prev_view: np.ndarray | None = None
    prev_proj: np.ndarray | None = None
    prev_inv_proj: np.ndarray | None = None
    prev_far: float = 0.0
    prev_lights: tuple = ()
    seed_shift: np.ndarray = field(default_factory=lambda: np.zeros(2, np.float32))
    upscale: float = 1.0

    def ray_uniforms(self, prefix: str = "u_", inv_proj: np.ndarray | None = None) -> dict:
        """``{prefix}ray0``, ``{prefix}ray_dx``, ``{prefix}ray_dy``: the view ray (scaled to
        z = -1) through the centre of full-resolution pixel (0, 0) and its change per pixel.

        For a perspective projection that ray is affine in the pixel, so a shader gets any
        pixel's ray as ``ray0 + x ray_dx + y ray_dy`` without a matrix product.
        """
        m = np.asarray(self.inv_proj if inv_proj is None else inv_proj, float)
        w, h = self.size

        def ray(x, y):
            r = m @ np.array([(x + 0.5) / w * 2 - 1, (y + 0.5) / h * 2 - 1, 1.0, 1.0])
            r = r[:3] / r[3]
            return r / -r[2]

        r0 = ray(0, 0)
        return {f"{prefix}ray0": r0.astype(np.float32), f"{prefix}ray_dx": (ray(1, 0) - r0).astype(np.float32),
                f"{prefix}ray_dy": (ray(0, 1) - r0).astype(np.float32)}

    def same_camera(self) -> bool:
        """True when there is a history and it was drawn from this very camera (view and
        projection matrices, far distance): each texel's history is then its own."""
        return bool(self.history and self.prev_view is not None and self.prev_proj is not None
                    and np.array_equal(self.prev_view, self.view)
                    and np.array_equal(self.prev_proj, self.proj)
                    and float(self.prev_far) == float(self.far))

    def temporal_uniforms(self) -> dict:
        """The reprojection uniforms of ``common/temporal.glsl`` users, by name."""
        return dict(u_inv_view=self.inv_view, u_prev_view=self.prev_view,
                    u_prev_proj=self.prev_proj, u_prev_far=float(self.prev_far),
                    **self.ray_uniforms("u_prev_", self.prev_inv_proj))


class Pass:
    """Base class of a pipeline pass (see the module docstring).

    Class attributes
    ----------------
    name : str
        Unique name within the renderer.
    reads : tuple of str
        Targets the pass samples. A name ending in ``?`` is optional.
    writes : tuple of str
        Targets the pass creates (in :meth:`resize`) and fills (in :meth:`execute`).

    Parameters
    ----------
    ctx : moderngl.Context
    targets : TargetPool
    settings : RenderSettings
    """

    name: str = "pass"
    reads: tuple[str, ...] = ()
    writes: tuple[str, ...] = ()

    def __init__(self, ctx: moderngl.Context, targets: TargetPool, settings: RenderSettings):
        self.ctx = ctx
        self.targets = targets
        self.settings = settings
        self.enabled = True

    def resize(self, w: int, h: int) -> None:
        """(Re)create the pass's output targets for a (w, h) frame.

        Subclasses document only what they create; the parameters are always these.

        Parameters
        ----------
        w, h : int
            Frame size in pixels.
        """

    def execute(self, frame: FrameDescription, view: ViewInfo) -> None:
        """Render the pass for one frame.

        Subclasses document only what they draw; the parameters are always these.

        Parameters
        ----------
        frame : FrameDescription
            The frame being drawn.
        view : ViewInfo
            Camera matrices, size and the visible lights shared by all passes.
        """
        raise NotImplementedError

    def release(self) -> None:
        """Free GL objects the pass owns (targets belong to the pool)."""

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name}: {self.reads} -> {self.writes}>"


def set_uniforms(prog: moderngl.Program, **values) -> None:
    """Set uniforms by name, skipping ones the compiler optimised away.

    numpy 4x4 / 3x3 arrays are written column-major (see :func:`mat_bytes`).
    """
    for name, value in values.items():
        # Program.get: a dict lookup (``name in prog`` walks every member: moderngl's
        # Program has no __contains__, and a frame sets a few hundred uniforms)
        u = prog.get(name, None)
        if u is None:
            continue
        if isinstance(value, np.ndarray):
            if value.ndim == 2:
                u.write(mat_bytes(value))
            else:   # Python floats, as float(x) each gives (a twentieth of the time)
                u.value = tuple(value.tolist())
        else:
            u.value = value


def bind_textures(prog: moderngl.Program, targets: TargetPool, **samplers: str) -> None:
    """Bind target textures to sampler uniforms (``u_depth="depth"``), units in order."""
    for unit, (uniform, target) in enumerate(samplers.items()):
        targets.get(target).use(location=unit)
        u = prog.get(uniform, None)
        if u is not None:
            u.value = unit

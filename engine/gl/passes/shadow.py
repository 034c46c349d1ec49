"""Shadow maps: scene depth from each spotlight that can reach the view, cached.

Lights the renderer culled get no map at all. Each visible light ``i`` has its map
under target name ``shadow_map{i}`` (depth24, square, ``settings.shadow_size``, or for a
moving light ``LightView.shadow_size``: fitted to what it covers on screen),
rendered through the light's perspective camera from
:class:`~umbra.engine.gl.passes.base.LightView`. A slope-scaled polygon offset biases the
stored depth where surfaces are steep to the light; the maps then carry comparison
sampling (``sampler2DShadow``) with linear filtering so each lookup is already a 2x2
PCF (``shaders/common/shadow.glsl``).

With ``settings.shadow_cull`` a map draws the boxes' front faces only, for a light outside
every box by more than its near plane's reach (:func:`near_boxes`): from outside, a
closed box's front faces are what the light sees first, so the map is the same but for
texels where two faces meet in one plane or at a silhouette (a few 1e-4 of the depth
apart); a light inside a box, or that near one, draws both sides, so the box's inner
faces keep its light in. Meshes keep both sides (a mesh may be open or wound either way).

Caching (``settings.shadow_cache``, default on)
------------------------------------------------
A shadow map depends only on the light's shadow camera (position, direction, outer
angle and range, through ``LightView.view_proj``), the map size and the geometry the
shadow camera can see. So each map is kept across frames in a small pool of cache
slots (targets ``shadow_cache0``, ``shadow_cache1``, ...) keyed by

- the bytes of the light's ``view_proj`` and the map size, and
- a fingerprint of the geometry inside the light's shadow frustum: a hash of the
  float32 min/max of every box (floor slab included) that is not entirely outside one
  of the frustum's six planes, plus the keys of the meshes whose bounds pass the same
  test. Geometry outside the frustum cannot produce a fragment, so the cached map is
  exactly the map a re-render would give (the frustum holds the light's range ball's
  lit part; it is tested instead of the ball because it bounds what is rasterised).

A light re-renders only when its key changes: static lamps cost nothing per frame,
guards' lamps (which move) and lamps whose frustum a moving body enters re-render.
``shadow_map{i}`` is then an alias (:meth:`TargetPool.alias`) of the slot holding
visible light ``i``'s map, so every reader, ``Renderer.read("shadow_map0")`` and the
debug views are unchanged. Slots are recycled least recently used first, except that
a light that misses reuses the slot it (same index in ``frame.spotlights``) had
before, so a moving guard keeps one texture and a lamp that leaves the view keeps its
map for when it comes back, while at most ``len(view.lights) + SPARE_SLOTS`` slots
are kept. Intensity, colour and inner angle do not change the map and do not
re-render it. A mesh is identified by its ``key`` (as the GPU upload is): changing a
mesh's vertices under the same key needs :meth:`ShadowPass.invalidate`.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import moderngl
import numpy as np

from umbra.engine.gl import shaders
from umbra.engine.gl.geometry import FLOOR_THICKNESS
from umbra.engine.gl.passes.base import Pass, set_uniforms
from umbra.engine.gl.targets import DEPTH

# glPolygonOffset(factor, units): factor scales with the depth slope, units are
# minimum resolvable depth steps. Chosen on the warehouse floor at grazing light.
POLYGON_OFFSET = (2.0, 4.0)
SPARE_SLOTS = 4    # cache slots kept beyond the visible lights (lights off screen for now)


def shadow_map_name(index: int) -> str:
    """Target name of the shadow map of visible light ``index``.

    Parameters
    ----------
    index : int
        Index among the lights that reach the view (:class:`LightView.index`).

    Returns
    -------
    str
        ``"shadow_map{index}"`` (with the cache on, an alias of a ``shadow_cache{k}`` slot).
    """
    return f"shadow_map{index}"


def frame_boxes(frame) -> tuple[np.ndarray, np.ndarray]:
    """float32 (B + 1, 3) min and max of what the scene draws as boxes: floor slab first."""
    fmin, fmax = np.asarray(frame.floor_min, float), np.asarray(frame.floor_max, float)
    floor_min = np.array([[fmin[0], -FLOOR_THICKNESS, fmin[1]]])
    floor_max = np.array([[fmax[0], 0.0, fmax[1]]])
    bmin = np.asarray(frame.box_min, float).reshape(-1, 3)
    bmax = np.asarray(frame.box_max, float).reshape(-1, 3)
    return (np.vstack([floor_min, bmin]).astype(np.float32),
            np.vstack([floor_max, bmax]).astype(np.float32))


def boxes_in_frustum(planes: np.ndarray, bmin: np.ndarray, bmax: np.ndarray) -> np.ndarray:
    """Boolean (B,): boxes not entirely on the outer side of any of the inward ``planes``.

    Conservative (a box near a frustum corner may pass): each plane is tested at the
    box corner farthest along its normal.
    """
    n, d = planes[:, :3], planes[:, 3]                        # (6, 3), (6,)
    pos = n[:, None, :] > 0                                   # (6, 1, 3)
    far_corner = np.where(pos, bmax[None].astype(float), bmin[None].astype(float))  # (6, B, 3)
    dist = np.einsum("pbk,pk->pb", far_corner, n) + d[:, None]
    return np.all(dist >= -1e-6, axis=0)


def near_boxes(eye, near_reach: float, bmin: np.ndarray, bmax: np.ndarray) -> bool:
    """True when point ``eye`` lies within ``near_reach`` of any box (inside one included).

    The shadow pass culls the boxes' back faces only for a light outside every box by
    more than its near plane's reach (``RenderSettings.shadow_cull``): from outside, a
    closed box's front faces cover its back ones; from inside, or with the near plane
    cutting the front faces away, the back faces are what keeps the light in.

    Parameters
    ----------
    eye : array_like, shape (3,)
        The shadow camera's position (the light's apex).
    near_reach : float
        Farthest distance of the near plane's corners from ``eye``.
    bmin, bmax : ndarray, shape (B, 3)
        The boxes (:func:`frame_boxes`).

    Returns
    -------
    bool
    """
    e = np.asarray(eye, float)
    lo, hi = bmin.astype(float) - near_reach, bmax.astype(float) + near_reach
    return bool(np.any(np.all((e >= lo) & (e <= hi), axis=1)))


def near_reach(lv) -> float:
    """How far the near plane's corners of light ``lv``'s shadow camera lie from its apex
    (aspect 1: ``near * sqrt(1 + 2 tan^2(fov / 2))``)."""
    t = 1.0 / float(lv.proj[1, 1])
    return float(lv.near) * float(np.sqrt(1.0 + 2.0 * t * t))


def shadow_eye(lv) -> np.ndarray:
    """The world position of light ``lv``'s shadow camera (from its view matrix: the pose
    the map is drawn from, which the renderer's shadow hysteresis may keep)."""
    v = np.asarray(lv.view, float)
    return -(v[:3, :3].T @ v[:3, 3])


@dataclass
class _Slot:
    key: bytes | None
    last_used: int
    owner: int


class ShadowPass(Pass):
    """One depth map per visible spotlight: ``shadow_map0``, ``shadow_map1``, ...

    Each map is a square depth24 texture of ``settings.shadow_size`` texels, rendered
    through the light's perspective camera (:class:`LightView`) with polygon offset
    :data:`POLYGON_OFFSET`, and left set up for comparison sampling (``<=``, linear
    filtering: a 2x2 PCF per lookup). Lights the renderer culled get no map. With
    ``settings.shadow_cache`` the maps are cached across frames (module docstring).

    Attributes
    ----------
    renders : int
        Shadow maps drawn since the pass was made.
    last_renders, last_hits : int
        Maps drawn / reused from the cache in the last frame.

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
        self.renders = 0
        self.last_renders = 0
        self.last_hits = 0
        self._slots: dict[str, _Slot] = {}
        self._frame_no = 0
        self._aliased = 0                      # shadow_map0.. aliases set last frame
        self._mesh_bounds: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        # shadow_cull: the boxes' back faces culled for lights outside every box
        self.cull = bool(getattr(settings, "shadow_cull", False))
        self.last_culled = 0                   # maps drawn last frame with them culled

    # -- cache ------------------------------------------------------------------------
    def invalidate(self) -> None:
        """Forget every cached map's key (each visible light re-renders next frame)."""
        for s in self._slots.values():
            s.key = None

    def _mesh_bound(self, mesh) -> tuple[np.ndarray, np.ndarray]:
        b = self._mesh_bounds.get(mesh.key)
        if b is None:
            v = np.asarray(mesh.vertices, float).reshape(-1, 3)
            b = (v.min(axis=0), v.max(axis=0)) if len(v) else (np.zeros(3), np.zeros(3))
            self._mesh_bounds[mesh.key] = b
        return b

    def cache_key(self, frame, lv, boxes=None) -> bytes:
        """The cache key of light ``lv``'s map in ``frame`` (module docstring)."""
        bmin, bmax = boxes if boxes is not None else frame_boxes(frame)
        vp = np.asarray(lv.view_proj, np.float64)
        m = vp
        planes = np.array([m[3] + m[0], m[3] - m[0], m[3] + m[1], m[3] - m[1], m[3] + m[2], m[3] - m[2]])
        planes /= np.linalg.norm(planes[:, :3], axis=1, keepdims=True)
        inside = boxes_in_frustum(planes, bmin, bmax)
        h = hashlib.blake2b(digest_size=16)
        h.update(np.asarray(lv.view_proj, np.float32).tobytes())
        h.update(np.int64(self.map_size(lv)).tobytes())
        h.update(np.flatnonzero(inside).astype(np.int64).tobytes())   # order/position
        h.update(bmin[inside].tobytes())
        h.update(bmax[inside].tobytes())
        for mesh in frame.meshes:
            lo, hi = self._mesh_bound(mesh)
            if boxes_in_frustum(planes, lo[None], hi[None])[0]:
                h.update(b"\0mesh:" + str(mesh.key).encode())
        return h.digest()

    def _pick_slot(self, owner: int, used: set, capacity: int) -> str:
        for name, s in self._slots.items():        # the slot this light had before
            if s.owner == owner and name not in used:
                return name
        if len(self._slots) < capacity:
            k = 0
            while f"shadow_cache{k}" in self._slots:
                k += 1
            name = f"shadow_cache{k}"
            self._slots[name] = _Slot(None, -1, owner)
            return name
        free = [(s.last_used, name) for name, s in self._slots.items() if name not in used]
        return min(free)[1]

    # -- drawing ----------------------------------------------------------------------
    def map_size(self, lv) -> int:
        """Side of light ``lv``'s map: its own fitted size, else ``settings.shadow_size``."""
        return int(lv.shadow_size or self.settings.shadow_size)

    def cull_for(self, lv, boxes) -> bool:
        """Whether light ``lv``'s map is drawn with the boxes' back faces culled: with
        ``RenderSettings.shadow_cull``, for a light outside every box by more than its
        near plane's reach (:func:`near_boxes`); the same map either way but at texels
        where two faces tie, with less shading. Every box counts, in the shadow frustum
        or not (conservative), so the choice is not part of the cache key: a box that
        comes near the light from outside the frustum draws nothing into the map."""
        return self.cull and not near_boxes(shadow_eye(lv), near_reach(lv), *boxes)

    def _draw(self, view, lv, target: str, cull: bool = False) -> None:
        side = self.map_size(lv)
        size = (side, side)
        tex = self.targets.ensure(target, size, 1, DEPTH)
        fbo = self.targets.framebuffer((), target)
        fbo.use()
        fbo.clear(depth=1.0)
        set_uniforms(self.prog, u_light_view_proj=lv.view_proj)
        view.scene.draw(self.prog, cull_boxes=cull)
        self.last_culled += int(cull)
        tex.compare_func = "<="      # sampler2DShadow: 1 where lit
        tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
        self.renders += 1
        self.last_renders += 1

    def execute(self, frame, view):
        """Render (or reuse from the cache) the depth map of every light in ``view.lights``.

        The polygon offset and depth test are restored even if drawing fails."""
        ctx = self.ctx
        self.last_renders = self.last_hits = self.last_culled = 0
        self._frame_no += 1
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "<"
        ctx.polygon_offset = POLYGON_OFFSET
        try:
            if getattr(self.settings, "shadow_cache", True):
                self._execute_cached(frame, view)
            else:
                boxes = frame_boxes(frame) if self.cull and view.lights else None
                for lv in view.lights:
                    self._draw(view, lv, lv.shadow_map, self.cull_for(lv, boxes))
        finally:
            ctx.polygon_offset = (0.0, 0.0)
            ctx.disable(moderngl.DEPTH_TEST)

    def _execute_cached(self, frame, view) -> None:
        lights = view.lights
        owners = {id(l): j for j, l in enumerate(frame.spotlights)}
        boxes = frame_boxes(frame) if lights else None
        keys = [self.cache_key(frame, lv, boxes) for lv in lights]
        by_key = {s.key: name for name, s in self._slots.items() if s.key is not None}
        capacity = len(lights) + SPARE_SLOTS
        used: set = set()
        assigned: list[str | None] = [None] * len(lights)
        for i, k in enumerate(keys):                 # hits first: they keep their slot
            name = by_key.get(k)
            if name is not None and name not in used:
                assigned[i] = name
                used.add(name)
                self.last_hits += 1
        for i, lv in enumerate(lights):
            owner = owners.get(id(lv.light), -1 - i)
            if assigned[i] is None:
                name = self._pick_slot(owner, used, capacity)
                used.add(name)
                assigned[i] = name
                self._slots[name].key = None         # stays invalid if drawing fails
                self._draw(view, lv, name, self.cull_for(lv, boxes))
                self._slots[name].key = keys[i]
            s = self._slots[assigned[i]]
            s.last_used, s.owner = self._frame_no, owner
        # visible light i's map under its usual name
        for i, lv in enumerate(lights):
            self.targets.alias(lv.shadow_map, assigned[i])
        for i in range(len(lights), self._aliased):
            self.targets.unalias(shadow_map_name(i))
        self._aliased = len(lights)
        # shrink to capacity, least recently used first
        while len(self._slots) > capacity:
            name = min((s.last_used, n) for n, s in self._slots.items() if n not in used)[1]
            self._slots.pop(name)
            self.targets.discard(name)

    def release(self):
        """Free the shader program (cache slots are targets: the pool frees them)."""
        self.prog.release()

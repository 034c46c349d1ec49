"""GPU geometry: instanced boxes, cached triangle meshes, a fullscreen triangle, cone volumes.

Boxes (level geometry, bodies, the floor) are one unit cube from
``trimesh.creation.box`` drawn instanced with per-instance (min, max, colour), so a
level of hundreds of boxes is one draw call. Triangle meshes are uploaded once per
``Mesh.key`` and drawn through the same program as a single instance whose box is
the unit cube itself (min = -0.5, max = +0.5 maps a vertex to itself).
"""

from __future__ import annotations

import moderngl
import numpy as np
import trimesh

from umbra.engine.frame import FrameDescription, Mesh

FLOOR_THICKNESS = 0.1  # the floor is a slab below y = 0 so it is closed for shadow maps
_IDENTITY_INSTANCE = np.array([-0.5, -0.5, -0.5, 0.5, 0.5, 0.5], np.float32)

# Vertex layout of every scene mesh: position, normal (flat, per face).
SCENE_FORMAT = "3f 3f"
SCENE_ATTRS = ("in_position", "in_normal")
INSTANCE_FORMAT = "3f 3f 3f/i"
INSTANCE_ATTRS = ("i_min", "i_max", "i_color")


def flat_vertices(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(3F, 6) float32 of position + face normal: no shared vertices, so edges stay sharp."""
    v = np.asarray(vertices, np.float64)[np.asarray(faces, np.int64)]  # (F, 3, 3)
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.divide(n, length, out=np.zeros_like(n), where=length > 0)
    out = np.concatenate([v, np.repeat(n[:, None, :], 3, axis=1)], axis=2)
    return out.reshape(-1, 6).astype(np.float32)


def unit_box() -> np.ndarray:
    """Flat-shaded unit cube centred at the origin (trimesh primitive), (36, 6) float32."""
    box = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    return flat_vertices(box.vertices, box.faces)


def cone_volume(segments: int = 24) -> np.ndarray:
    """A closed cone of height 1 and base radius 1 around +z, apex at the origin, (N, 3) float32.

    Scaled by (R tan(alpha), R tan(alpha), R) it bounds a spotlight's lit volume (cone
    cut by the ball of radius R: every point of it has 0 <= z <= R). The polygonal rim
    is pushed out by 1/cos(pi/segments) so the polygon circumscribes the circle.
    """
    k = 1.0 / np.cos(np.pi / segments)
    a = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    rim = np.column_stack([k * np.cos(a), k * np.sin(a), np.ones(segments)])
    apex, centre = np.zeros(3), np.array([0.0, 0.0, 1.0])
    tris = []
    for i in range(segments):  # a handful of triangles built once, not per pixel
        j = (i + 1) % segments
        tris += [apex, rim[j], rim[i], centre, rim[i], rim[j]]
    return np.array(tris, np.float32)


FULLSCREEN = np.array([-1.0, -1.0, 3.0, -1.0, -1.0, 3.0], np.float32)


class SceneGeometry:
    """The frame's geometry on the GPU, shared by the shadow and G-buffer passes.

    Parameters
    ----------
    ctx : moderngl.Context
    """

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.box_vbo = ctx.buffer(unit_box().tobytes())
        self.instances = ctx.buffer(reserve=64 * 36)
        self.n_instances = 0
        # The instances the camera's view draws: all of them, or (a frame with boxes
        # hidden from the camera) a second buffer without those.
        self.seen = ctx.buffer(reserve=64 * 36)
        self.n_seen = None      # None: the view draws ``instances``
        self._meshes: dict[str, tuple[moderngl.Buffer, moderngl.Buffer]] = {}
        self._vaos: dict[tuple, moderngl.VertexArray] = {}
        self._mesh_list: list[str] = []

    def update(self, frame: FrameDescription) -> None:
        """Upload this frame's box instances (level boxes + floor slab) and any new meshes."""
        fmin, fmax = np.asarray(frame.floor_min, float), np.asarray(frame.floor_max, float)
        floor = np.array([[fmin[0], -FLOOR_THICKNESS, fmin[1], fmax[0], 0.0, fmax[1],
                           *np.asarray(frame.floor_color, float)]])
        bmin = np.asarray(frame.box_min, float).reshape(-1, 3)
        bmax = np.asarray(frame.box_max, float).reshape(-1, 3)
        bcol = np.asarray(frame.box_color, float).reshape(-1, 3)
        data = np.vstack([floor, np.hstack([bmin, bmax, bcol])]).astype(np.float32)
        raw = data.tobytes()
        if len(raw) > self.instances.size:
            self.instances.orphan(2 * len(raw))
            # buffer identity is unchanged by orphan(); VAOs stay valid
        self.instances.write(raw)
        self.n_instances = len(data)
        hidden = frame.camera_hidden
        self.n_seen = None
        if hidden is not None and np.any(hidden):
            keep = np.concatenate([[True], ~np.asarray(hidden, bool).reshape(-1)])
            raw = data[keep].tobytes()
            if len(raw) > self.seen.size:
                self.seen.orphan(2 * len(raw))
            self.seen.write(raw)
            self.n_seen = int(keep.sum())
        self._mesh_list = []
        for mesh in frame.meshes:
            self._upload_mesh(mesh)
            self._mesh_list.append(mesh.key)
        # A frame lists all the level's meshes, so a key it lacks belongs to a level before
        # a reload (a mesh edited or removed): free its buffers and vertex arrays.
        for key in set(self._meshes) - set(self._mesh_list):
            self._release_mesh(key)

    def _release_mesh(self, key: str) -> None:
        for vkey in [k for k in self._vaos if k[1] == key]:
            self._vaos.pop(vkey).release()
        vbo, inst = self._meshes.pop(key)
        vbo.release(), inst.release()

    def _upload_mesh(self, mesh: Mesh) -> None:
        if mesh.key in self._meshes:
            return
        vbo = self.ctx.buffer(flat_vertices(mesh.vertices, mesh.faces).tobytes())
        inst = self.ctx.buffer(np.concatenate([_IDENTITY_INSTANCE,
                                               np.asarray(mesh.color, np.float32)]).tobytes())
        self._meshes[mesh.key] = (vbo, inst)

    def _vao(self, prog: moderngl.Program, key: str | None, seen: bool = False) -> moderngl.VertexArray:
        vkey = (prog.glo, key, seen)
        vao = self._vaos.get(vkey)
        if vao is None:
            if key is None:
                vbo, inst = self.box_vbo, (self.seen if seen else self.instances)
            else:
                vbo, inst = self._meshes[key]
            names = set(prog)  # attributes the program actually uses
            attrs = [a if a in names else None for a in SCENE_ATTRS]
            iattrs = [a if a in names else None for a in INSTANCE_ATTRS]
            vao = self.ctx.vertex_array(prog, [
                (vbo, _skip_format(SCENE_FORMAT, attrs), *[a for a in attrs if a]),
                (inst, _skip_format(INSTANCE_FORMAT, iattrs), *[a for a in iattrs if a]),
            ])
            self._vaos[vkey] = vao
        return vao

    def draw(self, prog: moderngl.Program, camera: bool = False, cull_boxes: bool = False) -> None:
        """Draw every box instance and mesh with ``prog`` (uniforms already set); with
        ``camera``, leave out the boxes the frame hides from the camera's view
        (``FrameDescription.camera_hidden``: the G-buffer pass); with ``cull_boxes``, the
        boxes' back faces culled (closed and wound outward, their front faces hide
        them), the meshes' faces all drawn (a mesh file may be open or wound either way)."""
        if cull_boxes:
            self.ctx.enable(moderngl.CULL_FACE)
            self.ctx.cull_face = "back"
        try:
            if camera and self.n_seen is not None:
                self._vao(prog, None, True).render(moderngl.TRIANGLES, instances=self.n_seen)
            elif self.n_instances:
                self._vao(prog, None).render(moderngl.TRIANGLES, instances=self.n_instances)
        finally:
            if cull_boxes:
                self.ctx.disable(moderngl.CULL_FACE)
        for key in self._mesh_list:
            self._vao(prog, key).render(moderngl.TRIANGLES, instances=1)

    def release(self) -> None:
        for vao in self._vaos.values():
            vao.release()
        for vbo, inst in self._meshes.values():
            vbo.release(), inst.release()
        self.box_vbo.release(), self.instances.release(), self.seen.release()


def _skip_format(fmt: str, attrs: list) -> str:
    """Turn unused attributes of ``fmt`` into padding (``3f`` -> ``12x``)."""
    parts = fmt.split()
    out = []
    for part, used in zip(parts, attrs):
        base, _, div = part.partition("/")
        if used:
            out.append(base)
        else:
            out.append(f"{int(base[:-1]) * 4}x")
    return " ".join(out) + (("/" + parts[-1].partition("/")[2]) if "/" in parts[-1] else "")


def fullscreen_vao(ctx: moderngl.Context, prog: moderngl.Program) -> moderngl.VertexArray:
    """A VAO drawing one triangle that covers the screen (attribute ``in_ndc``)."""
    vbo = ctx.buffer(FULLSCREEN.tobytes())
    return ctx.vertex_array(prog, [(vbo, "2f", "in_ndc")])

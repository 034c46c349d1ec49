"""The ``[[mesh]]`` tables of a level: mesh files read as untrusted input.

Level files are shared between people, so a mesh file must lie inside the level's folder
(:func:`mesh_path`), is refused over :data:`~umbra.game.level.limits.MAX_MESH_BYTES` before it
is read and over :data:`~umbra.game.level.limits.MAX_MESH_TRIANGLES` before it is parsed
(:func:`count_triangles` reads the count from the file's header or face lines), and is
parsed by trimesh from its bytes in memory, so it cannot make the loader open other
files (an OBJ's material library, a glTF's external buffers).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from umbra.game.level.checker import Checker
from umbra.game.level.limits import (
    DEFAULT_MESH_COLOR,
    MAX_MESH_BYTES,
    MAX_MESH_TRIANGLES,
    MAX_PATH_LENGTH,
    MESH_SUFFIXES,
)
from umbra.game.level.model import MeshInstance, read_only

_MESH_KEYS = ("name", "file", "position", "yaw", "scale", "color")


def read_meshes(ck: Checker, doc: dict, names, path: Path) -> list:
    """The ``[[mesh]]`` tables that passed, as :class:`MeshInstance` (world vertices)."""
    meshes = []
    for i, t in enumerate(ck.table_array(doc, "mesh")):
        p = f"mesh[{i}]"
        n0 = len(ck.errors)
        ck.keys(t, p, _MESH_KEYS, required=("name", "file", "position"))
        nm = ck.string(t, "name", p)
        file = ck.string(t, "file", p, max_len=MAX_PATH_LENGTH)
        pos = ck.vec(t, "position", p, 3)
        yaw = ck.number(t, "yaw", p, 0.0, ge=-360.0, le=360.0)
        scale = ck.number(t, "scale", p, 1.0, gt=0.0, le=1000.0)
        col = ck.color(t, "color", p, DEFAULT_MESH_COLOR)
        names.claim(nm, p)
        verts = faces = None
        mpath = None
        if file is not None:
            mpath = mesh_path(ck, path, file, f"{p}.file")
            if mpath is not None:
                verts, faces = load_mesh(ck, mpath, f"{p}.file", file)
        if pos is not None:
            ck.place_since(n0, ("point", (pos[0], pos[2])))
        if len(ck.errors) == n0 and verts is not None:
            c, s = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
            # Rotation about +y by `yaw` (right-hand rule), then scale, then translate.
            rot = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
            world_v = (verts * scale) @ rot.T + pos
            meshes.append(MeshInstance(name=nm, path=mpath, position=read_only(pos),
                                       yaw=math.radians(yaw), scale=scale, color=read_only(col),
                                       vertices=read_only(world_v), faces=read_only(faces, np.int64)))
    return meshes


def mesh_path(ck: Checker, level_path: Path, file: str, p: str):
    """The mesh file a level names, which must lie inside the level's folder.

    Level files are shared, so a level may not make the loader open files elsewhere:
    an absolute path, or one whose ``..`` or symbolic links lead out of the folder, is an
    error. Returns the path (as written, under the level's folder) or None."""
    pure = Path(file)
    if pure.is_absolute() or file.startswith(("/", "\\")) or (len(file) > 1 and file[1] == ":"):
        ck.err(p, f"mesh file {file!r} is an absolute path; give a path relative to the "
                  f"level's folder")
        return None
    folder = level_path.parent
    target = folder / pure
    try:
        inside = target.resolve().is_relative_to(folder.resolve())
    except (OSError, RuntimeError):   # a symlink loop
        inside = False
    if not inside:
        ck.err(p, f"mesh file {file!r} lies outside the level's folder ({folder}); mesh "
                  f"files must be inside it")
        return None
    return target


def count_triangles(data: bytes, suffix: str) -> int | None:
    """Triangles a mesh file declares, read from its header or face records without
    parsing it (None when the format does not say). Cheap: no vertex is decoded."""
    import json
    import re
    import struct

    try:
        if suffix == ".obj":
            # Each face line "f a b c d ..." is (corners - 2) triangles.
            n = 0
            for m in re.finditer(rb"(?m)^[ \t]*f[ \t]+([^\r\n#]*)", data):
                n += max(len(m.group(1).split()) - 2, 1)
            return n
        if suffix == ".stl":
            if data[:5].lower() == b"solid" and b"facet" in data[:4096]:
                return data.count(b"facet normal")
            return struct.unpack_from("<I", data, 80)[0] if len(data) >= 84 else 0
        if suffix == ".ply":
            m = re.search(rb"element[ \t]+face[ \t]+(\d+)", data[:65536])
            return int(m.group(1)) if m else None
        if suffix == ".off":
            lines = [ln for ln in data[:65536].splitlines()
                     if ln.strip() and not ln.lstrip().startswith(b"#")]
            head = lines[0].split()
            counts = head[1:] if head[0].upper().endswith(b"OFF") and len(head) > 1 else \
                lines[1].split()
            return int(counts[1])
        if suffix in (".glb", ".gltf"):
            if suffix == ".glb":
                length, kind = struct.unpack_from("<I4s", data, 12)
                doc = json.loads(data[20:20 + length]) if kind == b"JSON" else {}
            else:
                doc = json.loads(data)
            acc = doc.get("accessors", [])
            n = 0
            for mesh in doc.get("meshes", []):
                for prim in mesh.get("primitives", []):
                    k = prim.get("indices", prim.get("attributes", {}).get("POSITION"))
                    if isinstance(k, int) and 0 <= k < len(acc):
                        n += int(acc[k].get("count", 0)) // 3
            return n
    except (ValueError, IndexError, KeyError, struct.error, TypeError, AttributeError):
        return None   # malformed header: trimesh reports it
    return None


def load_mesh(ck: Checker, mesh_path: Path, p: str, file: str):
    if mesh_path.is_dir():
        ck.err(p, f"mesh file {file!r} is a directory ({mesh_path}), not a mesh file")
        return None, None
    if not mesh_path.is_file():
        ck.err(p, f"mesh file {file!r} not found (looked for {mesh_path})")
        return None, None
    if mesh_path.suffix.lower() not in MESH_SUFFIXES:
        ck.err(p, f"mesh file {file!r} is not a supported mesh type "
                  f"({', '.join(MESH_SUFFIXES)})")
        return None, None
    try:
        size = mesh_path.stat().st_size
        if size > MAX_MESH_BYTES:
            ck.err(p, f"mesh file {file!r} is {size} bytes; at most {MAX_MESH_BYTES} bytes "
                      f"({MAX_MESH_BYTES / 2**20:g} MiB) are allowed")
            return None, None
        data = mesh_path.read_bytes()
    except OSError as exc:
        ck.err(p, f"cannot read mesh file {file!r}: {exc.strerror or exc}")
        return None, None
    suffix = mesh_path.suffix.lower()
    declared = count_triangles(data, suffix)
    if declared is not None and declared > MAX_MESH_TRIANGLES:
        ck.err(p, f"mesh file {file!r} has {declared} triangles; at most "
                  f"{MAX_MESH_TRIANGLES} are allowed")
        return None, None
    try:
        import io

        import trimesh

        # From memory, not from the path: trimesh then cannot follow references in the
        # file (OBJ material libraries, glTF external buffers) to other files.
        mesh = trimesh.load(io.BytesIO(data), file_type=suffix[1:], force="mesh")
        verts = np.asarray(mesh.vertices, float).reshape(-1, 3)
        faces = np.asarray(mesh.faces, np.int64).reshape(-1, 3)
    except Exception as exc:  # trimesh raises many types for broken files
        ck.err(p, f"cannot load mesh {file!r}: {type(exc).__name__}: {exc}")
        return None, None
    if len(faces) > MAX_MESH_TRIANGLES:
        ck.err(p, f"mesh file {file!r} has {len(faces)} triangles; at most "
                  f"{MAX_MESH_TRIANGLES} are allowed")
        return None, None
    if len(verts) == 0 or len(faces) == 0:
        ck.err(p, f"mesh {file!r} has no triangles")
        return None, None
    if not np.isfinite(verts).all():
        ck.err(p, f"mesh {file!r} has non-finite vertex coordinates")
        return None, None
    return verts, faces

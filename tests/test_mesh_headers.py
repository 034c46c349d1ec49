"""Every spelling a mesh format allows reaches the same size caps.

``count_triangles`` reads a mesh file's triangle count from its header or face lines so
that an oversized file is refused before trimesh parses it. Each format can say the same
thing several ways (an OBJ face after a tab or with ``v/vt/vn`` corners, CRLF lines, an
ASCII STL or a binary one whose 80-byte header starts with "solid", an OFF count on the
header's line or the next, COFF/NOFF, a glTF primitive with or without indices); a bug
in one spelling let an oversized file through, or refused a small one (issue 19). The
counts are pinned by value, and files of every format, in upper-case suffixes too, are
refused at the cap, by the header before parsing and by the parsed mesh when the header
says nothing."""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest
import trimesh

from umbra.game.level import LevelError, load_level_text
from umbra.game.level import meshes
from umbra.game.level.meshes import count_triangles


@pytest.mark.parametrize("data, n", [
    (b"f 1 2 3\n", 1),
    (b"f\t1 2 3\n", 1),                                 # a tab after the f
    (b"   f 1 2 3\n\tf 1 2 3\n", 2),                      # indented faces
    (b"f 1 2 3 4\r\nf 1 2 3\r\n", 3),                     # CRLF, a quad is two triangles
    (b"f 1/1/1 2/2/2 3/3/3 4/4/4 5/5/5\n", 3),          # v/vt/vn corners, a pentagon
    (b"f 1//1 2//2 3//3\n", 1),
    (b"f 1 2 3 # f 4 5 6 7\n", 1),                       # a comment after the corners
    (b"fo 1 2 3\nvf 1 2 3\n#f 1 2 3\n", 0),              # not face lines
    (b"v 0 0 0\nf 1 2 3", 1),                            # no newline at the end
])
def test_obj_face_lines_in_every_spelling(data, n):
    assert count_triangles(data, ".obj") == n


def _binary_stl(n: int, header: bytes = b"") -> bytes:
    return header.ljust(80, b" ") + struct.pack("<I", n) + b"\x00" * (50 * n)


def test_stl_ascii_and_binary_counts():
    ascii_stl = b"solid x\n" + b"facet normal 0 0 1\nouter loop\nendloop\nendfacet\n" * 5 + b"endsolid x\n"
    assert count_triangles(ascii_stl, ".stl") == 5
    assert count_triangles(b"SOLID x\n" + ascii_stl[8:], ".stl") == 5     # the keyword in capitals
    # Binary files whose 80-byte header happens to start with "solid" (many exporters).
    assert count_triangles(_binary_stl(7, b"solid exported by a tool"), ".stl") == 7
    assert count_triangles(_binary_stl(3), ".stl") == 3
    assert count_triangles(struct.pack("<I", 4_000_000_000).rjust(84, b" "), ".stl") == 4_000_000_000
    assert count_triangles(b" " * 83, ".stl") == 0              # too short for a count


def test_ply_counts_from_ascii_and_binary_headers():
    head = b"ply\nformat %s 1.0\nelement vertex 8\nproperty float x\nelement face 12\n" \
           b"property list uchar int vertex_indices\nend_header\n"
    assert count_triangles(head % b"ascii", ".ply") == 12
    assert count_triangles(head % b"binary_little_endian" + b"\x00\x01" * 40, ".ply") == 12
    assert count_triangles(b"ply\nformat ascii 1.0\nelement   face\t9\nend_header\n", ".ply") == 9
    assert count_triangles(b"ply\nformat ascii 1.0\nelement vertex 3\nend_header\n", ".ply") is None


@pytest.mark.parametrize("data, n", [
    (b"OFF\n8 12 0\n", 12), (b"OFF 8 12 0\n", 12), (b"off\n8 5 0\n", 5),
    (b"COFF\n8 6 0\n", 6), (b"NOFF\n8 7 0\n", 7), (b"# made by hand\n\nOFF\n# counts\n8 9 0\n", 9),
    (b"STOFF 8 10 0\n", 10), (b"off 8 4 0\n", 4),
])
def test_off_counts_on_the_header_line_or_the_next(data, n):
    assert count_triangles(data, ".off") == n


def _gltf(prims: list[dict], accessors: list[dict]) -> dict:
    return {"asset": {"version": "2.0"}, "accessors": accessors,
            "meshes": [{"primitives": prims[:1]}, {"primitives": prims[1:]}]}


def _glb(doc: dict, kind: bytes = b"JSON") -> bytes:
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    return b"glTF" + struct.pack("<II", 2, 20 + len(js)) + struct.pack("<I4s", len(js), kind) + js


def test_gltf_and_glb_count_indices_or_positions_over_every_mesh():
    acc = [{"count": 36}, {"count": 24}, {"count": 9}]
    doc = _gltf([{"indices": 0, "attributes": {"POSITION": 1}},      # 36 indices: 12
                 {"indices": 7, "attributes": {}},                   # a bad index: nothing
                 {"attributes": {"POSITION": 2}}], acc)              # no indices: 9 / 3
    assert count_triangles(json.dumps(doc).encode(), ".gltf") == 15
    assert count_triangles(_glb(doc), ".glb") == 15
    assert count_triangles(_glb(doc, b"BIN\x00"), ".glb") == 0         # no JSON chunk first
    assert count_triangles(b"glTF\x02\x00", ".glb") is None            # truncated header


# -- the caps, reached from every format ------------------------------------------------
LEVEL = """
[level]
name = "m"
[world]
min = [0.0, 0.0]
max = [20.0, 10.0]
[player]
start = [1.0, 1.0]
[exit]
min = [18.0, 8.0]
max = [19.5, 9.5]
[[mesh]]
name = "box"
file = "{file}"
position = [10.0, 0.0, 5.0]
"""

FORMATS = [("obj", {}), ("stl", {}), ("stl_ascii", {}), ("ply", {}), ("ply", {"encoding": "ascii"}),
           ("off", {}), ("glb", {}), ("gltf", {"embed_buffers": True})]


def _mesh_file(tmp_path, ft, kw, upper=False):
    data = trimesh.creation.box().export(file_type=ft, **kw)      # 12 triangles
    data = data["model.gltf"] if isinstance(data, dict) else data
    data = data.encode() if isinstance(data, str) else data
    suffix = "." + ft.split("_")[0]
    name = f"box_{ft}_{len(kw)}{suffix.upper() if upper else suffix}"
    (tmp_path / name).write_bytes(data)
    return name


def _errors(tmp_path, name):
    with pytest.raises(LevelError) as info:
        load_level_text(LEVEL.format(file=name), tmp_path / "m.toml")
    return [e.removeprefix(f"{tmp_path / 'm.toml'}: ") for e in info.value.errors]


@pytest.mark.parametrize("ft, kw", FORMATS)
@pytest.mark.parametrize("upper", [False, True])
def test_every_format_is_refused_at_the_triangle_cap_before_parsing(tmp_path, monkeypatch, ft, kw, upper):
    name = _mesh_file(tmp_path, ft, kw, upper)
    monkeypatch.setattr(meshes, "MAX_MESH_TRIANGLES", 11)
    monkeypatch.setattr(trimesh, "load", lambda *a, **k: pytest.fail("parsed"))
    assert _errors(tmp_path, name) == [
        f"mesh[0].file: mesh file '{name}' has 12 triangles; at most 11 are allowed"]


@pytest.mark.parametrize("ft, kw", FORMATS)
def test_every_format_loads_at_exactly_the_cap(tmp_path, monkeypatch, ft, kw):
    name = _mesh_file(tmp_path, ft, kw, upper=ft in ("glb", "off"))
    monkeypatch.setattr(meshes, "MAX_MESH_TRIANGLES", 12)
    lv = load_level_text(LEVEL.format(file=name), tmp_path / "m.toml")
    assert lv.meshes[0].faces.shape == (12, 3)
    np.testing.assert_allclose(lv.meshes[0].vertices.min(axis=0), [9.5, -0.5, 4.5])


@pytest.mark.parametrize("ft, kw", FORMATS)
def test_a_header_that_says_nothing_still_meets_the_cap_after_parsing(tmp_path, monkeypatch, ft, kw):
    name = _mesh_file(tmp_path, ft, kw)
    monkeypatch.setattr(meshes, "MAX_MESH_TRIANGLES", 11)
    monkeypatch.setattr(meshes, "count_triangles", lambda data, suffix: None)
    assert _errors(tmp_path, name) == [
        f"mesh[0].file: mesh file '{name}' has 12 triangles; at most 11 are allowed"]


@pytest.mark.parametrize("ft, kw", FORMATS)
def test_every_format_in_capitals_is_refused_over_the_byte_cap(tmp_path, monkeypatch, ft, kw):
    name = _mesh_file(tmp_path, ft, kw, upper=True)
    size = (tmp_path / name).stat().st_size
    monkeypatch.setattr(meshes, "MAX_MESH_BYTES", size - 1)
    assert _errors(tmp_path, name) == [
        f"mesh[0].file: mesh file '{name}' is {size} bytes; at most {size - 1} bytes "
        f"({(size - 1) / 2**20:g} MiB) are allowed"]
    monkeypatch.setattr(meshes, "MAX_MESH_BYTES", size)
    assert load_level_text(LEVEL.format(file=name), tmp_path / "m.toml").meshes[0].faces.shape == (12, 3)

"""Level files are untrusted: mesh paths stay in the level's folder, sizes and arrays are capped."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

import umbra.game.level.checker as checker
import umbra.game.level.loader as loader
import umbra.game.level.meshes as meshes
import umbra.game.level.sections as sections
from umbra.game.level import LevelError, load_level
from umbra.game.level.meshes import count_triangles as _count_triangles

LEVELS = Path(__file__).parent.parent / "levels"
STATUE = LEVELS / "meshes" / "statue.obj"

BASE = """
[level]
name = "limits"
[world]
min = [0.0, 0.0]
max = [20.0, 12.0]
[player]
start = [2.0, 2.0]
[exit]
min = [17.0, 9.0]
max = [19.5, 11.5]
"""


def mesh_level(tmp_path, file, copy_statue=True):
    if copy_statue:
        (tmp_path / "meshes").mkdir(exist_ok=True)
        shutil.copy(STATUE, tmp_path / "meshes" / "statue.obj")
    p = tmp_path / "lv.toml"
    p.write_text(BASE + f'[[mesh]]\nname = "m"\nfile = "{file}"\nposition = [10.0, 0.0, 6.0]\n')
    return p


def error_text(path):
    with pytest.raises(LevelError) as info:
        load_level(path)
    return str(info.value)


def test_mesh_inside_the_folder_loads(tmp_path):
    lv = load_level(mesh_level(tmp_path, "meshes/statue.obj"))
    assert len(lv.meshes[0].faces) == 152
    assert lv.meshes[0].path == tmp_path / "meshes" / "statue.obj"


def test_dotdot_that_stays_inside_is_fine(tmp_path):
    assert load_level(mesh_level(tmp_path, "meshes/../meshes/statue.obj")).meshes


def test_symlink_out_of_the_folder_is_refused(tmp_path):
    lvdir = tmp_path / "lv"
    lvdir.mkdir()
    (lvdir / "link.obj").symlink_to(STATUE)
    text = error_text(mesh_level(lvdir, "link.obj", copy_statue=False))
    assert "mesh[0].file: mesh file 'link.obj' lies outside the level's folder" in text


def test_absolute_mesh_path_is_refused(tmp_path):
    text = error_text(mesh_level(tmp_path, str(STATUE)))
    assert "is an absolute path; give a path relative to the level's folder" in text


def test_mesh_file_over_the_size_limit_is_refused_before_reading(tmp_path, monkeypatch):
    monkeypatch.setattr(meshes, "MAX_MESH_BYTES", 1000)
    read, orig = [], Path.read_bytes
    monkeypatch.setattr(Path, "read_bytes", lambda self: read.append(self) or orig(self))
    text = error_text(mesh_level(tmp_path, "meshes/statue.obj"))
    size = STATUE.stat().st_size
    assert f"mesh[0].file: mesh file 'meshes/statue.obj' is {size} bytes; at most 1000" in text
    assert not [p for p in read if p.suffix == ".obj"]


def test_mesh_over_the_triangle_limit_is_refused_before_parsing(tmp_path, monkeypatch):
    monkeypatch.setattr(meshes, "MAX_MESH_TRIANGLES", 100)
    import trimesh

    monkeypatch.setattr(trimesh, "load", lambda *a, **k: pytest.fail("parsed"))
    text = error_text(mesh_level(tmp_path, "meshes/statue.obj"))
    assert "has 152 triangles; at most 100 are allowed" in text


def test_triangle_count_from_headers():
    assert _count_triangles(STATUE.read_bytes(), ".obj") == 152
    assert _count_triangles(b"v 0 0 0\nf 1 2 3 4 5\n f 1 2 3\n# f 1 2 3\n", ".obj") == 4
    assert _count_triangles(b"OFF\n4 7 0\n", ".off") == 7
    import struct
    assert _count_triangles(b" " * 80 + struct.pack("<I", 12), ".stl") == 12
    assert _count_triangles(b"\x00" * 10, ".ply") is None


def test_level_file_over_the_size_limit(tmp_path, monkeypatch):
    monkeypatch.setattr(loader, "MAX_LEVEL_BYTES", 100)
    p = tmp_path / "big.toml"
    p.write_text(BASE)
    assert "a level file may be at most" in error_text(p)


@pytest.mark.parametrize("key,table", [("box", 'name = "b{i}"\nmin = [{x}, 0.0, 5.0]\n'
                                               'max = [{x1}, 1.0, 6.0]\n'),
                                       ("lamp", 'name = "l{i}"\nposition = [{x}, 3.0, 5.0]\n'
                                                'direction = [0.0, -1.0, 0.0]\n'
                                                'outer_angle = 30.0\nrange = 5.0\n'
                                                'intensity = 1.0\n')])
def test_array_of_tables_cap(tmp_path, monkeypatch, key, table):
    monkeypatch.setitem(checker.MAX_ARRAY, key, 3)
    text = BASE + "".join(f"[[{key}]]\n" + table.format(i=i, x=5.0 + i, x1=5.5 + i)
                          for i in range(4))
    p = tmp_path / "lv.toml"
    p.write_text(text)
    assert f"{key}: 4 [[{key}]] tables; at most 3 are allowed" in error_text(p)
    p.write_text(BASE + "".join(f"[[{key}]]\n" + table.format(i=i, x=5.0 + i, x1=5.5 + i)
                                for i in range(3)))
    load_level(p)


def test_patrol_point_cap(tmp_path, monkeypatch):
    monkeypatch.setattr(sections, "MAX_PATROL_POINTS", 3)
    p = tmp_path / "lv.toml"
    p.write_text(BASE + '[[guard]]\nname = "g"\npatrol = [[3.0, 8.0], [4.0, 8.0], [5.0, 8.0], '
                        '[6.0, 8.0]]\n')
    assert "guard[0].patrol: 4 patrol points; at most 3 are allowed" in error_text(p)

"""The scene's GPU geometry keeps only the current level's meshes (a reload frees the old)."""

from __future__ import annotations

import shutil

from umbra.engine.gl.geometry import SceneGeometry
from umbra.game.level import load_level
from umbra.game.view.scene import build_frame, default_camera
from umbra.paths import resolve_level


def _frame(level):
    return build_frame(level, default_camera(level), 0.0)


def test_a_reload_that_moves_a_mesh_frees_the_old_mesh_buffers(gl_ctx, tmp_path):
    src = resolve_level("courtyard")
    shutil.copytree(src.parent / "meshes", tmp_path / "meshes")
    path = tmp_path / "courtyard.toml"
    text = src.read_text()
    path.write_text(text)
    before = load_level(path)
    geo = SceneGeometry(gl_ctx)
    geo.update(_frame(before))
    prog = gl_ctx.program(
        vertex_shader="#version 330\nin vec3 in_position; in vec3 i_min; in vec3 i_max;\n"
                      "void main() { gl_Position = vec4(mix(i_min, i_max, in_position), 1.0); }",
        fragment_shader="#version 330\nout vec4 c; void main() { c = vec4(1.0); }")
    fbo = gl_ctx.simple_framebuffer((8, 8))
    fbo.use()
    geo.draw(prog)          # builds the vertex arrays of every mesh
    (old_key,) = [m.key for m in _frame(before).meshes]
    old_vbo, old_inst = geo._meshes[old_key]
    old_vaos = [v for k, v in geo._vaos.items() if k[1] == old_key]
    assert old_vaos

    path.write_text(text.replace("position = [15.0, 0.0, 11.0]", "position = [15.5, 0.0, 11.0]"))
    after = load_level(path)
    (new_key,) = [m.key for m in _frame(after).meshes]
    assert new_key != old_key
    geo.update(_frame(after))
    geo.draw(prog)
    assert set(geo._meshes) == {new_key}
    assert all(k[1] in (None, new_key) for k in geo._vaos)
    for obj in (old_vbo, old_inst, *old_vaos):
        assert type(obj.mglo).__name__ == "InvalidObject"     # released
    # The same level again keeps its buffers (no upload every frame).
    kept = geo._meshes[new_key]
    geo.update(_frame(after))
    assert geo._meshes[new_key] is kept
    geo.release()
    prog.release()
    # fbo is left alive: it is still bound, and releasing a bound framebuffer leaves
    # moderngl binding the deleted name on the next framebuffer creation
    # (GL_INVALID_OPERATION in whichever GL test runs next)

"""The game's render path is OpenGL 4.1 core: every program the game builds is GLSL
``#version 410 core`` and compiles on llvmpipe that way, with and without the packing
extension (macOS has none), whose fallback gives the built-ins' bits; a machine below
4.1 is told in one line which version it has and which it needs."""

from __future__ import annotations

import os

import numpy as np
import pytest

from umbra.engine.gl import shaders
from umbra.engine.gl.settings import PRESETS
from umbra.game.view.window import too_old_message

VARIANTS = [PRESETS[n].with_(width=64, height=48) for n in PRESETS] + [
    PRESETS["medium"].with_(width=64, height=48, vl_scale=4, temporal=False),
    PRESETS["medium"].with_(width=64, height=48, ao_blur=True, vl_filter=1.0, upsample_normals=False),
    PRESETS["baseline"].with_(width=64, height=48, vl_half_res=False, fxaa=True, vl_phase_g=0.4,
                              vl_extinction=0.05, ao_pattern="seed", vl_method="jittered"),
]


def test_too_old_message_names_both_versions():
    assert too_old_message(330, "Mesa Intel HD 3000") == \
        "OpenGL 3.3 found (Mesa Intel HD 3000), OpenGL 4.1 core needed"


@pytest.mark.gl
def test_every_game_shader_compiles_as_glsl_410_core(gl_ctx, monkeypatch, kit):
    if "SDL_VIDEODRIVER" not in os.environ:   # fonts only; never leak into a later window
        monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    import pygame
    pygame.font.init()
    from umbra.engine.cone import Spotlight
    from umbra.engine.frame import Camera
    from umbra.engine.gl.renderer import standard_renderer
    from umbra.game.view.hud import HudLayer

    seen = {}
    real = shaders.program

    def recording(ctx_, vert, frag=None, defines=None, **kw):
        seen[(vert, frag, repr(sorted((defines or {}).items())))] = (vert, frag, defines)
        return real(ctx_, vert, frag, defines, **kw)

    monkeypatch.setattr(shaders, "program", recording)
    lamp = Spotlight(position=(0.0, 3.0, 0.0), direction=(0.1, -1.0, 0.0), outer_angle=0.5,
                     inner_angle=0.3, range=6.0, intensity=5.0)
    frame = kit.frame(Camera(eye=(3.0, 3.0, 5.0), target=(0.0, 0.0, 0.0)),
                      boxes=[[[-0.5, 0, -0.5], [0.5, 1, 0.5]]], spotlights=[lamp])
    big = gl_ctx.simple_framebuffer((2 * VARIANTS[0].width + 1, 2 * VARIANTS[0].height))
    for s in VARIANTS:
        r = standard_renderer(gl_ctx, s)
        r.render(frame)
        r.blit(r.targets.framebuffer(("final",)))          # copy
        for mode in ("sharp", "stretch"):                  # the window pass
            r.upscaler.setting = mode
            r.blit(big)
        r.output_size = big.size                           # shown larger: the AO blur
        r.render(frame)
        r.release()
    big.release()                                          # (not bound: render() moved on)
    HudLayer(gl_ctx, (64, 48), tiled=True).overlay.release()
    HudLayer(gl_ctx, (64, 48), tiled=False).texture.release()
    names = {v for v, _, _ in seen.values()} | {f for _, f, _ in seen.values()}
    assert {"gbuffer.frag", "ao_alchemy.frag", "blur_bilateral.frag", "spot_deferred.frag",
            "volumetric.frag", "vl_accumulate.frag", "cross_filter.frag", "resolve.frag",
            "fxaa.frag", "shadow.frag", "upscale.frag", "hud.frag", "hud_tiles.frag"} <= names
    for vert, frag, defines in seen.values():
        for name in (vert, frag):
            assert shaders.load_source(name, defines).startswith("#version 410 core\n"), name
        # as on a driver without GL_ARB_shading_language_packing: must compile too
        real(gl_ctx, vert, frag, defines, builtin_packing=False).release()


@pytest.mark.gl
def test_packing_fallback_gives_the_builtins_bits(gl_ctx):
    from umbra.engine.gl.geometry import fullscreen_vao

    out = {}
    for builtin in (True, False):
        prog = shaders.program(gl_ctx, "fullscreen.vert", "tests/packing_parity.frag",
                               builtin_packing=builtin)
        tex = gl_ctx.texture((64, 64), 4, dtype="u4")
        fbo = gl_ctx.framebuffer(color_attachments=[tex])
        fbo.use()
        vao = fullscreen_vao(gl_ctx, prog)
        vao.render()
        out[builtin] = np.frombuffer(tex.read(), np.uint32).reshape(64, 64, 4).copy()
        gl_ctx.detect_framebuffer(0).use()   # never release the bound framebuffer
        vao.release(), prog.release(), fbo.release(), tex.release()
    a, b = out[True], out[False]
    half = a[..., 0] & 0x7FFF
    finite = half < 0x7C00
    assert np.array_equal(a[..., 0][finite], b[..., 0][finite])           # pack half
    nan = half > 0x7C00
    assert np.all((b[..., 0][nan] & 0x7FFF) > 0x7C00)                      # NaN stays NaN
    assert np.array_equal(a[..., 1], b[..., 1])                            # pack snorm
    assert np.array_equal(a[..., 2][finite], b[..., 2][finite])           # unpack half
    assert np.array_equal(a[..., 3], b[..., 3])                            # unpack snorm
    assert finite.mean() > 0.4 and (a[..., 0][finite] & 0x7C00 == 0).any()   # subnormals seen

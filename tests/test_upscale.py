"""The window pass (engine/gl/upscale.py): the sharp upscale steepens edges without
leaving the texels' range and leaves noise alone, equal sizes copy, the volumetric
debug view of the effects values shows light, and at the adaptive resolution's settled
scale the AO along a wall base is no more stippled than at window size."""

from __future__ import annotations

import os

import numpy as np
import pytest

from umbra.engine.gl.upscale import Upscaler, upscale_mode

pytestmark = pytest.mark.gl

_FBOS: dict = {}


def _fbo(ctx, size):
    """A framebuffer of ``size``, kept: releasing a bound one leaves moderngl binding a
    deleted name later (GL_INVALID_OPERATION)."""
    if size not in _FBOS:
        _FBOS[size] = ctx.simple_framebuffer(size)
    return _FBOS[size]


def test_upscale_mode_copies_equal_sizes_and_rejects_unknown_settings():
    assert upscale_mode("sharp", (64, 32), (64, 32)) == "copy"
    assert upscale_mode("stretch", (64, 32), (96, 54)) == "stretch"
    with pytest.raises(ValueError, match="upscale must be 'sharp' or 'stretch', got 'nearest'"):
        upscale_mode("nearest", (1, 1), (2, 2))


def test_sharp_is_stretched_below_its_upscale_factor_and_drawn_sharp_from_it():
    # 960x540 from 640x368: 1.5x across (the larger ratio), 1.47x up
    assert upscale_mode("sharp", (640, 368), (960, 540), sharp_from=1.6) == "stretch"
    assert upscale_mode("sharp", (640, 368), (960, 540), sharp_from=1.5) == "sharp"
    assert upscale_mode("sharp", (336, 192), (960, 540), sharp_from=1.6) == "sharp"
    assert upscale_mode("stretch", (336, 192), (960, 540), sharp_from=1.6) == "stretch"
    assert upscale_mode("sharp", (960, 540), (960, 540), sharp_from=1.6) == "copy"
    from umbra.engine.gl.settings import PRESETS, RenderSettings

    assert PRESETS["medium"].upscale_sharp_from == 1.6
    with pytest.raises(ValueError, match="upscale_sharp_from must be >= 1, got 0.5"):
        RenderSettings(upscale_sharp_from=0.5)


def test_a_renderer_draws_the_mode_its_sharp_from_picks(gl_ctx):
    from umbra.engine.gl.renderer import standard_renderer
    from umbra.engine.gl.settings import PRESETS

    out = _fbo(gl_ctx, (96, 54))
    for sharp_from, mode in ((1.6, "stretch"), (1.0, "sharp")):
        r = standard_renderer(gl_ctx, PRESETS["medium"].with_(width=64, height=36,
                                                            upscale_sharp_from=sharp_from))
        try:
            assert r.blit(out) == mode      # 1.5x
        finally:
            r.release()


def _upscaled(ctx, img: np.ndarray, out_size, setting: str, varying: bool = True) -> np.ndarray:
    """``img`` (H, W, 3) floats in 0..1, row 0 at the bottom, drawn into ``out_size``."""
    h, w = img.shape[:2]
    rgba = np.concatenate([img, np.ones((h, w, 1))], axis=-1)
    src = ctx.texture((w, h), 4, (np.clip(rgba, 0, 1) * 255 + 0.5).astype(np.uint8).tobytes())
    src.repeat_x = src.repeat_y = False       # as the renderer's targets
    fbo = _fbo(ctx, tuple(out_size))
    up = Upscaler(ctx, setting, varying=varying)
    try:
        up.draw(fbo, src)
        ow, oh = out_size
        return np.frombuffer(fbo.read(components=3), np.uint8).reshape(oh, ow, 3) / 255.0
    finally:
        up.release(), src.release()


def test_sharp_upscale_steepens_a_step_within_its_range(gl_ctx):
    img = np.full((24, 32, 3), 0.2)
    img[:, 16:] = 0.8                                    # a vertical step
    sharp = _upscaled(gl_ctx, img, (128, 96), "sharp")[..., 0]       # 4x
    soft = _upscaled(gl_ctx, img, (128, 96), "stretch")[..., 0]
    assert sharp.min() >= 0.2 - 1 / 255 and sharp.max() <= 0.8 + 1 / 255   # no ringing
    ramp = lambda a: ((a > 0.25) & (a < 0.75)).sum(axis=1).mean()      # noqa: E731
    assert ramp(soft) >= 3 and ramp(sharp) < 0.75 * ramp(soft)
    assert np.allclose(sharp[:, :56], 0.2, atol=1 / 255) and np.allclose(sharp[:, 72:], 0.8, atol=1 / 255)


def test_sharp_upscale_leaves_a_checker_as_the_stretch_draws_it(gl_ctx):
    # noise-like cells (no gradient across the cell) are not sharpened into dots
    y, x = np.mgrid[0:24, 0:32]
    img = np.repeat((0.3 + 0.4 * ((x + y) % 2))[..., None], 3, axis=-1)
    sharp = _upscaled(gl_ctx, img, (80, 60), "sharp")
    soft = _upscaled(gl_ctx, img, (80, 60), "stretch")
    inner = (slice(4, -4), slice(4, -4))   # (at the border the clamped texels make edges)
    assert np.abs(sharp - soft)[inner].max() <= 2 / 255


@pytest.mark.parametrize("setting", ["sharp", "stretch"])
def test_the_interpolated_source_position_draws_the_fragcoord_picture(gl_ctx, setting):
    # UPSCALE_VARYING: the same places in the source, to float rounding (one level)
    rng = np.random.default_rng(6)
    img = rng.integers(0, 256, (20, 28, 3)) / 255.0
    img[:, 14:] = np.clip(img[:, 14:] + 0.5, 0, 1)            # an edge among the noise
    new = _upscaled(gl_ctx, img, (83, 61), setting, varying=True)
    old = _upscaled(gl_ctx, img, (83, 61), setting, varying=False)
    diff = np.abs(new - old) * 255
    assert diff.max() <= 1.01 and (diff > 0.5).mean() < 0.01


def test_equal_sizes_copy_exactly(gl_ctx):
    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, (24, 32, 3)) / 255.0
    out = _upscaled(gl_ctx, img, (32, 24), "sharp")
    assert np.array_equal(np.round(out * 255), np.round(img * 255))


def test_equal_sizes_blit_the_same_pixels_as_the_copy_draw(gl_ctx):
    rng = np.random.default_rng(4)
    img = rng.integers(0, 256, (24, 32, 4), dtype=np.uint8)
    img[..., 3] = 255        # as the renderer's final (the copy draw writes alpha 1)
    src = gl_ctx.texture((32, 24), 4, img.tobytes())
    src_fbo = gl_ctx.framebuffer(color_attachments=[src])
    fbo = _fbo(gl_ctx, (32, 24))
    out = {}
    try:
        for blit in (True, False):
            up = Upscaler(gl_ctx, "sharp", blit=blit)
            fbo.use()
            fbo.clear(0.0, 0.0, 0.0, 0.0)
            assert up.draw(fbo, src, src_fbo) == "copy"
            out[blit] = np.frombuffer(fbo.read(components=4), np.uint8).reshape(24, 32, 4)
            up.release()
    finally:
        src_fbo.release(), src.release()
    assert np.array_equal(out[True], img) and np.array_equal(out[False], img)


def test_a_viewport_off_the_origin_gets_the_same_picture(gl_ctx):
    rng = np.random.default_rng(5)
    img = rng.integers(0, 256, (12, 16, 3)) / 255.0
    whole = _upscaled(gl_ctx, img, (40, 30), "sharp")
    rgba = np.concatenate([img, np.ones((12, 16, 1))], axis=-1)
    src = gl_ctx.texture((16, 12), 4, (rgba * 255 + 0.5).astype(np.uint8).tobytes())
    src.repeat_x = src.repeat_y = False
    fbo = _fbo(gl_ctx, (60, 50))
    up = Upscaler(gl_ctx, "sharp")
    try:
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 1.0)
        fbo.viewport = (12, 7, 40, 30)
        up.draw(fbo, src)
        out = np.frombuffer(fbo.read(viewport=(12, 7, 40, 30), components=3), np.uint8)
    finally:
        fbo.viewport = (0, 0, 60, 50)
        up.release(), src.release()
    # (the interpolated source position rounds differently off the origin: one level)
    assert np.abs(out.reshape(30, 40, 3) / 255.0 - whole).max() <= 1.01 / 255


def test_the_volumetric_view_of_the_effects_values_shows_light_not_ao(gl_ctx, monkeypatch):
    if "SDL_VIDEODRIVER" not in os.environ:   # fonts only; never leak into a later window
        monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    import pygame
    pygame.font.init()
    from umbra.game.view.hud import HudLayer

    layer = HudLayer(gl_ctx, (16, 16))
    values = np.zeros((8, 8, 4), np.float32)
    values[..., 0] = 0.9                      # AO
    values[..., 3] = 0.5                      # blue light
    tex = gl_ctx.texture((8, 8), 4, values.tobytes(), dtype="f4")
    fbo = _fbo(gl_ctx, (16, 16))
    try:
        out = {}
        for effects in (False, True):
            layer.show_view(fbo, tex, "volumetric", effects=effects)
            out[effects] = np.frombuffer(fbo.read(components=3), np.uint8).reshape(16, 16, 3)
    finally:
        tex.release(), layer.release()
    assert out[False][..., 0].min() > 200            # read as rgb: AO in red
    assert out[True][..., 0].max() == 0 and out[True][..., 2].min() > 200   # light only


# -- the AO stipple -------------------------------------------------------------------
WINDOW = (960, 540)
SETTLED = (672, 384)    # the adaptive resolution's scale 0.7 in that window
FRAMES = 12             # a still view: the temporal history fills


def _window_image(ctx, frame, settings, size):
    """``frame`` rendered at ``size`` and brought to a WINDOW-sized framebuffer as the
    game does; (H, W, 3) floats 0..255 with row 0 at the top, and the renderer's world
    normals when ``size`` is the window's."""
    from umbra.engine.gl.renderer import standard_renderer

    r = standard_renderer(ctx, settings.with_(width=size[0], height=size[1]))
    screen = _fbo(ctx, WINDOW)
    try:
        r.output_size = WINDOW
        for _ in range(FRAMES):
            r.render(frame)
        r.blit(screen)
        img = np.frombuffer(screen.read(components=3), np.uint8).reshape(WINDOW[1], WINDOW[0], 3)
        normals = None
        if tuple(size) == WINDOW:
            inv = np.linalg.inv(r.last_view.view.astype(float))
            normals = r.read("normal")[..., :3] @ inv[:3, :3].T
        return img[::-1].astype(float), normals
    finally:
        r.release()


def _stipple(img, rows, cols, k: int = 9) -> float:
    """Local variance along the base: each of the three floor rows below the wall edge
    as a sequence over the columns, less its running mean over ``k`` columns."""
    lum = img.mean(axis=-1)
    out = []
    for off in (1, 2, 3):
        seq = lum[rows + off, cols]
        trend = np.convolve(seq, np.ones(k) / k, mode="same")
        out.append(np.var((seq - trend)[k:-k]))
    return float(np.mean(out))


def test_ao_along_a_wall_base_is_no_more_stippled_at_the_settled_scale(gl_ctx):
    from umbra.engine.gl.settings import PRESETS
    from umbra.game.level import load_level
    from umbra.game.view.scene import build_frame, default_camera
    from umbra.paths import resolve_level

    level = load_level(resolve_level("warehouse"))
    frame = build_frame(level, default_camera(level, side="north"), 0.0)
    medium = PRESETS["medium"]
    window, normals = _window_image(gl_ctx, frame, medium, WINDOW)
    # The warehouse's near outer wall stands across the bottom of the view; below it the
    # floor outside, lit by the ambient alone, whose only variation is the AO term.
    floor = normals[..., 1] > 0.9
    cols = np.arange(int(0.15 * WINDOW[0]), int(0.85 * WINDOW[0]))
    rows = np.array([np.flatnonzero(~floor[:, c])[-1] for c in cols])   # the wall's lowest pixel
    assert np.ptp(rows) <= 2 and rows.min() > WINDOW[1] // 2
    stipple = {"window": _stipple(window, rows, cols)}
    for name, s, size in (("settled", medium, SETTLED),     # 1.43x: stretched (upscale_sharp_from)
                          ("settled sharp", medium.with_(upscale_sharp_from=1.0), SETTLED),
                          ("separable", medium.with_(ao_upscale_blur=2, ao_upscale_blur_2d=False), SETTLED),
                          ("stretched", medium.with_(upscale="stretch", ao_upscale_blur=0), SETTLED),
                          ("no ao", medium.with_(ao=False), SETTLED)):
        stipple[name] = _stipple(_window_image(gl_ctx, frame, s, size)[0], rows, cols)
    # the measure reads the AO: without it the band is flat but for the dither
    assert stipple["no ao"] < 0.1 * stipple["window"], stipple
    # the settled scale: no more than at window size, and far less than the old stretch,
    # with the one-pass 2D blur (the default) and the separable pair it replaced alike
    for blurred in ("settled", "settled sharp", "separable"):
        assert stipple[blurred] <= stipple["window"], stipple
        assert stipple[blurred] < 0.25 * stipple["stretched"], stipple


def test_a_view_at_window_size_presented_directly_equals_its_copy(gl_ctx):
    # Renderer.render(present=fbo): the last pass draws into the window's framebuffer
    # instead of ``final`` and the copy is left out; the same pixels as the copy's
    from umbra.engine.gl.renderer import standard_renderer
    from umbra.engine.gl.settings import PRESETS
    from umbra.game.level import load_level
    from umbra.game.view.scene import build_frame, default_camera
    from umbra.paths import resolve_level

    level = load_level(resolve_level("warehouse"))
    frame = build_frame(level, default_camera(level, side="north"), 0.0)
    size = (96, 54)
    copied, other = _fbo(gl_ctx, size), _fbo(gl_ctx, (97, 54))
    if ("direct", size) not in _FBOS:     # a second one of that size, kept as _fbo keeps them
        _FBOS[("direct", size)] = gl_ctx.simple_framebuffer(size)
    direct = _FBOS[("direct", size)]
    images = []
    for preset in ("medium", "high"):     # the resolve last, and FXAA last
        settings = PRESETS[preset].with_(width=size[0], height=size[1])
        a, b = standard_renderer(gl_ctx, settings), standard_renderer(gl_ctx, settings)
        try:
            for r in (a, b):
                r.output_size = size
            a.render(frame)
            assert not a.presented and a.blit(copied) == "copy"
            b.render(frame, present=direct)
            assert b.presented
            images.append((copied.read(components=3), direct.read(components=3)))
            b.output_size = (97, 54)        # upscaled: drawn into final, then the window pass
            b.render(frame, present=other)
            assert not b.presented
        finally:
            a.release(), b.release()
    for got_copy, got_direct in images:
        assert got_copy == got_direct and len(set(got_copy)) > 8

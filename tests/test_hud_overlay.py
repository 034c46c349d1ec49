"""The HUD through GL tile by tile (umbra.game.view.overlay): the same pixels as the
whole-Surface upload, and only the tiles that changed are uploaded, only those holding
anything are drawn."""

from __future__ import annotations

import os

import numpy as np
import pytest

from umbra.game.view.overlay import TILE, runs, swizzle_of, tile_flags, tile_grid

SIZE = (200, 120)   # not whole tiles: the last column and row are partial


def test_tile_grid_covers_partial_tiles():
    assert tile_grid(SIZE) == (7, 4)
    assert tile_grid((64, 32)) == (2, 1)


def test_runs_of_changed_tiles():
    assert runs(np.array([0, 1, 1, 0, 1], bool)) == [(1, 3), (4, 5)]
    assert runs(np.zeros(3, bool)) == []


def test_swizzle_reads_the_surfaces_byte_order():
    assert swizzle_of((0xFF0000, 0xFF00, 0xFF, 0xFF000000)) == "BGRA"
    assert swizzle_of((0xFF, 0xFF00, 0xFF0000, 0xFF000000)) == "RGBA"


def test_tile_flags_find_changed_and_visible_tiles():
    px = np.zeros((2 * TILE, 3 * TILE), np.uint32)
    px[TILE + 3, 2 * TILE + 5] = 0x80FFFFFF            # tile (1, 2), alpha 0x80
    prev = px.copy()
    px[2, 2] = 0x00FF0000                              # colour without alpha: changed, not visible
    changed, visible = tile_flags(px, prev)
    assert changed.tolist() == [[True, False, False], [False, False, False]]
    assert visible.tolist() == [[False, False, False], [False, False, True]]
    assert tile_flags(px, None)[0].all()


def test_tile_flags_with_last_visibility_look_again_only_at_changed_tiles():
    rng = np.random.default_rng(1)
    prev = np.zeros((3 * TILE, 4 * TILE), np.uint32)
    prev[5, 5] = 0xFF000000                            # tile (0, 0) visible
    prev[TILE + 1, 3 * TILE + 2] = 0x10000000          # tile (1, 3) visible
    _, vis0 = tile_flags(prev, None)
    px = prev.copy()
    px[5, 5] = 0                                       # (0, 0) emptied
    px[2 * TILE + 7, TILE + 9] = rng.integers(1, 255) << 24   # (2, 1) filled
    changed, vis = tile_flags(px, prev, vis0)
    assert np.array_equal(vis, tile_flags(px, None)[1])
    assert vis.tolist() == [[False] * 4, [False, False, False, True], [False, True, False, False]]
    assert changed.sum() == 2


def _reference_flags(px, prev):
    """Tile by tile, the plain way: what tile_flags must return."""
    r, c = px.shape[0] // TILE, px.shape[1] // TILE
    tiles = lambda a: a.reshape(r, TILE, c, TILE).swapaxes(1, 2).reshape(r, c, -1)   # noqa: E731
    return (tiles(px) != tiles(prev)).any(axis=2), (tiles(px) >> 24 != 0).any(axis=2)


@pytest.mark.parametrize("n_changes", [1, 5, 40, 400])
def test_tile_flags_match_the_tile_by_tile_reference(n_changes):
    rng = np.random.default_rng(n_changes)
    prev = np.zeros((5 * TILE, 6 * TILE), np.uint32)
    ys, xs = rng.integers(0, prev.shape[0], 60), rng.integers(0, prev.shape[1], 60)
    prev[ys, xs] = rng.integers(0, 2 ** 32, 60, dtype=np.uint64).astype(np.uint32)
    _, vis_prev = tile_flags(prev, None)
    px = prev.copy()
    ys, xs = rng.integers(0, px.shape[0], n_changes), rng.integers(0, px.shape[1], n_changes)
    px[ys, xs] = rng.integers(0, 2 ** 32, n_changes, dtype=np.uint64).astype(np.uint32)
    px[ys[: n_changes // 2], xs[: n_changes // 2]] &= 0x00FFFFFF   # some emptied (alpha 0)
    want_changed, want_visible = _reference_flags(px, prev)
    for bands in (True, False):
        changed, visible = tile_flags(px, prev, vis_prev, bands=bands)
        assert np.array_equal(changed, want_changed) and np.array_equal(visible, want_visible)
    assert np.array_equal(tile_flags(px, prev)[0], want_changed)     # without the last flags


def _hud(pygame, text):
    s = pygame.Surface(SIZE, pygame.SRCALPHA, 32)
    s.fill((0, 0, 0, 0))
    pygame.draw.rect(s, (0, 0, 0, 150), (10, 70, 120, 30), border_radius=4)
    pygame.draw.rect(s, (230, 200, 60, 240), (14, 80, 70, 10))
    font = pygame.font.Font(None, 24)
    s.blit(font.render(text, True, (230, 230, 230)), (150, 8))
    return s


@pytest.mark.gl
def test_tiled_overlay_matches_the_whole_surface_upload(gl_ctx, monkeypatch):
    if "SDL_VIDEODRIVER" not in os.environ:   # fonts only; never leak into a later window
        monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    import pygame
    pygame.font.init()
    from umbra.game.view.hud import HudLayer

    fbo = gl_ctx.simple_framebuffer(SIZE)
    out = {}
    layers = {t: HudLayer(gl_ctx, SIZE, tiled=t, direct=t == "direct")
              for t in (False, True, "direct")}
    try:
        for tiled, layer in layers.items():
            fbo.use()
            fbo.clear(0.2, 0.3, 0.4, 1.0)
            layer.surface.fill((0, 0, 0, 0))
            layer.surface.blit(_hud(pygame, "00:12.3"), (0, 0))
            layer.draw(fbo)
            out[tiled] = np.frombuffer(fbo.read(components=4), np.uint8).reshape(SIZE[1], SIZE[0], 4)
        diff = np.abs(out[True].astype(int) - out[False].astype(int))
        assert diff.max() <= 1
        assert np.array_equal(out["direct"], out[True])       # read in place: the same
        assert layers["direct"].surface.get_size() == (7 * TILE, 4 * TILE)   # whole tiles
        assert (out[True][..., :3] != [51, 76, 102]).any()   # something was drawn
        _check_uploads(pygame, layers[True], fbo)
        _check_uploads(pygame, layers["direct"], fbo)
    finally:
        gl_ctx.detect_framebuffer(0).use()   # never release the bound framebuffer
        fbo.release()
        for layer in layers.values():
            layer.overlay.release() if layer.overlay is not None else layer.texture.release()


def _check_uploads(pygame, layer, fbo):
    """Only what changed is uploaded, only tiles holding anything are drawn, and what
    the texture holds follows the Surface."""
    ov = layer.overlay
    assert ov.last_uploaded == 7 * 4
    drawn = ov.last_drawn
    assert 0 < drawn < 7 * 4                              # empty tiles are not blended
    layer.draw(fbo)                                # same content: no upload
    assert ov.last_uploaded == 0 and ov.last_drawn == drawn
    layer.surface.fill((0, 0, 0, 0))                      # the timer ticks
    layer.surface.blit(_hud(pygame, "00:12.4"), (0, 0))
    layer.draw(fbo)
    assert 1 <= ov.last_uploaded <= 3
    texture = np.frombuffer(ov.texture.read(), np.uint32).reshape(ov.held.shape)
    assert np.array_equal(texture, ov.held)            # held is what the texture holds
    w, h = SIZE
    now = np.frombuffer(layer.surface.get_buffer().raw, np.uint32).reshape(
        layer.surface.get_height(), -1)[:h, :w]
    assert np.array_equal(ov.held[:h, :w], now)
    layer.surface.fill((0, 0, 0, 0))
    layer.draw(fbo)
    assert ov.last_drawn == 0

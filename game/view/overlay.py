"""A pygame Surface on screen through GL, uploading and drawing only what it needs.

The HUD is painted on a window-sized Surface with per-pixel alpha, most of it
transparent and most of it the same from one frame to the next. :class:`TiledOverlay`
keeps a GL texture of it in square tiles of :data:`TILE` pixels: each frame it compares
the Surface with what the texture holds, re-uploads only the tiles whose pixels changed,
and composites only the tiles that hold any pixel with alpha > 0 (one instanced draw).
On llvmpipe the old path (the whole Surface converted, uploaded and blended at window
size every frame) cost about 4 ms at 960x540; a HUD of a few labels and bars is a few
dozen tiles (``bench/frame.py fixed``).

The Surface's own bytes are read (no RGBA conversion): the texture swizzle puts its
channels in place, and the shader reads rows top first, as the Surface stores them.
A Surface of :meth:`TiledOverlay.surface_size` (the window padded to whole tiles; the
HUD draws in the window's part) is read in place, and only the changed tiles are copied
into what the texture holds (``direct``; else the Surface is copied into a padded array
and that whole array kept each frame, the way before: about 1 ms more at 960x540).
pygame and moderngl are imported lazily (``umbra.game.view`` imports without a display).
"""

from __future__ import annotations

import numpy as np

TILE = 32   # pixels; about 500 tiles at 960x540, small enough that a label is a few
FEW_TILES = 8   # changed tiles looked at one by one; more: every tile's alpha at once


def tile_grid(size) -> tuple[int, int]:
    """(columns, rows) of :data:`TILE`-pixel tiles covering a surface of ``size`` (w, h)."""
    w, h = (int(v) for v in size)
    return -(-w // TILE), -(-h // TILE)


def tile_flags(pixels: np.ndarray, previous: np.ndarray | None,
               visible: np.ndarray | None = None, bands: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Which tiles changed and which hold anything, for padded uint32 pixels.

    Parameters
    ----------
    pixels : ndarray, shape (rows * TILE, cols * TILE), uint32
        The Surface's pixels (alpha in the top byte), padded with zeros to whole tiles.
    previous : ndarray like ``pixels``, or None
        What the texture holds (None: nothing yet, every tile counts as changed).
    visible : ndarray, shape (rows, cols), bool, optional
        The tiles that held anything in ``previous``: then only what changed is looked
        at again (when at most :data:`FEW_TILES` tiles changed, those; else the bands
        of tile rows holding them: a still HUD changes its timer's one or two tiles,
        walking guards' bars move dozens in a few bands).
    bands : bool
        Compare bands of tile rows as bytes first (True); False: every tile with numpy
        and, past :data:`FEW_TILES` changes, every tile's alpha again (the way before,
        for ``bench/frame.py fixed``; the same flags).

    Returns
    -------
    changed, visible : ndarray, shape (rows, cols), bool
        Tiles whose pixels differ from ``previous``; tiles with any alpha > 0.
    """
    r, c = pixels.shape[0] // TILE, pixels.shape[1] // TILE
    # Two pixels per uint64: half the element count for numpy's compares; the contiguous
    # axis is reduced first (one tile row of 16 bools is two uint64), then the rows.
    wide = pixels.view(np.uint64)
    alpha = np.uint64(0xFF000000FF000000)
    if previous is None:
        changed, rows = np.ones((r, c), bool), range(r)
    elif not bands:
        diff = np.not_equal(wide, previous.view(np.uint64)).view(np.uint64)
        changed = diff.reshape(r, TILE, c, TILE // 16).any(axis=3).any(axis=1)
        rows = range(r)
    else:
        # A band of tiles (TILE whole rows) compared as bytes first (a memcmp of two
        # ~120 KB copies, ~10 us): a HUD changes a few of its ~17 bands a frame, and
        # only those are compared tile by tile (the whole Surface: ~0.8 ms a frame).
        held = previous.view(np.uint64)
        changed, rows = np.zeros((r, c), bool), []
        for ty in range(r):
            now, was = wide[ty * TILE:(ty + 1) * TILE], held[ty * TILE:(ty + 1) * TILE]
            if now.tobytes() != was.tobytes():
                diff = np.not_equal(now, was).view(np.uint64)
                changed[ty] = diff.reshape(TILE, c, TILE // 16).any(axis=2).any(axis=0)
                rows.append(ty)
    if visible is None or previous is None or (not bands and changed.sum() > FEW_TILES):
        visible = (wide & alpha).reshape(r, TILE, c, TILE // 2).any(axis=3).any(axis=1)
    elif changed.sum() <= FEW_TILES:
        visible = visible.copy()
        for ty, tx in zip(*np.nonzero(changed)):
            block = wide[ty * TILE:(ty + 1) * TILE, tx * TILE // 2:(tx + 1) * TILE // 2]
            visible[ty, tx] = bool((block & alpha).any())
    else:   # the changed bands again (the others hold what they held)
        visible = visible.copy()
        for ty in rows:
            band = wide[ty * TILE:(ty + 1) * TILE] & alpha
            visible[ty] = band.reshape(TILE, c, TILE // 2).any(axis=2).any(axis=0)
    return changed, visible


def runs(row: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) of each run of True in a boolean row (one upload per run)."""
    d = np.diff(np.concatenate([[0], row.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def swizzle_of(masks) -> str:
    """The texture swizzle that reads a 32-bit Surface's bytes as RGBA.

    ``masks`` are the Surface's (R, G, B, A) masks; byte k of a little-endian pixel is
    the component whose mask is ``0xFF << 8k``.
    """
    order = {0xFF: 0, 0xFF00: 1, 0xFF0000: 2, 0xFF000000: 3}
    letters = "RGBA"
    place = [order[int(m)] for m in masks]     # byte index of R, G, B, A
    return "".join(letters[p] for p in place)


class TiledOverlay:
    """A Surface-sized texture updated and composited tile by tile.

    Parameters
    ----------
    ctx : moderngl.Context
    size : (int, int)
        Window size in pixels.
    direct : bool
        Read a Surface of :meth:`surface_size` in place and keep only the changed tiles
        (True); False: copy every Surface into a padded array and keep all of it (the
        way before, for ``bench/frame.py fixed``).

    Attributes
    ----------
    last_uploaded, last_drawn : int
        Tiles re-uploaded / composited by the last :meth:`draw`.
    """

    def __init__(self, ctx, size, direct: bool = True):
        from umbra.engine.gl.shaders import program

        self.ctx, self.direct = ctx, bool(direct)
        self.prog = program(ctx, "hud_tiles.vert", "hud_tiles.frag", defines={"TILE": TILE})
        self.tiles = ctx.buffer(reserve=8)
        self.vao = None
        self.texture = None
        self.last_uploaded = self.last_drawn = 0
        self.resize(size)

    def resize(self, size) -> None:
        """(Re)make the texture for a window of ``size``; the next draw uploads everything."""
        import moderngl

        cols, rows = tile_grid(size)
        self.size = tuple(int(v) for v in size)
        self.padded = (cols * TILE, rows * TILE)
        if self.texture is not None:
            self.texture.release()
        self.texture = self.ctx.texture((cols * TILE, rows * TILE), 4)
        self.texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.pixels = np.zeros((rows * TILE, cols * TILE), np.uint32)
        self._swizzle = None
        self._tiles_raw = None
        self.held = None          # what the texture holds (None: nothing valid)
        self.visible = None       # its tiles holding anything

    def surface_size(self, size) -> tuple[int, int]:
        """The Surface size to paint a window of ``size`` on: whole tiles when ``direct``
        (read in place, no copy), else the window's own."""
        if not self.direct:
            return tuple(int(v) for v in size)
        cols, rows = tile_grid(size)
        return cols * TILE, rows * TILE

    def _ensure_vao(self, n: int) -> None:
        if self.tiles.size < 8 * n or self.vao is None:
            self.tiles.orphan(max(8 * n, 64))
            if self.vao is not None:
                self.vao.release()
            self.vao = self.ctx.vertex_array(self.prog, [(self.tiles, "2i/i", "in_tile")])

    def _upload(self, pixels: np.ndarray, changed: np.ndarray, keep: bool) -> int:
        """Upload the changed tiles' runs of ``pixels``; ``keep``: also into ``held``."""
        n = 0
        for ty in np.flatnonzero(changed.any(axis=1)):
            for a, b in runs(changed[ty]):
                y0, x0 = ty * TILE, a * TILE
                block = np.ascontiguousarray(pixels[y0:y0 + TILE, x0:b * TILE])
                self.texture.write(block, viewport=(x0, y0, (b - a) * TILE, TILE))
                if keep:
                    self.held[y0:y0 + TILE, x0:b * TILE] = block
                n += b - a
        return n

    def _pixels(self, surface, buffer) -> np.ndarray:
        """The padded uint32 pixels of ``surface``: its ``buffer`` itself when it is
        whole tiles wide and high with no row padding, else copied into ``pixels``."""
        w, h = surface.get_size()
        pitch = surface.get_pitch() // 4
        src = np.frombuffer(buffer, np.uint32).reshape(h, pitch)
        if self.direct and (w, h) == self.padded and pitch == w:
            return src
        w, h = min(w, self.size[0]), min(h, self.size[1])
        self.pixels[:h, :w] = src[:h, :w]
        return self.pixels

    def update(self, surface) -> np.ndarray:
        """Bring the texture up to date with ``surface`` (the window's size, 32-bit with
        alpha): only the tiles whose pixels changed are uploaded.

        Returns
        -------
        ndarray, shape (rows, cols), bool
            The tiles holding any pixel with alpha > 0.
        """
        size = tuple(surface.get_size())
        if size not in (self.size, self.padded):
            self.resize(size)
        swizzle = swizzle_of(surface.get_masks())
        if swizzle != getattr(self, "_swizzle", None):   # setting it costs a texture re-validation
            self.texture.swizzle = self._swizzle = swizzle
        # the Surface's own buffer, not a copy of it (its lock ends with this call)
        buffer = surface.get_buffer()
        try:
            pixels = self._pixels(surface, buffer)
            changed, visible = tile_flags(pixels, self.held, self.visible, bands=self.direct)
            self.visible = visible
            # direct: only the changed tiles go into ``held``; else all of it, as before
            keep = self.direct and self.held is not None
            self.last_uploaded = self._upload(pixels, changed, keep) if changed.any() else 0
            if self.held is None:
                self.held = pixels.copy()
            elif self.last_uploaded and not keep:
                np.copyto(self.held, pixels)
        finally:
            pixels = None
            del buffer
        return visible

    def draw(self, surface, fbo) -> None:
        """Bring ``surface`` (the window's size, 32-bit with alpha) onto ``fbo``.

        Blends straight alpha (SRC_ALPHA, ONE_MINUS_SRC_ALPHA) over what ``fbo`` holds,
        only on the tiles that hold anything.
        """
        import moderngl

        visible = self.update(surface)
        w, h = self.size
        ys, xs = np.nonzero(visible)
        self.last_drawn = len(xs)
        if not len(xs):
            return
        raw = np.column_stack([xs, ys]).astype(np.int32).tobytes()
        if raw != getattr(self, "_tiles_raw", None):   # a write waits for draws using it
            self._ensure_vao(len(xs))
            self.tiles.write(raw)
            self._tiles_raw = raw
        fbo.use()
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        self.ctx.enable(moderngl.BLEND)
        self.ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        self.texture.use(location=0)
        self.prog["u_hud"].value = 0
        self.prog["u_window"].value = (w, h)
        self.vao.render(moderngl.TRIANGLE_STRIP, vertices=4, instances=len(xs))
        self.ctx.disable(moderngl.BLEND)

    def release(self) -> None:
        for obj in (self.vao, self.tiles, self.texture, self.prog):
            if obj is not None:
                obj.release()

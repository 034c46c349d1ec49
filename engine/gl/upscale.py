"""The window pass: the renderer's final image brought to the window's size.

The 3D view renders at an internal size (``engine/gl/adaptive.py``); one full-window
draw of ``shaders/upscale.frag`` scales it to the window. It writes every pixel, so the
window is not cleared first (on llvmpipe every window-sized draw costs about a
millisecond before it fetches anything). The HUD is blended after it, only on the tiles
that hold any (``game/view/overlay.py``): blending it inside this pass instead, one
fetch per window pixel, measured slower on llvmpipe (``docs/benchmarks.md``, issue 22).

``RenderSettings.upscale`` picks how: ``"sharp"`` (default; edge-aware, EASU-like, with a
light RCAS-like sharpen, from three gathers) or ``"stretch"`` (one bilinear fetch, the
upscale before). Equal sizes always copy. ``RenderSettings.upscale_sharp_from`` stretches
a "sharp" view whose upscale factor is below it (a texel spread over fewer window pixels
than that, where the edge steepening changes little: about 1.7 CPU ms less per 960x540
draw on llvmpipe).
"""

from __future__ import annotations

import moderngl

from umbra.engine.gl import shaders
from umbra.engine.gl.geometry import fullscreen_vao

MODES = {"copy": 0, "stretch": 1, "sharp": 2}
#: Steepening across an edge (0.8: a straight step's ramp is 1 / 1.8 of a source texel
#: wide instead of one) and the sharpen's strength, both at edge strength 1. Looked at
#: on the warehouse at 672x384 in 960x540: 1.5 / 0.5 showed the source's own aliased
#: steps along diagonal box edges; these keep them about as soft as at window size.
UPSCALE_DEFINES = {"UPSCALE_EDGE": 0.8, "UPSCALE_SHARPEN": 0.25}


def upscale_mode(setting: str, src_size, out_size, sharp_from: float = 1.0) -> str:
    """The mode that draws a ``src_size`` image into ``out_size``: ``"copy"`` when equal,
    ``"stretch"`` for ``"sharp"`` when the upscale factor (the larger of the sides' ratios)
    is below ``sharp_from``.

    Raises
    ------
    ValueError
        For a setting other than ``"sharp"`` or ``"stretch"``.
    """
    if setting not in ("sharp", "stretch"):
        raise ValueError(f"upscale must be 'sharp' or 'stretch', got {setting!r}")
    if tuple(src_size) == tuple(out_size):
        return "copy"
    factor = max(out_size[0] / max(1, src_size[0]), out_size[1] / max(1, src_size[1]))
    return "stretch" if setting == "sharp" and factor < sharp_from else setting


class Upscaler:
    """One full-window draw: a texture scaled to a framebuffer's viewport.

    Parameters
    ----------
    ctx : moderngl.Context
    setting : str
        ``"sharp"`` or ``"stretch"`` (``RenderSettings.upscale``).
    blit : bool
        Equal sizes: copy by a framebuffer blit when the caller passes the source's
        framebuffer and the target's viewport is all of it (the same pixels; ~1 ms less
        at 960x540 on llvmpipe than the copy draw), else by the copy draw (``False``: the
        draw always, the way before; kept for the benchmark).
    varying : bool
        The pixel's place in the source interpolated from the vertex stage (True:
        ``UPSCALE_VARYING``, about 1 CPU ms less per 960x540 draw on llvmpipe) or
        computed from ``gl_FragCoord`` (False: the way before, kept for the benchmark).
    sharp_from : float
        ``"sharp"`` only from this upscale factor on, stretched below it (1: always sharp).
    """

    def __init__(self, ctx: moderngl.Context, setting: str = "sharp", blit: bool = True,
                 varying: bool = True, sharp_from: float = 1.0):
        upscale_mode(setting, (1, 1), (2, 2))    # checks the setting
        self.ctx, self.setting, self.blit = ctx, setting, bool(blit)
        self.sharp_from = float(sharp_from)
        self.varying = bool(varying)
        self._progs: dict = {}

    def _program(self, mode: str):
        if mode not in self._progs:
            prog = shaders.program(self.ctx, "fullscreen.vert", "upscale.frag",
                                   defines={**UPSCALE_DEFINES, "UPSCALE_MODE": MODES[mode],
                                            "UPSCALE_VARYING": int(self.varying)})
            self._progs[mode] = (prog, fullscreen_vao(self.ctx, prog))
        return self._progs[mode]

    def draw(self, fbo, src: moderngl.Texture, src_fbo=None) -> str:
        """Draw ``src`` over all of ``fbo``'s viewport (every pixel written: no clear needed).

        Parameters
        ----------
        fbo : moderngl.Framebuffer
            The window's framebuffer (its viewport is the window size).
        src : moderngl.Texture
            The 3D view (sRGB-encoded RGBA8, the renderer's ``final``, clamped to the edge).
        src_fbo : moderngl.Framebuffer, optional
            A framebuffer of ``src`` alone: lets equal sizes copy by a blit.

        Returns
        -------
        str
            The mode drawn (``"copy"``, ``"stretch"`` or ``"sharp"``).
        """
        x, y, w, h = fbo.viewport
        mode = upscale_mode(self.setting, src.size, (w, h), self.sharp_from)
        if mode == "copy" and self.blit and src_fbo is not None and (x, y) == (0, 0) \
                and tuple(fbo.size) == tuple(src.size):
            self.ctx.copy_framebuffer(fbo, src_fbo)      # a blit: no shader per pixel
            return mode
        prog, vao = self._program(mode)
        fbo.use()
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
        src.use(location=0)
        values = {"u_src": 0, "u_src_size": tuple(float(v) for v in src.size),
                  "u_step": (src.size[0] / w, src.size[1] / h), "u_origin": (float(x), float(y))}
        for name, value in values.items():
            u = prog.get(name, None)      # (a dict lookup; ``in`` walks the members)
            if u is not None:
                u.value = value
        vao.render()
        return mode

    def release(self) -> None:
        """Free the programs and their vertex arrays."""
        for prog, vao in self._progs.values():
            vao.release(), prog.release()
        self._progs = {}

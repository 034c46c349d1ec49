"""A small pool of named render targets.

Every buffer of the pipeline (G-buffer layers, AO, direct light, shadow maps, ...) lives
here under a name, so any of them can be read back or shown as a debug view
(``umbra render --view NAME``) without extra code, and a pass added later (volumetric
light) finds its inputs by name instead of by reference to another pass.
"""

from __future__ import annotations

from dataclasses import dataclass

import moderngl
import numpy as np

DEPTH = "depth24"  # pseudo dtype of a hardware depth texture


@dataclass(frozen=True)
class TargetSpec:
    """What a target was created as: size (w, h), components and dtype ('f1', 'f2', 'f4', 'depth24')."""

    size: tuple[int, int]
    components: int
    dtype: str


class TargetPool:
    """Named textures plus cached framebuffers over them.

    Parameters
    ----------
    ctx : moderngl.Context
    """

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self._tex: dict[str, moderngl.Texture] = {}
        self._spec: dict[str, TargetSpec] = {}
        self._fbos: dict[tuple, moderngl.Framebuffer] = {}
        # alias name -> target name: a second name for an existing texture (the shadow
        # cache points ``shadow_map{i}`` at the cache slot that holds light i's map).
        self._alias: dict[str, str] = {}
        # Releasing the bound framebuffer leaves moderngl re-binding a deleted name on
        # the next framebuffer creation (GL_INVALID_OPERATION): park on this one first.
        self._park_rb = ctx.renderbuffer((1, 1))
        self._park = ctx.framebuffer(color_attachments=[self._park_rb])
        # While set (Renderer.render(present=...)): the framebuffer that stands in for
        # ``final`` alone, so the last pass draws straight into the window.
        self.present: moderngl.Framebuffer | None = None

    # -- textures ---------------------------------------------------------------------
    def ensure(self, name: str, size: tuple[int, int], components: int = 4,
               dtype: str = "f1", *, filter_linear: bool = False) -> moderngl.Texture:
        """Return target ``name``, (re)creating it when its size, components or dtype differ.

        ``dtype`` is a moderngl texture dtype ('f1', 'f2', 'f4') or ``"depth24"`` for a
        hardware depth texture (components must then be 1). Targets are clamped to the
        edge and sampled with nearest filtering unless ``filter_linear``: most passes
        fetch exact texels and must not blend depths across an edge.
        """
        size = (int(size[0]), int(size[1]))
        spec = TargetSpec(size, int(components), dtype)
        self._alias.pop(name, None)   # a real target replaces an alias of the same name
        old = self._tex.get(name)
        if old is not None and self._spec[name] == spec:
            return old
        if old is not None:
            self._drop(name)
        if dtype == DEPTH:
            tex = self.ctx.depth_texture(size)
            tex.compare_func = ""  # read as plain depth; shadow maps opt into comparison
        else:
            tex = self.ctx.texture(size, components, dtype=dtype)
        f = moderngl.LINEAR if filter_linear else moderngl.NEAREST
        tex.filter = (f, f)
        tex.repeat_x = tex.repeat_y = False
        self._tex[name], self._spec[name] = tex, spec
        return tex

    def resolve(self, name: str) -> str:
        """The target an alias points to (``name`` itself when it is not an alias)."""
        return self._alias.get(name, name)

    def get(self, name: str) -> moderngl.Texture:
        """The texture of target or alias ``name`` (KeyError if no pass created it)."""
        try:
            return self._tex[self.resolve(name)]
        except KeyError:
            raise KeyError(f"no render target {name!r} (have: {', '.join(self.names())})") from None

    def has(self, name: str) -> bool:
        return self.resolve(name) in self._tex

    def spec(self, name: str) -> TargetSpec:
        return self._spec[self.resolve(name)]

    def names(self) -> list[str]:
        """Every target and alias name, sorted."""
        return sorted(set(self._tex) | set(self._alias))

    def alias(self, name: str, target: str) -> None:
        """Make ``name`` another name of existing target ``target`` (reads, views, binds).

        A real target called ``name`` is released first; ``target`` must not be an alias.
        """
        if target not in self._tex:
            raise KeyError(f"no render target {target!r} to alias as {name!r}")
        if name in self._tex:
            self._drop(name)
        self._alias[name] = target

    def unalias(self, name: str) -> None:
        """Remove alias ``name`` (the target it pointed to stays)."""
        self._alias.pop(name, None)

    def discard(self, name: str) -> None:
        """Release target ``name`` if it exists (an alias is only removed)."""
        if name in self._alias:
            self._alias.pop(name)
        elif name in self._tex:
            self._drop(name)

    def _drop(self, name: str) -> None:
        tex = self._tex.pop(name)
        self._spec.pop(name)
        for a in [a for a, t in self._alias.items() if t == name]:
            self._alias.pop(a)
        for key in [k for k in self._fbos if name in k[0] or k[1] == name]:
            self._release_fbo(self._fbos.pop(key))
        tex.release()

    # -- framebuffers -----------------------------------------------------------------
    def framebuffer(self, colors: tuple[str, ...] | list[str], depth: str | None = None) -> moderngl.Framebuffer:
        """A framebuffer over the named targets (cached until one of them is recreated);
        :attr:`present` instead of one over ``final`` alone while it is set."""
        if self.present is not None and tuple(colors) == ("final",) and not depth:
            return self.present
        colors = tuple(self.resolve(c) for c in colors)
        depth = self.resolve(depth) if depth else depth
        key = (colors, depth)
        fbo = self._fbos.get(key)
        if fbo is None:
            fbo = self.ctx.framebuffer(
                color_attachments=[self.get(c) for c in colors],
                depth_attachment=self.get(depth) if depth else None,
            )
            self._fbos[key] = fbo
        return fbo

    # -- read back --------------------------------------------------------------------
    def read(self, name: str) -> np.ndarray:
        """Target ``name`` as a float32 array (H, W, C), row 0 at the top of the image.

        8-bit targets are scaled to [0, 1]; float and depth targets are returned as
        stored (lossless).
        """
        tex, spec = self.get(name), self.spec(name)
        w, h = spec.size
        if spec.dtype == DEPTH:
            data = np.frombuffer(tex.read(), dtype=np.float32).reshape(h, w, 1)
        elif spec.dtype == "f1":
            data = np.frombuffer(tex.read(), dtype=np.uint8).reshape(h, w, spec.components)
            data = data.astype(np.float32) / 255.0
        elif spec.dtype == "f2":
            data = np.frombuffer(tex.read(), dtype=np.float16).reshape(h, w, spec.components)
            data = data.astype(np.float32)
        else:
            data = np.frombuffer(tex.read(), dtype=np.float32).reshape(h, w, spec.components)
        return np.ascontiguousarray(data[::-1])  # GL rows go bottom-up

    def _release_fbo(self, fbo: moderngl.Framebuffer) -> None:
        if self.ctx.fbo is fbo:
            self._park.use()
        fbo.release()

    def release(self) -> None:
        """Release every target and framebuffer (leaves a valid framebuffer bound)."""
        for fbo in self._fbos.values():
            self._release_fbo(fbo)
        for tex in self._tex.values():
            tex.release()
        self._fbos.clear(), self._tex.clear(), self._spec.clear(), self._alias.clear()
        if self.ctx.fbo is self._park:
            # the context's own default framebuffer (0) stays valid after we go
            self.ctx.detect_framebuffer(0).use()
        self._park.release(), self._park_rb.release()

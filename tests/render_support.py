"""Helpers shared by the renderer tests (no tests here)."""

from __future__ import annotations

from umbra.engine.gl.renderer import standard_renderer


def render_sequence(gl_ctx, settings, frames, targets, each=None) -> list:
    """Render ``frames`` in order with one renderer of ``settings``; after each, the
    named ``targets`` read back (a tuple per frame). ``each(renderer)`` runs before the
    renderer is released."""
    r = standard_renderer(gl_ctx, settings)
    seq = []
    for fr in frames:
        r.render(fr)
        seq.append(tuple(r.read(t) for t in targets))
    if each is not None:
        each(r)
    r.release()
    return seq

"""Run ``shaders/tests/cone_parity.comp``: the GLSL spotlight model on one record per ray.

The shader evaluates ``shaders/common/cone.glsl`` (the functions the render passes use)
for each ray's own light, so tests and benchmarks can compare float32 GLSL with the numpy
model of :mod:`umbra.engine.cone` on the same inputs (``tests/test_cone_glsl.py``,
``bench/stability.py``).
"""

from __future__ import annotations

import numpy as np

from umbra.engine.gl.shaders import compute


def parity_program(ctx):
    """The compiled parity compute shader on ``ctx``."""
    return compute(ctx, "tests/cone_parity.comp")


def run_parity(ctx, prog, lights, origins, directions, t_max):
    """Evaluate the GLSL cone functions for ray i against ``lights[i]``.

    Parameters
    ----------
    ctx : moderngl.Context
    prog : moderngl.ComputeShader
        From :func:`parity_program`.
    lights : sequence of umbra.engine.cone.Spotlight
        One per ray.
    origins, directions : array_like, shape (N, 3)
    t_max : array_like, shape (N,)

    Returns
    -------
    result : ndarray of float32, shape (N, 4)
        The shader's per-ray output record (segment and falloff values).
    local : ndarray of float32, shape (N, 3)
        Each ray origin in its light's frame.
    """
    n = len(origins)
    rec = np.zeros((n, 6, 4), dtype=np.float32)
    rec[:, 0, :3] = origins
    rec[:, 1, :3] = directions
    for i, L in enumerate(lights):
        rec[i, 2, :3] = L.position
        rec[i, 3, :3] = L.direction
        rec[i, 4] = (L.cos_outer, L.cos_inner, L.range, t_max[i])
        rec[i, 5, 0] = L.intensity
    bufs = (ctx.buffer(rec.tobytes()), ctx.buffer(reserve=n * 16), ctx.buffer(reserve=n * 16))
    for k, b in enumerate(bufs):
        b.bind_to_storage_buffer(k)
    prog["n_records"].value = n
    prog.run((n + 63) // 64)
    ctx.finish()
    res = np.frombuffer(bufs[1].read(), dtype=np.float32).reshape(n, 4).copy()
    local = np.frombuffer(bufs[2].read(), dtype=np.float32).reshape(n, 4)[:, :3].copy()
    for b in bufs:
        b.release()
    return res, local

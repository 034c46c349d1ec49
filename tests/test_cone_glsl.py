"""cone.glsl on the GPU (llvmpipe here) against umbra.engine.cone's float32 and float64 paths.

The compute shader ``shaders/tests/cone_parity.comp`` takes world-space records, builds
the light frame with ``cone_basis`` and calls ``cone_ray_segment_local`` and
``cone_exposure_local``, exactly as the render passes do.

Bounds
------
* GLSL vs numpy float32: the same operations in the same order, with ``precise``
  forbidding fused multiply-adds, so on llvmpipe they agree to the bit except where
  a driver's sqrt or division is not correctly rounded. The bound allows that:
  |dt| <= 2e-6 * max(1, R, |o - p|) (about 30 float32 ulp of the segment scale).
* GLSL vs numpy float64: the float32 rounding itself, conditioned by the slope of
  the margin function at the crossing (test_cone_reference.RefSegment.tolerance with
  backward error 2e-6 * scale), plus hit mismatches only where the float64 peak margin
  is within that backward error of 0 (tangent rays).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from umbra.engine.cone import Spotlight, exposure, ray_segment

pytestmark = pytest.mark.gl

DEG = math.pi / 180
DM32 = 2e-6


@pytest.fixture(scope="module")
def gl(_gl_session):
    """The suite's one headless context (a second one made current here would take the
    GL calls of later tests in this process) and the parity program."""
    from umbra.engine.gl.parity import parity_program

    ctx = _gl_session
    prog = parity_program(ctx)
    yield ctx, prog
    prog.release()


def run_glsl(gl, lights, origins, directions, t_max):
    """One record per ray; ``lights[i]`` is the light of ray i (umbra.engine.gl.parity)."""
    from umbra.engine.gl.parity import run_parity

    ctx, prog = gl
    assert ctx.error == "GL_NO_ERROR"
    res, local = run_parity(ctx, prog, lights, origins, directions, t_max)
    assert ctx.error == "GL_NO_ERROR"
    return res, local


def numpy_side(lights, origins, directions, t_max, dtype):
    te = np.zeros(len(origins), dtype)
    tx = np.zeros(len(origins), dtype)
    hit = np.zeros(len(origins), bool)
    e = np.zeros(len(origins), dtype)
    # Group by light so each call is vectorised.
    ids = {}
    for i, L in enumerate(lights):
        ids.setdefault(id(L), (L, []))[1].append(i)
    for L, idx in ids.values():
        idx = np.array(idx)
        a, b, h = ray_segment(L, origins[idx], directions[idx], t_max[idx], dtype=dtype)
        te[idx], tx[idx], hit[idx] = a, b, h
        e[idx] = exposure(L, origins[idx], dtype=dtype)
    return te, tx, hit, e


def _hard_cases():
    from test_cone_segment import CASES, _place
    lights, o, d, tm = [], [], [], []
    for case in CASES:
        for seed in (None, 5):
            L, oo, dd, t, _ = _place(case, seed)
            # The GPU receives float32 apex and origins: give every path the same.
            L = Spotlight(position=L.position.astype(np.float32).astype(float),
                          direction=L.direction, outer_angle=L.outer_angle,
                          inner_angle=L.inner_angle, range=L.range)
            lights.append(L)
            o.append(oo.astype(np.float32).astype(float))
            d.append(dd / np.linalg.norm(dd))
            tm.append(t)
    return lights, np.array(o), np.array(d), np.array(tm)


def _random_rays(n, seed):
    rng = np.random.default_rng(seed)
    lights = []
    for k in range(16):
        outer = rng.uniform(1, 80)
        lights.append(Spotlight(position=rng.uniform(-20, 20, 3), direction=rng.normal(size=3),
                                outer_angle=outer * DEG, inner_angle=outer * rng.uniform(0.3, 1) * DEG,
                                range=rng.uniform(2, 25), intensity=rng.uniform(0, 5)))
    per = [lights[i % 16] for i in range(n)]
    pos = np.array([L.position for L in per]).astype(np.float32).astype(float)
    per = [Spotlight(position=p, direction=L.direction, outer_angle=L.outer_angle,
                     inner_angle=L.inner_angle, range=L.range, intensity=L.intensity)
           for p, L in zip(pos, per)]
    # Share light objects again so numpy_side groups them.
    uniq = {}
    per = [uniq.setdefault((L.position.tobytes(), L.direction.tobytes()), L) for L in per]
    axis = np.array([L.direction for L in per])
    rngs = np.array([L.range for L in per])
    o = pos + rng.uniform(-30, 30, (n, 3))
    target = pos + axis * rng.uniform(0, 1, (n, 1)) * rngs[:, None] + rng.normal(0, 3, (n, 3))
    d = target - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    tm = np.where(rng.uniform(size=n) < 0.3, rng.uniform(0, 60, n), np.inf)
    return per, o.astype(np.float32).astype(float), d, tm


def _scale(lights, o):
    return np.array([max(1.0, L.range, float(np.linalg.norm(oo - L.position)))
                     for L, oo in zip(lights, o)])


@pytest.mark.parametrize("which", ["hard", "random"])
def test_glsl_matches_numpy(gl, which):
    lights, o, d, tm = _hard_cases() if which == "hard" else _random_rays(4096, 11)
    d32 = d.astype(np.float32)
    res, local = run_glsl(gl, lights, o.astype(np.float32), d32, tm.astype(np.float32))
    assert np.all(np.isfinite(res)), "NaN/Inf out of the shader"
    g_te, g_tx, g_hit, g_e = res[:, 0], res[:, 1], res[:, 2] > 0.5, res[:, 3]
    # Same float32-rounded directions into numpy (the shader gets them rounded).
    d_in = d32.astype(float)
    n_te, n_tx, n_hit, n_e = numpy_side(lights, o, d_in, tm, np.float32)
    scale = _scale(lights, o)

    # -- GLSL vs numpy float32: same operations.
    same = g_hit == n_hit
    both = g_hit & n_hit
    d_enter = np.abs(g_te - n_te) / scale
    d_exit = np.abs(g_tx - n_tx) / scale
    worst32 = float(max(d_enter[both].max(initial=0), d_exit[both].max(initial=0)))
    abs_near0 = float(np.abs(g_te - n_te)[both & (n_te < 1e-3)].max(initial=0))
    bitwise = float(np.mean((g_te == n_te) & (g_tx == n_tx) & same))
    e_rel = float(np.max(np.abs(g_e - n_e) / np.maximum(1.0, np.abs(n_e))))
    print(f"\n[{which}] {len(o)} rays, {both.sum()} hits: GLSL vs numpy float32: "
          f"worst |dt|/scale = {worst32:.3g}, worst |dt| near t=0: {abs_near0:.3g} m, "
          f"bit-identical {bitwise:.1%}, hit mismatches {np.sum(~same)}, "
          f"exposure worst |dE|/max(1,E) = {e_rel:.3g}")
    assert worst32 <= DM32
    assert e_rel <= 1e-6
    # Hit decisions may only differ on degenerate rays: there the float32 interval is
    # within the bound of empty.
    for i in np.nonzero(~same)[0]:
        length = (g_tx[i] - g_te[i]) if g_hit[i] else (n_tx[i] - n_te[i])
        assert length <= DM32 * scale[i], (i, g_hit[i], n_hit[i], length)

    # -- GLSL vs numpy float64 on the same (float32-rounded) inputs.
    f_te, f_tx, f_hit, f_e = numpy_side(lights, o, d_in, tm, np.float64)
    both = g_hit & f_hit
    rel64 = np.maximum(np.abs(g_te - f_te), np.abs(g_tx - f_tx)) / scale
    worst64 = float(rel64[both].max(initial=0))
    worst_i = int(np.argmax(np.where(both, rel64, -1)))
    print(f"[{which}] GLSL vs numpy float64: worst |dt|/scale = {worst64:.3g} "
          f"(ray {worst_i}), hit mismatches {np.sum(g_hit != f_hit)}, "
          f"exposure worst |dE| = {float(np.max(np.abs(g_e - f_e))):.3g}")
    # Condition-aware check on the worst few against the exact reference.
    from test_cone_reference import assert_segment_close, ref_segment
    suspects = set(np.argsort(np.where(both, rel64, -1))[-8:].tolist())
    suspects |= set(np.nonzero(g_hit != f_hit)[0].tolist())
    for i in sorted(suspects):
        ref = ref_segment(lights[i], o[i], d_in[i], tm[i])
        assert_segment_close((g_te[i], g_tx[i], g_hit[i]), ref, DM32 * ref.scale, f"ray {i}")
    # Exposure is a product of smooth terms in [0, I]: float32 cos_theta costs ~1e-7
    # relative, amplified by the smoothstep slope 1.5/(cos_i - cos_o) for narrow bands.
    assert float(np.max(np.abs(g_e - f_e))) <= 1e-3 * max(1.0, max(L.intensity for L in lights))


def test_cone_glsl_guard_allows_double_inclusion(gl):
    """Pasted twice by hand (not through the loader, which includes once) the guard
    must keep the second copy out, or the functions would be redefined."""
    ctx, _ = gl
    from umbra.engine.gl.shaders import COMPUTE_VERSION
    from umbra.paths import shader_dir
    body = (shader_dir() / "common" / "cone.glsl").read_text()
    src = (f"#version {COMPUTE_VERSION}\nlayout(local_size_x = 1) in;\n{body}\n{body}\n"
           "layout(std430, binding = 0) buffer O { float v[]; };\n"
           "void main() { v[0] = cone_distance_falloff(v[1], 10.0); }\n")
    cs = ctx.compute_shader(src)
    buf = ctx.buffer(np.array([0.0, 5.0], dtype=np.float32).tobytes())
    buf.bind_to_storage_buffer(0)
    cs.run(1)
    got = np.frombuffer(buf.read(), dtype=np.float32)[0]
    assert got == pytest.approx((1 - 0.5 ** 4) ** 2 / 26, rel=1e-6)

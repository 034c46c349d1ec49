"""Each rejection criterion of the temporal history, on its own (common/temporal.glsl).

``temporal_weights`` keeps a history texel only if it saw the same surface: within
``TEMPORAL_PLANE_TOL`` x depth of the point's tangent plane, with a normal within
``TEMPORAL_NORMAL_TOL`` (octahedral), not empty, background only for background, inside
the history, and the point in front of last frame's camera. The accumulation tests
(tests/test_temporal_accumulation.py) move boxes and lamps, where several criteria
reject at once, so dropping any one of them went unseen (issue 19). Here a 4 x 4 history
whose four taps all pass is changed one tap and one criterion at a time, through
``shaders/tests/temporal_weights.comp``, and the four weights are read back.

Set-up: last frame's camera looks down -z with a 90 degree field of view on a 4 x 4
history of full-resolution pixels (scale 1); the point (0, 0, -2) with normal +z lands
between texels (1, 1), (2, 1), (1, 2) and (2, 2), each with bilinear weight 1/4. A
texel's depth d is the distance along its view ray (z = -1), so the plane test reads
|2 - d| <= 0.03 x 2."""

from __future__ import annotations

import numpy as np
import pytest

from umbra.engine.gl.shaders import compute

FAR = 100.0
# Gather order of the four taps: texel (x, y) of each weight.
TAPS = [(1, 2), (2, 2), (2, 1), (1, 1)]


def oct_e(n):
    n = np.asarray(n, float) / np.abs(n).sum()
    return n[:2] if n[2] >= 0 else (1 - np.abs(n[[1, 0]])) * np.where(n[:2] >= 0, 1, -1)


def snorm2(e) -> int:
    a, b = (int(np.int16(round(float(np.clip(v, -1, 1)) * 32767))) & 0xFFFF for v in e)
    return a | (b << 16)


def history(depth=2.0, e=(0.0, 0.0), changes=()):
    """(4, 4, 4) uint32 texels: depth bits, -, -, packed normal; ``changes`` maps a texel
    (x, y) to its (depth, e)."""
    h = np.zeros((4, 4, 4), np.uint32)
    for y in range(4):
        for x in range(4):
            d, ee = dict(changes).get((x, y), (depth, e))
            h[y, x, 0] = np.float32(d).view(np.uint32)
            h[y, x, 3] = snorm2(ee)
    return h


@pytest.fixture(scope="module")
def run(_gl_session):
    ctx = _gl_session
    prog = compute(ctx, "tests/temporal_weights.comp")
    n, f = 0.1, FAR
    proj = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -(f + n) / (f - n), -2 * f * n / (f - n)],
                     [0, 0, -1, 0]], np.float32)
    prog["prev_proj"].write(proj.T.copy().tobytes())         # column-major
    # Pixel q's view ray (z = -1): x from -1 at the left edge to +1 at the right.
    prog["prev_ray0"].value = (-1 + 0.5 / 2, -1 + 0.5 / 2, -1.0)
    prog["prev_ray_dx"].value = (0.5, 0.0, 0.0)
    prog["prev_ray_dy"].value = (0.0, 0.5, 0.0)
    prog["full_size"].value = (4.0, 4.0)
    prog["scale"].value = 1
    prog["far"].value = FAR
    prog["hist"].value = 0

    def go(hist, points, normals=None):
        pts = np.asarray(points, np.float32).reshape(-1, 3)
        nrm = np.tile([0, 0, 1], (len(pts), 1)) if normals is None else np.asarray(normals)
        rec = np.zeros((len(pts), 2, 4), np.float32)
        rec[:, 0, :3], rec[:, 1, :3] = pts, nrm
        tex = ctx.texture((4, 4), 4, hist.tobytes(), dtype="u4")
        tex.filter = (0x2600, 0x2600)                          # NEAREST
        tex.use(0)
        inp, out = ctx.buffer(rec.tobytes()), ctx.buffer(reserve=len(pts) * 16)
        inp.bind_to_storage_buffer(0)
        out.bind_to_storage_buffer(1)
        prog.run(len(pts))
        ctx.finish()
        w = np.frombuffer(out.read(), np.float32).reshape(-1, 4).copy()
        for o in (tex, inp, out):
            o.release()
        return w

    return go


P = (0.0, 0.0, -2.0)
QUARTER = [0.25, 0.25, 0.25, 0.25]


def test_the_reference_history_keeps_all_four_taps(run):
    np.testing.assert_allclose(run(history(), [P])[0], QUARTER, atol=1e-6)


def test_bilinear_weights_follow_the_point_within_the_footprint(run):
    # Full-res x = 2.25 (u = 1.75, f.x = 0.75), y = 1.75 (f.y = 0.25).
    p = (0.125 * 2, -0.125 * 2, -2.0)
    fx, fy = 0.75, 0.25
    want = [(1 - fx) * fy, fx * fy, fx * (1 - fy), (1 - fx) * (1 - fy)]
    np.testing.assert_allclose(run(history(), [p])[0], want, atol=1e-5)


@pytest.mark.parametrize("tap", range(4))
def test_a_texel_off_the_tangent_plane_is_rejected_alone(run, tap):
    texel = TAPS[tap]
    near = run(history(changes={texel: (2.05, (0, 0))}), [P])[0]      # 0.05 <= 0.06: kept
    far = run(history(changes={texel: (2.07, (0, 0))}), [P])[0]       # 0.07 > 0.06
    behind = run(history(changes={texel: (1.93, (0, 0))}), [P])[0]
    np.testing.assert_allclose(near, QUARTER, atol=1e-6)
    want = np.array(QUARTER)
    want[tap] = 0.0
    np.testing.assert_allclose(far, want, atol=1e-6)
    np.testing.assert_allclose(behind, want, atol=1e-6)


def test_the_plane_tolerance_grows_with_depth(run):
    # At depth 8 the tolerance is 0.24: a texel 0.2 off is kept, 0.3 off is not.
    p = (0.0, 0.0, -8.0)
    kept = run(history(depth=8.0, changes={(2, 2): (8.2, (0, 0))}), [p])[0]
    gone = run(history(depth=8.0, changes={(2, 2): (8.3, (0, 0))}), [p])[0]
    np.testing.assert_allclose(kept, QUARTER, atol=1e-6)
    np.testing.assert_allclose(gone, [0.25, 0.0, 0.25, 0.25], atol=1e-6)


@pytest.mark.parametrize("e, kept", [((0.09, 0.0), True), ((0.0, -0.09), True),
                                     ((0.11, 0.0), False), ((0.0, 0.11), False),
                                     ((0.08, 0.08), False), ((0.06, -0.06), True)])
def test_a_texel_whose_normal_differs_is_rejected_alone(run, e, kept):
    w = run(history(changes={(2, 1): (2.0, e)}), [P])[0]
    np.testing.assert_allclose(w, QUARTER if kept else [0.25, 0.25, 0.0, 0.25], atol=1e-6)


def test_the_normal_is_compared_with_the_points_own(run):
    # Every texel and the point tilted alike: all kept; the point alone tilted: none.
    n = np.array([0.3, 0.0, 1.0])
    n /= np.linalg.norm(n)
    e = oct_e(n)
    p = np.array(P)
    # A tilted plane through p: a texel's depth d puts d * ray on it.
    hist = np.zeros((4, 4, 4), np.uint32)
    for y in range(4):
        for x in range(4):
            ray = np.array([-0.75 + 0.5 * x, -0.75 + 0.5 * y, -1.0])
            d = p @ n / (ray @ n)
            hist[y, x, 0] = np.float32(d).view(np.uint32)
            hist[y, x, 3] = snorm2(e)
    np.testing.assert_allclose(run(hist, [p], [n])[0], QUARTER, atol=1e-6)
    np.testing.assert_allclose(run(history(), [p], [n])[0], [0, 0, 0, 0], atol=1e-6)


def test_an_empty_texel_is_rejected_alone(run):
    w = run(history(changes={(1, 1): (0.0, (0, 0))}), [P])[0]
    np.testing.assert_allclose(w, [0.25, 0.25, 0.25, 0.0], atol=1e-6)
    # Even where the plane test alone would keep it: a surface seen edge-on through the
    # camera (normal +x, so dot(p, n) = 0 and depth 0 lies on the plane).
    side = history(e=(1.0, 0.0), changes={(1, 1): (0.0, (1.0, 0.0))})
    np.testing.assert_array_equal(run(side, [P], [(1.0, 0.0, 0.0)])[0], [0, 0, 0, 0])


def test_a_background_texel_is_rejected_for_a_point_just_short_of_the_background(run):
    # z = 99.8 < 0.999 far is a surface; a texel at the far plane is background even
    # though it lies within the plane tolerance (0.03 x 99.8) of it.
    p = (0.0, 0.0, -99.8)
    w = run(history(depth=99.8, changes={(2, 1): (FAR, (0, 0))}), [p])[0]
    np.testing.assert_allclose(w, [0.25, 0.25, 0.0, 0.25], atol=1e-6)


def test_background_matches_background_only(run):
    bg = {(1, 2): (FAR, (0, 0))}
    np.testing.assert_allclose(run(history(changes=bg), [P])[0], [0.0, 0.25, 0.25, 0.25], atol=1e-6)
    # A background point: only background taps count (by depth alone, any normal).
    p_bg = (0.0, 0.0, -FAR)
    np.testing.assert_allclose(run(history(changes=bg), [p_bg])[0], [0.25, 0, 0, 0], atol=1e-6)
    all_bg = history(depth=FAR, e=(0.5, 0.2))
    np.testing.assert_allclose(run(all_bg, [p_bg])[0], QUARTER, atol=1e-6)


def test_taps_outside_the_history_are_rejected(run):
    # Full-res x = 0.2: u = -0.3, the footprint's left column is x = -1 (outside, its
    # fetch clamped to column 0), f.x = 0.7; likewise past the top edge.
    w = run(history(), [(-0.9 * 2, 0.0, -2.0)])[0]
    np.testing.assert_allclose(w, [0.0, 0.35, 0.35, 0.0], atol=1e-5)
    w = run(history(), [(0.0, 0.9 * 2, -2.0)])[0]          # y = 3.8: u = 3.3, top row y = 4
    np.testing.assert_allclose(w, [0.0, 0.0, 0.35, 0.35], atol=1e-5)


def test_a_point_behind_last_frames_camera_keeps_nothing(run):
    # (Its plane tolerance is negative there, so the clip.w test is a second guard.)
    w = run(history(depth=2.0), [(0.0, 0.0, 2.0)])[0]
    np.testing.assert_array_equal(w, [0, 0, 0, 0])

"""Shared fixtures. ``gl_ctx``: ONE standalone headless OpenGL context for the whole
session (creating contexts is slow on llvmpipe and some drivers leak them), with
``ctx.error`` checked before and after every test that uses it; tests are skipped where
no OpenGL 4.3 context can be made."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import settings

# Hypothesis profiles. "ci" (selected by .ci/run through HYPOTHESIS_PROFILE=ci) is
# derandomised: the same examples on every run, so CI cannot fail on a random day; a
# failure prints the reproducing blob. "dev" explores more examples for local runs
# (HYPOTHESIS_PROFILE=dev python -m pytest). Without the variable: Hypothesis' default.
settings.register_profile("ci", derandomize=True, print_blob=True, database=None, deadline=None)
settings.register_profile("dev", max_examples=500, deadline=None)
if os.environ.get("HYPOTHESIS_PROFILE"):
    settings.load_profile(os.environ["HYPOTHESIS_PROFILE"])

# Umbra's disk cache (guards' path trees, fair generated levels) goes to a folder of this
# run, not the user's ~/.cache/umbra: tests start cold and leave nothing behind.
if "UMBRA_CACHE_DIR" not in os.environ:
    import tempfile

    os.environ["UMBRA_CACHE_DIR"] = tempfile.mkdtemp(prefix="umbra-test-cache-")

# Under CI=true a skipped test fails the run: "0 skipped" is enforced, not observed.
FAIL_ON_SKIP = os.environ.get("CI", "").lower() in ("1", "true", "yes")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if FAIL_ON_SKIP and report.skipped and not hasattr(report, "wasxfail"):
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        report.outcome = "failed"
        report.longrepr = f"skipped under CI=true (skips fail in CI): {reason}"


# CI sets UMBRA_REQUIRE_GL=1: there a missing OpenGL context is a failure, not a skip,
# so a machine with broken Mesa cannot pass green by skipping every GL test.
REQUIRE_GL = os.environ.get("UMBRA_REQUIRE_GL") == "1"


def no_gl(reason: str):
    """Skip (or, with UMBRA_REQUIRE_GL=1, fail) a test that needs OpenGL."""
    if REQUIRE_GL:
        pytest.fail(f"UMBRA_REQUIRE_GL=1 but {reason}")
    pytest.skip(reason)


@pytest.fixture(scope="session")
def _gl_session():
    try:
        from umbra.engine.gl.context import create_headless

        ctx = create_headless()
    except Exception as exc:  # no GL at all on this machine: skip, don't fail
        no_gl(f"no OpenGL 4.3 context: {exc}")
    yield ctx
    ctx.release()


@pytest.fixture
def gl_ctx(_gl_session):
    ctx = _gl_session
    assert ctx.error == "GL_NO_ERROR", "GL error left over from an earlier test"
    # moderngl re-binds the framebuffer it last bound (after a read, a blit, a new
    # framebuffer): if an earlier test released that one, the re-bind names a deleted
    # framebuffer (Mesa: "GL_INVALID_OPERATION in glBindFramebuffer(non-gen name)") in
    # whichever test comes next in this worker. Each test starts on the default one.
    ctx.detect_framebuffer(0).use()
    yield ctx
    ctx.finish()
    assert ctx.error == "GL_NO_ERROR"
    ctx.detect_framebuffer(0).use()


# -- scene helpers (no GL; used through the ``kit`` fixture) ------------------------
SIZE = (128, 96)


def frame(camera, boxes=(), spotlights=(), floor=50.0, ambient=0.1, color=(0.5, 0.5, 0.5)):
    from umbra.engine.frame import FrameDescription

    boxes = np.asarray(boxes, float).reshape(-1, 2, 3)
    return FrameDescription(
        camera=camera, box_min=boxes[:, 0], box_max=boxes[:, 1],
        box_color=np.tile(color, (len(boxes), 1)), spotlights=tuple(spotlights),
        floor_min=np.array([-floor, -floor]), floor_max=np.array([floor, floor]),
        ambient=ambient)


def world_positions(renderer, view) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(H, W, 3) world positions and normals of every pixel, float64, and a geometry mask."""
    w, h = view.size
    depth = renderer.read("depth")[..., 0].astype(float)
    normal = renderer.read("normal").astype(float)
    xs = (np.arange(w) + 0.5) / w * 2 - 1
    ys = 1 - (np.arange(h) + 0.5) / h * 2          # row 0 is the top of the image
    ndc = np.stack(np.broadcast_arrays(xs[None, :], ys[:, None], 1.0, 1.0), axis=-1)
    inv_proj = np.linalg.inv(renderer.last_view.proj.astype(float))
    ray = ndc @ inv_proj.T
    ray = ray[..., :3] / ray[..., 3:]
    ray = ray / -ray[..., 2:3]
    pv = ray * depth[..., None]
    inv_view = np.linalg.inv(view.view.astype(float))
    pw = pv @ inv_view[:3, :3].T + inv_view[:3, 3]
    nw = normal[..., :3] @ inv_view[:3, :3].T
    mask = depth < 0.999 * view.far
    return pw, nw, mask


@pytest.fixture
def kit():
    """Scene helpers for the renderer tests: ``kit.frame(...)``, ``kit.world_positions(...)``."""
    import types

    return types.SimpleNamespace(frame=frame, world_positions=world_positions, SIZE=SIZE)

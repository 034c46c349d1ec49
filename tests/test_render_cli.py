"""``umbra render``: every view of a shipped level, lossless .npy, one-line errors."""

from __future__ import annotations

import numpy as np
import pygame
import pytest

from umbra.cli import main

pytestmark = pytest.mark.gl


def run(*args) -> int:
    return main(["render", *args])


def test_every_view_renders(gl_ctx, tmp_path, capsys):
    for view in ("final", "albedo", "normal", "depth", "ao-raw", "ao", "direct", "shadow",
                 "shadow-map"):
        out = tmp_path / f"{view}.png"
        assert run("tutorial", "--size", "64x40", "--view", view, "--out", str(out)) == 0
        # Read back as numbers: the frame's size (the shadow map its own), not blank.
        # What each view shows is checked in tests/test_gaps_render.py.
        img = pygame.surfarray.array3d(pygame.image.load(str(out)))
        assert img.shape == ((1024, 1024, 3) if view == "shadow-map" else (64, 40, 3))
        assert img.max() > img.min()


def test_npy_is_the_raw_float_target(gl_ctx, tmp_path):
    out = tmp_path / "depth.npy"
    assert run("warehouse", "--size", "48x32", "--view", "depth", "--time", "3.5",
               "--ao-samples", "4", "--out", str(out)) == 0
    depth = np.load(out)
    assert depth.shape == (32, 48, 1) and depth.dtype == np.float32
    assert np.all(np.isfinite(depth)) and depth.min() > 0


@pytest.mark.parametrize("bad", [
    ["--size", "12"], ["--size", "0x10"], ["--camera", "1,2"], ["--camera", "1,1,1", "--target", "1,1,1"],
    ["--view", "nope"], ["--ao-samples", "0"], ["--ao-radius", "-1"], ["--out-suffix"],
    ["--ao-radius", "10.5"], ["--ao-radius", "nan"], ["--ao-radius", "0"],
    ["--camera", "1e5,2,3"], ["--target", "0,-20000,0"], ["--camera", "nan,1,1"],
    ["--target", "inf,0,0"], ["--ao-samples", "1025"], ["--vl-steps", "0"], ["--vl-steps", "4097"],
    ["--vl-density", "-0.1"], ["--vl-density", "inf"], ["--time", "nan"], ["--time=-inf"],
    ["--vl-density", "1e300"], ["--vl-density", "1000.5"],
])
def test_bad_input_is_one_line_error(gl_ctx, tmp_path, capsys, bad):
    out = str(tmp_path / ("x.jpg" if bad == ["--out-suffix"] else "x.png"))
    args = [] if bad == ["--out-suffix"] else list(bad)
    if "--size" not in args:
        args += ["--size", "32x24"]
    assert run("tutorial", *args, "--out", out) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("umbra render:") and "\n" not in err
    # The message names the option that was wrong, and the value given where there is one.
    option = "--out" if bad == ["--out-suffix"] else bad[0].split("=")[0]
    assert option in err, err
    if len(bad) == 4:                      # --camera equal to --target: both are named
        assert "--target" in err, err
    else:
        value = out if bad == ["--out-suffix"] else bad[0].split("=", 1)[1] if "=" in bad[0] else bad[1]
        as_float = {("--ao-radius", "-1"): "-1.0", ("--ao-radius", "0"): "0.0",
                    ("--vl-density", "1e300"): "1e+300"}   # echoed as the parsed float
        assert as_float.get((option, value), value) in err, err


@pytest.mark.parametrize("out, words", [
    ("/proc/x.png", ["cannot write", "/proc/x.png"]),    # pygame.error from image.save
    ("/proc/x.npy", ["cannot write", "/proc/x.npy"]),    # FileNotFoundError from np.save
    ("TMP/missing/x.png", ["output folder does not exist"]),
    ("TMP/folder.npy", ["is a folder"]),
])
def test_unwritable_out_is_one_line_error(gl_ctx, tmp_path, capsys, out, words):
    (tmp_path / "folder.npy").mkdir()
    out = out.replace("TMP", str(tmp_path))
    assert run("tutorial", "--size", "32x24", "--out", out) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("umbra render:") and "\n" not in err, err
    for w in words:
        assert w in err, err


def test_upper_case_npy_suffix_is_kept(gl_ctx, tmp_path):
    out = tmp_path / "depth.NPY"
    assert run("tutorial", "--size", "16x12", "--view", "depth", "--out", str(out)) == 0
    assert np.load(out).shape == (12, 16, 1) and not (tmp_path / "depth.NPY.npy").exists()


def test_bounds_at_the_limits_are_accepted(gl_ctx, tmp_path):
    out = tmp_path / "x.png"
    assert run("tutorial", "--size", "16x12", "--ao-radius", "10", "--ao-samples", "1",
               "--vl-steps", "1", "--vl-density", "0", "--camera", "1e4,5,-1e4",
               "--target", "0,0,0", "--out", str(out)) == 0
    raw = tmp_path / "vl.npy"
    assert run("tutorial", "--size", "16x12", "--vl-density", "1000", "--view", "volumetric-raw",
               "--out", str(raw)) == 0
    assert np.isfinite(np.load(raw)).all()


def test_huge_vl_density_is_rejected_without_gl(tmp_path, capsys):
    """1e300 per metre used to render and write inf; now a one-line error before any GL."""
    out = tmp_path / "d.npy"
    assert run("tutorial", "--vl-density", "1e300", "--view", "volumetric-raw", "--out", str(out)) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("umbra render:") and "\n" not in err and "--vl-density" in err, err
    assert "1000" in err and not out.exists()


def test_a_shadow_map_view_out_of_range_is_refused_before_rendering(gl_ctx, tmp_path, capsys,
                                                                    monkeypatch):
    from umbra.engine.gl.renderer import Renderer

    def no_frame(self, frame, timed=False):
        raise AssertionError("rendered a frame for a --view that cannot exist")

    monkeypatch.setattr(Renderer, "render", no_frame)
    out = tmp_path / "x.png"
    assert run("tutorial", "--size", "64x40", "--view", "shadow-map99", "--out", str(out)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "shadow-map99" in err[0] and "shadow maps (shadow-map0 .. " in err[0]
    assert not out.exists()

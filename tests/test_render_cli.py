"""``umbra render``: every view of a shipped level, lossless .npy, one-line errors."""

from __future__ import annotations

import numpy as np
import pygame
import pytest

from umbra.cli import main
from scipy import ndimage
from umbra.game.level import load_level
from umbra.game.view.scene import default_camera
from umbra.commands.render import to_display
from umbra.paths import resolve_level

pytestmark = pytest.mark.gl


def run(*args) -> int:
    return main(["render", *args])


def test_every_view_renders(gl_ctx, tmp_path, capsys):
    for view in ("final", "albedo", "normal", "depth", "ao-raw", "ao", "direct", "shadow",
                 "shadow-map"):
        out = tmp_path / f"{view}.png"
        assert run("tutorial", "--size", "64x40", "--view", view, "--out", str(out)) == 0
        # Read back as numbers: the frame's size (the shadow map its own), not blank.
        # What each view shows is checked below (the views by what they show).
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


# --------------------------------------------------------------------------------------
# Moved from test_gaps_render.py, whose docstring said: ``umbra render``'s nine static
# views checked by what they show, read back as numbers. Each view of the tutorial is
# rendered twice through the command, as ``.png`` (what a user looks at) and ``.npy``
# (the raw target), from the level's default camera. The PNG is decoded and must be the
# displayed form of the raw target (same orientation, same mapping, 8-bit rounding);
# then each view is checked for its meaning: albedo holds the level's colours, normals
# are unit vectors and the floor's point up, depth grows with distance (and the PNG is
# brighter nearer), AO lies in [0, 1] and is darker in creases than on open floor,
# direct light is zero exactly where the shadow view says no light arrives, the final
# image is brighter where direct light falls, the shadow map's PNG is its depth
# normalised.
# --------------------------------------------------------------------------------------

VIEWS = ("final", "albedo", "normal", "depth", "ao-raw", "ao", "direct", "shadow", "shadow-map")
SIZE = (128, 80)


def read_png(path) -> np.ndarray:
    import pygame

    return pygame.surfarray.array3d(pygame.image.load(str(path))).transpose(1, 0, 2).astype(int)


@pytest.fixture(scope="module")
def views(_gl_session, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("views")
    out = {}
    for v in VIEWS:
        for ext in ("png", "npy"):
            assert main(["render", "tutorial", "--size", f"{SIZE[0]}x{SIZE[1]}", "--view", v,
                         "--out", str(tmp / f"{v}.{ext}")]) == 0
        out[v] = (read_png(tmp / f"{v}.png"), np.load(tmp / f"{v}.npy"))
    return out


@pytest.fixture(scope="module")
def scene():
    level = load_level(resolve_level("tutorial"))
    return level, default_camera(level)


def masks(views, level):
    """Geometry pixels, and floor pixels (albedo = the level's floor colour)."""
    albedo = views["albedo"][1]
    geo = albedo[..., 3] > 0
    floor = geo & (np.abs(albedo[..., :3] - level.floor_color).max(axis=2) < 1.5 / 255)
    # Off the floor's edge pixels, where a box side and the floor meet at equal depth
    # (either may win there, and each view is a separate render).
    return geo, ndimage.binary_erosion(floor)


@pytest.mark.parametrize("view", VIEWS)
def test_png_is_the_displayed_raw_target(views, scene, view):
    png, raw = views[view]
    name = view.replace("-", "_").replace("shadow_map", "shadow_map0")
    want = np.clip(to_display(name, raw, scene[1].far), 0, 1) * 255
    assert png.shape == raw.shape[:2] + (3,)
    # Two renders: at most a few pixels where faces meet at equal depth may differ.
    off = (np.abs(png - want) > 0.5 + 1e-3).any(axis=2)
    assert off.mean() < 0.002, np.argwhere(off)[:5]
    assert png.max() > png.min()          # not a blank image


def test_albedo_holds_the_level_colours(views, scene):
    level, _ = scene
    png = views["albedo"][0]
    geo, floor = masks(views, level)
    colours = np.array([level.floor_color] + [b.color for b in level.boxes])
    px = png[geo] / 255.0
    d = np.abs(px[:, None, :] - colours[None, :, :]).max(axis=2).min(axis=1)
    # Nearly every pixel is a floor or box colour (the rest: guards' and player's bodies).
    assert np.mean(d <= 1.0 / 255 + 1e-9) > 0.95
    assert floor.mean() > 0.15
    assert (png[~geo] == 0).all()


def test_normals_are_unit_and_the_floor_points_up(views, scene):
    level, cam = scene
    png, raw = views["normal"]
    geo, floor = masks(views, level)
    n = png / 255.0 * 2 - 1
    np.testing.assert_allclose(np.linalg.norm(n[geo], axis=1), 1.0, atol=0.02)
    # World up (0, 1, 0) in the camera's frame: right, up and back axes of the look-at.
    f = np.subtract(cam.target, cam.eye)
    f = f / np.linalg.norm(f)
    s = np.cross(f, [0.0, 1.0, 0.0])
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    up_view = np.array([s[1], u[1], -f[1]])
    assert np.abs(n[floor] - up_view).max() < 0.01
    assert np.abs(raw[floor][:, :3] - up_view).max() < 2e-3
    # The boxes' sides are not floor: some geometry pixels point elsewhere.
    assert (np.abs(n[geo & ~floor] - up_view).max(axis=1) > 0.5).sum() > 20


def test_depth_grows_with_distance_and_the_png_is_brighter_nearer(views, scene):
    level, cam = scene
    png, raw = views["depth"]
    geo, floor = masks(views, level)
    d = raw[..., 0]
    # The camera looks down at the floor: on the floor plane the distance falls
    # strictly from each row to the one below it (nearer the camera).
    pair = floor[:-1] & floor[1:]
    assert pair.sum() > 1000
    assert (d[:-1][pair] > d[1:][pair]).all()
    g = png[..., 0]
    assert (g[1:][pair] >= g[:-1][pair]).all() and (g[1:][pair] > g[:-1][pair]).mean() > 0.5
    # Nearest pixel white, farthest geometry black-ish, background black.
    assert g[geo].max() == 255 and g[np.unravel_index(np.argmax(np.where(geo, d, -1)), d.shape)] == 0
    assert (g[~geo] == 0).all()
    # The values: a floor pixel's depth (along the view axis) is where its ray through
    # the pixel centre meets the plane y = 0, from the camera's own parameters.
    H, W = d.shape
    t = np.tan(np.radians(cam.fov_y) / 2)
    xs = ((np.arange(W) + 0.5) / W * 2 - 1) * t * W / H
    ys = (1 - (np.arange(H) + 0.5) / H * 2) * t
    f = np.subtract(cam.target, cam.eye)
    f = f / np.linalg.norm(f)
    s = np.cross(f, [0.0, 1.0, 0.0])
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    ray_y = xs[None, :] * s[1] + ys[:, None] * u[1] + f[1]   # world y of the ray per unit depth
    want = cam.eye[1] / -ray_y
    np.testing.assert_allclose(d[floor], want[floor], rtol=2e-3)
    assert d[geo].max() < cam.far


@pytest.mark.parametrize("view", ["ao-raw", "ao"])
def test_ao_in_unit_range_and_darker_in_creases(views, scene, view):
    level, _ = scene
    png, raw = views[view]
    geo, floor = masks(views, level)
    ao = raw[..., 0]
    assert ao[geo].min() >= 0.0 and ao[geo].max() <= 1.0
    # Open floor (at least 6 px from any box pixel) is unoccluded, thanks to beta; the
    # floor darkens only next to boxes, where it meets their sides: every dark floor
    # pixel lies within 3 px of a box, and there are such pixels.
    near_box = ndimage.distance_transform_edt(~(geo & ~floor))
    open_floor = floor & (near_box >= 6)
    assert open_floor.sum() > 150
    assert ao[open_floor].mean() > 0.99
    dark = floor & (ao < 0.85)
    assert dark.sum() >= 10
    assert near_box[dark].max() <= 3
    assert ao[dark].mean() < ao[open_floor].mean() - 0.15
    g = png[..., 0]
    assert g[dark].mean() < g[open_floor].mean() - 35


def test_direct_light_only_where_the_shadow_view_lets_light_in(views, scene):
    geo, _ = masks(views, scene[0])
    shadow = views["shadow"][1]
    direct = views["direct"][1][..., :3].sum(axis=2)
    vis, cover = shadow[..., 0], shadow[..., 1]
    assert (direct[vis == 0] == 0).all()
    lit = geo & (vis > 0)
    assert lit.sum() > 100 and (direct[lit] > 0).mean() > 0.99
    # The shadow PNG: black where no light covers, 0.25..1 grey where one does.
    g = views["shadow"][0][..., 0]
    assert (g[cover == 0] == 0).all() and (g[cover > 0] >= 63).all()
    # Partly or fully shadowed pixels inside a light's cone exist (the crates' shadows).
    assert ((cover > 0) & (vis < 0.5 * cover) & geo).sum() > 20


def test_final_is_brighter_where_direct_light_falls(views, scene):
    _, floor = masks(views, scene[0])
    final = views["final"][0].sum(axis=2)
    direct = views["direct"][1][..., :3].sum(axis=2)
    lit = floor & (direct > 0.3)
    dark = floor & (direct == 0)
    assert lit.sum() > 50 and dark.sum() > 50
    assert final[lit].mean() > final[dark].mean() + 60


def test_shadow_map_png_is_its_depth_normalised(views):
    png, raw = views["shadow-map"]
    d = raw[..., 0].ravel()
    g = png[..., 0].ravel()
    hit = d < 1.0
    assert hit.mean() > 0.5
    assert g[hit].min() == 0 and g[hit].max() == 255
    order = np.argsort(d[hit], kind="stable")
    assert (np.diff(g[hit][order]) >= 0).all()         # monotone in the stored depth

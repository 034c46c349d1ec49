"""``umbra render``: draw one frame of a level headless, as PNG or lossless .npy.

::

    umbra render warehouse --out frame.png
    umbra render warehouse --view ao-raw --size 480x270 --out ao.png
    umbra render warehouse --view direct --out direct.npy    # float32 (H, W, C)

``--view`` names any render target of the pipeline (``final``, ``albedo``,
``normal``, ``depth``, ``ao-raw``, ``ao``, ``direct``, ``shadow``, ``shadow-map``, and
whatever later passes add, e.g. ``volumetric``); dashes and underscores are the same.
PNG views are mapped for the eye (normals to 0.5 + n/2, depth and shadow maps
normalised, HDR light tone-mapped); ``.npy`` holds the raw target. ``--view direct``
and ``--view shadow`` draw the spotlights at full resolution (``direct_scale`` 1; the
presets draw them on the half-resolution effects grid), ``shadow`` with ``stats``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from umbra.cli import UserError
from umbra.commands import add_level_argument
from umbra.paths import resolve_level

DEFAULT_SIZE = (960, 540)
MAX_COORD = 1e4          # m: --camera / --target coordinates
MAX_AO_RADIUS = 10.0     # m
MAX_VL_DENSITY = 1000.0  # per metre: far past opaque fog; larger overflows the float32 targets
STATIC_VIEWS = ("final", "albedo", "normal", "depth", "ao-raw", "ao", "direct", "shadow",
                "shadow-map", "zbuffer", "volumetric")
MAX_TIME = 1e6           # s: --time (guards' poses are periodic; past this it is a typo)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "render", help="render one frame of a level to PNG / .npy (headless)",
        description="Render one frame of a level with the deferred pipeline, headless.")
    add_level_argument(p)
    p.add_argument("--out", "-o", required=True, type=Path,
                   help="output file: .png (for viewing) or .npy (raw float32 target)")
    p.add_argument("--size", default=None, metavar="WxH",
                   help=f"image size (default {DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]})")
    p.add_argument("--camera", default=None, metavar="X,Y,Z",
                   help=f"eye position (world metres, each within +-{MAX_COORD:g}; default: "
                        f"above the world's maximum-z edge, the bottom of the level map, 0.75 x its "
                        f"larger side up, so the frame is turned like the map)")
    p.add_argument("--target", default=None, metavar="X,Y,Z",
                   help="point looked at (default: the centre of the floor)")
    p.add_argument("--view", default="final", metavar="NAME",
                   help="render target to write: " + ", ".join(STATIC_VIEWS)
                        + ", or any target a later pass adds (default final)")
    p.add_argument("--ao-samples", type=int, default=None, metavar="N",
                   help="AO samples per pixel (1..1024)").settings_field = "ao_samples"
    p.add_argument("--ao-radius", type=float, default=None, metavar="R",
                   help=f"AO radius (metres, at most {MAX_AO_RADIUS:g})"
                   ).settings_field = "ao_radius"
    p.add_argument("--no-ao", action="store_true", help="disable ambient obscurance")
    p.add_argument("--vl-steps", type=int, default=None, metavar="N",
                   help="volumetric step budget (max samples per pixel per light, 1..4096)"
                   ).settings_field = "vl_steps"
    p.add_argument("--vl-density", type=float, default=None, metavar="S",
                   help=f"volumetric scattering density (per metre, 0..{MAX_VL_DENSITY:g})"
                   ).settings_field = "vl_density"
    p.add_argument("--no-vl", action="store_true", help="disable volumetric spotlights")
    p.add_argument("--time", type=float, default=0.0, metavar="T",
                   help="game time (s): guards stand at their patrol poses at T (default 0)")
    p.add_argument("--quality", choices=("baseline", "low", "medium", "high"), default=None,
                   help="settings preset; size still comes from --size (default: none, "
                        "RenderSettings' defaults; --ao-* and --vl-* override either)")
    p.set_defaults(func=cmd_render)


def parse_size(text: str | None) -> tuple[int, int]:
    if text is None:
        return DEFAULT_SIZE
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise UserError(f"--size must look like 960x540, got {text!r}") from None
    if not (1 <= w <= 8192 and 1 <= h <= 8192):
        raise UserError(f"--size must be between 1x1 and 8192x8192, got {text!r}")
    return w, h


def parse_vec3(text: str, option: str) -> tuple[float, float, float]:
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        v = ()
    if len(v) != 3 or not np.all(np.isfinite(v)):
        raise UserError(f"{option} must be three finite numbers X,Y,Z, got {text!r}")
    if max(abs(x) for x in v) > MAX_COORD:
        raise UserError(f"{option} coordinates must be within +-{MAX_COORD:g} m, got {text!r}")
    return v


def make_settings(args, size):
    from umbra.engine.gl.settings import PRESETS, RenderSettings

    s = PRESETS[args.quality] if args.quality else RenderSettings()
    changes = {"width": size[0], "height": size[1]}
    if args.ao_samples is not None:
        if not 1 <= args.ao_samples <= 1024:
            raise UserError(f"--ao-samples must be in 1..1024, got {args.ao_samples}")
        changes["ao_samples"] = args.ao_samples
    if args.ao_radius is not None:
        if not (np.isfinite(args.ao_radius) and 0 < args.ao_radius <= MAX_AO_RADIUS):
            raise UserError(f"--ao-radius must be in (0, {MAX_AO_RADIUS:g}] metres, "
                            f"got {args.ao_radius}")
        changes["ao_radius"] = args.ao_radius
    if args.no_ao:
        changes["ao"] = False
    if args.vl_steps is not None:
        if not 1 <= args.vl_steps <= 4096:
            raise UserError(f"--vl-steps must be in 1..4096, got {args.vl_steps}")
        changes["vl_steps"] = args.vl_steps
    if args.vl_density is not None:
        if not (np.isfinite(args.vl_density) and 0 <= args.vl_density <= MAX_VL_DENSITY):
            raise UserError(f"--vl-density must be in 0..{MAX_VL_DENSITY:g} (per metre), "
                            f"got {args.vl_density:g}")
        changes["vl_density"] = args.vl_density
    if args.no_vl:
        changes["vl"] = False
    if getattr(args, "view", None) == "shadow":
        changes["stats"] = True   # the presets leave that target out
    if getattr(args, "view", None) in ("direct", "shadow"):
        changes["direct_scale"] = 1   # the presets draw them at half size (direct_scale)
    return s.with_(**changes)


def make_camera(args, level):
    from umbra.engine.frame import Camera
    from umbra.game.view.scene import default_camera

    cam = default_camera(level)
    if args.camera is None and args.target is None:
        return cam
    eye = parse_vec3(args.camera, "--camera") if args.camera else cam.eye
    target = parse_vec3(args.target, "--target") if args.target else cam.target
    if np.linalg.norm(np.subtract(target, eye)) < 1e-6:
        raise UserError("--camera and --target must differ")
    return Camera(eye=eye, target=target, fov_y=cam.fov_y, near=cam.near, far=cam.far)


def _tonemap(x: np.ndarray) -> np.ndarray:
    x = np.maximum(x, 0.0)
    y = x / (1.0 + x)
    return np.where(y <= 0.0031308, 12.92 * y, 1.055 * np.power(y, 1 / 2.4) - 0.055)


def _normalise(x: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    vals = x[mask] if mask is not None else x
    if vals.size == 0:
        return np.zeros_like(x)
    lo, hi = float(vals.min()), float(vals.max())
    out = (x - lo) / (hi - lo) if hi > lo else np.zeros_like(x)
    return np.where(mask, out, 0.0) if mask is not None else out


def to_display(name: str, data: np.ndarray, far: float) -> np.ndarray:
    """Map target ``name`` (H, W, C float32) to displayable RGB in [0, 1]."""
    c = data.shape[2]
    if name == "final":
        rgb = data[..., :3]
    elif name == "normal":
        rgb = np.where(data[..., 3:4] > 0, data[..., :3] * 0.5 + 0.5, 0.0)
    elif name == "depth":
        d = data[..., 0]
        g = 1.0 - _normalise(d, d < 0.999 * far)   # near = bright
        rgb = np.repeat(np.where(d < 0.999 * far, g, 0.0)[..., None], 3, axis=2)
    elif name == "shadow":
        vis, cover = data[..., 0], data[..., 1]
        g = np.where(cover > 0, 0.25 + 0.75 * vis / np.maximum(cover, 1e-6), 0.0)
        rgb = np.repeat(g[..., None], 3, axis=2)   # black: no light; dark: shadowed; white: lit
    elif name.startswith("shadow_map") or name == "zbuffer":
        d = data[..., 0]
        rgb = np.repeat(_normalise(d, d < 1.0)[..., None], 3, axis=2)
    elif c == 1:
        rgb = np.repeat(np.clip(data, 0, 1), 3, axis=2) if data.max() <= 1.0 else \
            np.repeat(_tonemap(data), 3, axis=2)
    elif name == "albedo":
        rgb = data[..., :3]
    else:  # HDR light (direct, volumetric, ...)
        rgb = _tonemap(data[..., :3]) if c >= 3 else np.concatenate(
            [_tonemap(data), np.zeros(data.shape[:2] + (3 - c,), np.float32)], axis=2)
    return np.clip(np.nan_to_num(rgb), 0.0, 1.0)


def save_png(path: Path, rgb: np.ndarray) -> None:
    import os
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    import pygame

    img = (np.clip(rgb, 0, 1) * 255 + 0.5).astype(np.uint8)
    surf = pygame.surfarray.make_surface(np.ascontiguousarray(img.transpose(1, 0, 2)))
    try:
        pygame.image.save(surf, str(path))
    except pygame.error as exc:  # an unwritable file: pygame says "Couldn't open ..."
        raise UserError(f"cannot write {path}: {str(exc).strip() or 'pygame error'}") from None


def save_npy(path: Path, data: np.ndarray) -> None:
    try:
        with open(path, "wb") as f:   # a file object: np.save would append .npy to "x.NPY"
            np.save(f, data)
    except OSError as exc:
        raise UserError(f"cannot write {path}: {exc.strerror or exc}") from None


def cmd_render(args) -> int:
    from umbra.game.level import load_level
    from umbra.game.view.scene import build_frame

    size = parse_size(args.size)
    settings = make_settings(args, size)
    suffix = args.out.suffix.lower()
    if suffix not in (".png", ".npy"):
        raise UserError(f"--out must end in .png or .npy, got {str(args.out)!r}")
    if not args.out.parent.is_dir():
        raise UserError(f"output folder does not exist: {args.out.parent}")
    if args.out.is_dir():
        raise UserError(f"--out is a folder, not a file: {args.out}")
    if not (np.isfinite(args.time) and 0.0 <= args.time <= MAX_TIME):
        raise UserError(f"--time must be in 0..{MAX_TIME:g} seconds, got {args.time:g}")
    level = load_level(resolve_level(args.level))
    camera = make_camera(args, level)
    frame = build_frame(level, camera, args.time)

    from umbra.engine.gl.context import create_headless
    from umbra.engine.gl.renderer import standard_renderer

    try:
        ctx = create_headless()
    except RuntimeError as exc:
        raise UserError(str(exc)) from None
    renderer = standard_renderer(ctx, settings)
    try:
        view_name = args.view.replace("-", "_")
        if view_name == "shadow_map":
            view_name = "shadow_map0"

        def check(names):
            if view_name in names:
                return
            shown = sorted({n.replace("_", "-") for n in names} | {"shadow-map"})
            raise UserError(f"unknown --view {args.view!r}; choose from: {', '.join(shown)}")

        # Shadow maps exist only for lights that reach the view: count them before
        # rendering (the renderer's own culling, in numpy), so a bad name costs no frame.
        if view_name.startswith("shadow_map"):
            n_maps = len(renderer.view_info(frame).lights)
            index = view_name[len("shadow_map"):]
            if not (index.isdigit() and int(index) < n_maps):
                have = f"shadow-map0 .. shadow-map{n_maps - 1}" if n_maps else "none"
                raise UserError(f"unknown --view {args.view!r}: this frame has {n_maps} shadow "
                                f"maps ({have}), one per spotlight that reaches the view")
        else:
            check(renderer.view_names())
        # A preset with temporal accumulation converges over frames: render the still
        # frame as many times as its history is long, as a player standing still sees it.
        for _ in range(max(0, settings.temporal_frames - 1) if settings.temporal else 0):
            renderer.render(frame)
        view = renderer.render(frame)
        check(renderer.view_names())
        data = renderer.read(view_name)
        if suffix == ".npy":
            save_npy(args.out, data)
        else:
            save_png(args.out, to_display(view_name, data, view.far))
        print(f"{args.out}: {level.name} {args.view} {size[0]}x{size[1]}, "
              f"{len(view.lights)} spotlights drawn, {view.culled} culled")
    finally:
        renderer.release()
        ctx.release()
    return 0

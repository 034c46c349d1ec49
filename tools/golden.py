"""Golden images: reference frames of the renderer, compared by structural similarity.

    python tools/golden.py            # compare every case with tests/data/golden/, print SSIMs
    python tools/golden.py --update   # re-render every case, write the PNGs, print what changed

The cases (:func:`cases`, small sizes so the test stays fast): every bundled level's
default view at the game's default preset (``medium``), each other preset on the
warehouse, the ``ao`` and ``volumetric`` debug views, a lamp inside the view frustum and
one behind the camera lighting the floor in front of it. Each renders
:data:`FRAMES` frames of a still view (the temporal presets' history fills) and keeps
the last, as 8-bit RGB. ``tests/test_golden_images.py`` renders them again and fails
where the SSIM against the stored image (:func:`ssim`) is below :data:`THRESHOLD`: a
change that alters the look fails until someone decides it is wanted and reruns this
with ``--update`` (which prints each case's SSIM against the old image, so the commit
can say what changed).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

GOLDEN_DIR = ROOT / "tests" / "data" / "golden"
SIZE = (160, 96)
FRAMES = 6
# SSIM of a stored frame against itself re-rendered on the same driver is 1.0 (every
# step is deterministic, the dither included), so rounding elsewhere (another Mesa's
# half floats) costs little. On the warehouse case, measured: AO off 0.951, the ambient
# hemisphere 0.5 -> 0.3 0.988, the AO radius 0.6 -> 0.5 m 0.990, the hemisphere 0.5 ->
# 0.45 0.998 all fail at 0.995; the volumetric density 0.25 -> 0.2 (0.9994: thin beams
# over few pixels) passes. SSIM weighs structure over small shifts of brightness.
THRESHOLD = 0.995


@dataclass(frozen=True)
class Case:
    """One golden frame: a name (the PNG's stem), what to draw and which target to keep."""

    name: str
    preset: str
    level: str | None = None      # a bundled level's default view, or None: a lamp scene
    lamp: str | None = None       # "inside" or "behind" (the camera), for level None
    view: str = "final"


def cases() -> list[Case]:
    """Every golden case (see the module docstring)."""
    from umbra.engine.gl.settings import PRESETS
    from umbra.paths import bundled_levels

    out = [Case(f"level-{name}", "medium", level=name) for name in bundled_levels()]
    out += [Case(f"preset-{n}", n, level="warehouse") for n in PRESETS if n != "medium"]
    out += [Case(f"view-{v}", "medium", level="warehouse", view=v) for v in ("ao", "volumetric")]
    out += [Case(f"lamp-{w}", "medium", lamp=w) for w in ("inside", "behind")]
    return out


def lamp_frame(where: str):
    """A floor, two crates and one spotlight in front of the camera or behind it."""
    from umbra.engine.cone import Spotlight
    from umbra.engine.frame import Camera, FrameDescription

    cam = Camera(eye=(0.0, 2.5, 6.0), target=(0.0, 0.5, 0.0))
    if where == "inside":
        lamp = Spotlight(position=(0.5, 3.5, 0.0), direction=(-0.1, -1.0, 0.05),
                         outer_angle=np.radians(32), inner_angle=np.radians(20), range=8.0,
                         intensity=14.0, color=(1.0, 0.85, 0.65))
    else:   # apex behind the camera, lighting the floor the camera looks at
        lamp = Spotlight(position=(0.0, 3.0, 8.5), direction=(0.0, -0.5, -1.0),
                         outer_angle=np.radians(16), inner_angle=np.radians(10), range=14.0,
                         intensity=12.0, color=(0.75, 0.85, 1.0))
    boxes = np.array([[[-1.8, 0.0, -0.6], [-0.8, 1.2, 0.4]], [[0.6, 0.0, 0.8], [1.3, 0.7, 1.5]]])
    return FrameDescription(
        camera=cam, box_min=boxes[:, 0], box_max=boxes[:, 1],
        box_color=np.array([[0.6, 0.5, 0.4], [0.4, 0.5, 0.6]]), spotlights=(lamp,),
        floor_min=np.array([-12.0, -12.0]), floor_max=np.array([12.0, 12.0]), ambient=0.12)


def case_frame(case: Case):
    """The FrameDescription of ``case``."""
    if case.level is None:
        return lamp_frame(case.lamp)
    from umbra.game.level import load_level
    from umbra.game.view.scene import build_frame, default_camera
    from umbra.paths import resolve_level

    level = load_level(resolve_level(case.level))
    return build_frame(level, default_camera(level), 0.0)


def to_8bit(img: np.ndarray, view: str) -> np.ndarray:
    """A target as 8-bit RGB the way the game's debug views show it (hud.frag's modes)."""
    if view == "final":
        rgb = img[..., :3]
    elif view == "ao":
        rgb = np.repeat(np.clip(img[..., :1], 0, 1), 3, axis=-1)
    else:   # HDR light, x4, Reinhard, gamma 2.2 (VIEW_DISPLAY["volumetric"])
        x = np.maximum(img[..., :3] * 4.0, 0.0)
        rgb = (x / (1.0 + x)) ** (1 / 2.2)
    return (np.clip(rgb, 0, 1) * 255 + 0.5).astype(np.uint8)


def render_cases(ctx, todo, settings_of=None) -> dict[str, np.ndarray]:
    """Render ``todo`` (cases) with one renderer per preset; name -> (H, W, 3) uint8.

    ``settings_of(case)`` may replace a case's settings (the tests use it to show that a
    change of look fails)."""
    from umbra.engine.gl.renderer import standard_renderer
    from umbra.engine.gl.settings import PRESETS

    renderers, out = {}, {}
    try:
        for case in todo:
            s = PRESETS[case.preset].with_(width=SIZE[0], height=SIZE[1])
            if settings_of is not None:
                s = settings_of(case, s)
            r = renderers.get(s)
            if r is None:
                r = renderers[s] = standard_renderer(ctx, s)
            r.reset_history()
            r.get("shadow").invalidate()
            frame = case_frame(case)
            for _ in range(FRAMES):
                r.render(frame)
            img = r.read(case.view)
            if case.view == "volumetric" and r.targets.resolve("volumetric").startswith("effects"):
                img = img[..., 1:4]     # the effects texels: (AO, volumetric rgb)
            out[case.name] = to_8bit(img, case.view)
    finally:
        for r in renderers.values():
            r.release()
    return out


def ssim(a: np.ndarray, b: np.ndarray) -> float:
    """Mean structural similarity of two 8-bit images (Wang et al. 2004), RGB averaged.

    7x7 uniform windows, C1 = (0.01 L)^2, C2 = (0.03 L)^2 with L = 255, sample
    covariances (as scikit-image's ``structural_similarity`` with its defaults).
    """
    from scipy.ndimage import uniform_filter

    x, y = a.astype(np.float64), b.astype(np.float64)
    c1, c2 = (0.01 * 255) ** 2, (0.03 * 255) ** 2
    n = 7 * 7
    scores = []
    for ch in range(x.shape[-1]):
        u, v = x[..., ch], y[..., ch]
        f = lambda z: uniform_filter(z, size=7, mode="reflect")   # noqa: E731
        mu, mv = f(u), f(v)
        cov = n / (n - 1)
        vu, vv, cuv = cov * (f(u * u) - mu * mu), cov * (f(v * v) - mv * mv), cov * (f(u * v) - mu * mv)
        s = ((2 * mu * mv + c1) * (2 * cuv + c2)) / ((mu ** 2 + mv ** 2 + c1) * (vu + vv + c2))
        scores.append(s[3:-3, 3:-3].mean())    # drop the border windows that reach outside
    return float(np.mean(scores))


def load(name: str) -> np.ndarray | None:
    """The stored golden image ``name`` as (H, W, 3) uint8, or None if there is none."""
    from PIL import Image

    path = GOLDEN_DIR / f"{name}.png"
    return np.asarray(Image.open(path).convert("RGB")) if path.is_file() else None


def main(argv=None) -> int:
    from PIL import Image

    from umbra.engine.gl.context import create_headless

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--update", action="store_true", help="write the re-rendered images")
    args = ap.parse_args(argv)
    todo = cases()
    got = render_cases(create_headless(), todo)
    GOLDEN_DIR.mkdir(parents=True, exist_ok=True)
    names = {c.name for c in todo}
    changed = 0
    for case in todo:
        old = load(case.name)
        score = None if old is None or old.shape != got[case.name].shape else ssim(old, got[case.name])
        state = "new" if old is None else ("changed" if score is None or score < THRESHOLD
                                           else ("same" if score == 1.0 else "similar"))
        changed += state in ("new", "changed")
        print(f"{case.name:24s} {state:8s} " + ("" if score is None else f"SSIM {score:.4f}"))
        if args.update:
            Image.fromarray(got[case.name]).save(GOLDEN_DIR / f"{case.name}.png")
    for stale in sorted(p for p in GOLDEN_DIR.glob("*.png") if p.stem not in names):
        print(f"{stale.stem:24s} removed")
        if args.update:
            stale.unlink()
    print(f"threshold {THRESHOLD}; {changed} new or changed" + ("" if args.update else
                                                                 " (rerun with --update to store)"))
    return 0 if args.update or changed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())

"""Golden images (tools/golden.py): every case renders as stored, by SSIM >= THRESHOLD;
a change of look (AO off, a weaker ambient hemisphere) falls below it, so it fails until the images
are regenerated on purpose (``python tools/golden.py --update``, which prints the changes)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.gl

_spec = importlib.util.spec_from_file_location(
    "golden", Path(__file__).resolve().parents[1] / "tools" / "golden.py")
golden = importlib.util.module_from_spec(_spec)
sys.modules["golden"] = golden        # its dataclass looks its module up there
_spec.loader.exec_module(golden)


def test_ssim_is_one_for_equal_images_and_low_for_noise():
    rng = np.random.default_rng(0)
    a = rng.integers(0, 256, (40, 60, 3), dtype=np.uint8)
    assert golden.ssim(a, a) == pytest.approx(1.0)
    b = rng.integers(0, 256, (40, 60, 3), dtype=np.uint8)
    assert golden.ssim(a, b) < 0.1


def test_every_case_has_a_stored_image():
    names = {c.name for c in golden.cases()}
    stored = {p.stem for p in golden.GOLDEN_DIR.glob("*.png")}
    assert names == stored
    assert {"level-warehouse", "preset-baseline", "view-ao", "view-volumetric",
            "lamp-inside", "lamp-behind"} <= names


def test_every_case_renders_as_its_golden_image(gl_ctx):
    todo = golden.cases()
    got = golden.render_cases(gl_ctx, todo)
    scores = {c.name: golden.ssim(golden.load(c.name), got[c.name]) for c in todo}
    low = {k: round(v, 4) for k, v in scores.items() if v < golden.THRESHOLD}
    assert not low, f"look changed (SSIM < {golden.THRESHOLD}): {low}; if wanted: python tools/golden.py --update"


@pytest.mark.parametrize("change", [dict(ao=False), dict(ambient_hemi=0.3)])
def test_a_change_of_look_fails_the_comparison(gl_ctx, change):
    case = next(c for c in golden.cases() if c.name == "level-warehouse")
    got = golden.render_cases(gl_ctx, [case], settings_of=lambda c, s: s.with_(**change))
    assert golden.ssim(golden.load(case.name), got[case.name]) < golden.THRESHOLD

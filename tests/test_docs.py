"""Docs that mirror code stay in step with it."""

import dataclasses
import re
from pathlib import Path

from umbra.game.level import Tuning

ROOT = Path(__file__).resolve().parent.parent


def test_levels_doc_lists_every_tuning_field_with_its_default():
    text = (ROOT / "docs" / "levels.md").read_text()
    section = text.split("## `[tuning]` keys and defaults", 1)[1].split("\n## ", 1)[0]
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 3 and cells[0] != "key" and re.fullmatch(r"`?[a-z_]+`?", cells[0]):
            rows[cells[0].strip("`")] = cells[1]
    for field in dataclasses.fields(Tuning):
        assert field.name in rows, f"docs/levels.md: [tuning] table lacks {field.name}"
        assert float(rows[field.name]) == field.default, \
            f"docs/levels.md: {field.name} default {rows[field.name]} != {field.default}"
    assert set(rows) <= {f.name for f in dataclasses.fields(Tuning)}, "table lists unknown keys"


def test_levels_doc_ranges_match_the_loader_bounds():
    from umbra.game.level.limits import TUNING_BOUNDS

    text = (ROOT / "docs" / "levels.md").read_text()
    section = text.split("## `[tuning]` keys and defaults", 1)[1].split("\n## ", 1)[0]
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and cells[0] in TUNING_BOUNDS:
            lo, hi = TUNING_BOUNDS[cells[0]]
            numbers = [float(x) for x in re.findall(r"\d+(?:\.\d+)?", cells[2])]
            assert numbers[:2] == [lo, hi], f"{cells[0]}: docs say {cells[2]!r}, loader {lo}..{hi}"

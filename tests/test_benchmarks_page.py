"""docs/benchmarks.md is what `umbra bench --reuse` would write: nothing on it is lost at
the next regeneration, because every hand-written finding lives in docs/bench_notes/."""

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
import report  # noqa: E402

sys.path.pop(0)
PAGE = ROOT / "docs" / "benchmarks.md"


def results():
    return json.loads((ROOT / "docs" / "bench" / "results.json").read_text("utf-8"))


def test_benchmarks_page_equals_its_regeneration_from_results_and_notes():
    want = report.docs_markdown(results(), PAGE, ROOT / "docs" / "bench")
    got = PAGE.read_text("utf-8")
    if got != want:
        import difflib

        diff = "\n".join(list(difflib.unified_diff(want.splitlines(), got.splitlines(),
                                                   "regenerated", "docs/benchmarks.md",
                                                   lineterm="", n=0))[:20])
        raise AssertionError(
            "docs/benchmarks.md differs from its regeneration (a hand edit the next "
            "`umbra bench --reuse` would drop): put findings in docs/bench_notes/ "
            "(`python bench/report.py --notes-from docs/benchmarks.md` copies them "
            "back), then regenerate.\n" + diff)


def test_notes_from_docs_round_trips_a_sweeps_findings():
    res = {"sweeps": {"a": {"title": "Sweep A", "tables": []},
                      "b": {"title": "Sweep B", "tables": []}}}
    page = "\n".join(["# Benchmarks", "", "## Sweep A", "", "(1 s.)", "",
                      "### Findings (`docs/bench_notes/a.md`)", "", "Text.", "",
                      "### Sub", "", "More.", "## Learning (a sibling section)", "x", "",
                      "## Sweep B", "", "(2 s.)", ""])
    notes = report.notes_from_docs(page, res)
    assert notes == {"a": "Text.\n\n## Sub\n\nMore.\n# Learning (a sibling section)\nx\n"}

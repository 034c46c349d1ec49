"""`umbra bench`: a tiny sweep, the report's structure, and error falling as the budget grows.

Never timings: only that they are there and positive."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

import exposure  # noqa: E402
import report  # noqa: E402

from umbra.cli import main  # noqa: E402


@pytest.fixture(scope="module")
def tiny_exposure():
    return exposure.run(quick=True, probe=False, levels=("tutorial",), n_positions=8, rounds=1)


def test_exposure_error_falls_as_sample_points_grow(tiny_exposure):
    raw = tiny_exposure["raw"]
    errs = [np.array(raw["errors"][f"meter, {k} point{'s' * (k > 1)}"]) for k in exposure.POINTS]
    assert len(errs[0]) == 8
    # Nested point sets: every position's error can only fall as points are added.
    for a, b in zip(errs, errs[1:]):
        assert (b <= a + 1e-12).all()
    med = [float(np.median(e)) for e in errs]
    assert med[0] > med[-1] and med[0] > 0.01
    assert all(e.min() >= 0 for e in errs)


def test_exposure_result_structure(tiny_exposure):
    res = tiny_exposure
    assert res["title"] and res["tables"][0]["columns"][0] == "variant"
    rows = res["tables"][0]["rows"]
    assert [r[0] for r in rows] == [f"meter, {k} point{'s' * (k > 1)}" for k in exposure.POINTS]
    assert all(r[1] > 0 for r in rows)                     # a time per query, > 0
    c = res["curves"][0]
    assert len(c["points"]) == 4 and c["default"] == c["points"][exposure.POINTS.index(3)]
    json.dumps(res)                                      # plain data


def test_report_files_and_docs_keep_hand_notes(tmp_path, tiny_exposure):
    results = {"machine": report.machine_info(), "quick": True,
               "sweeps": {"exposure": dict(tiny_exposure, seconds=1.0),
                          "broken": {"title": "broken", "tables": [], "curves": [],
                                     "error": "RuntimeError: boom"}}}
    paths = report.write_report(results, tmp_path / "out", notes_dir=None)
    md = paths["report"].read_text()
    assert "## Light meter: sample points per player" in md
    assert "Command: `umbra bench exposure --quick`" in md
    assert "| meter, 1 point |" in md and "![" in md
    assert "**This sweep failed:** `RuntimeError: boom`" in md
    png = paths["plots"]["exposure"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data = json.loads(paths["json"].read_text())
    for key in ("date", "cpu", "cores", "python", "numpy", "gl_renderer", "commit"):
        assert key in data["machine"]
    assert data["sweeps"]["exposure"]["tables"][0]["rows"][0][0] == "meter, 1 point"
    # The generated docs page carries the hand-written findings verbatim.
    notes = tmp_path / "notes"
    notes.mkdir()
    (notes / "exposure.md").write_text("Hand-written: the probe costs a render per light.\n")
    docs = tmp_path / "benchmarks.md"
    report.write_docs(results, docs, tmp_path / "out", notes_dir=notes)
    text = docs.read_text()
    assert "Hand-written: the probe costs a render per light." in text
    assert "### Findings" in text and "generated" in text
    assert "](out/exposure.png)" in text
    assert "Measured " in text and data["machine"]["cpu"] in text


@pytest.mark.gl
def test_cli_bench_volumetric_quick(gl_ctx, tmp_path, capsys):
    out = tmp_path / "bench"
    rc = main(["bench", "volumetric", "stability", "--quick", "--out", str(out)])
    assert rc == 0, capsys.readouterr()
    data = json.loads((out / "results.json").read_text())
    vol = data["sweeps"]["volumetric"]
    # Error falls as the step budget grows, for every estimator.
    for method, rows in vol["raw"].items():
        rel = [r["rel"] for r in rows]
        assert rel[-1] < rel[0], (method, rel)
    stab = data["sweeps"]["stability"]
    assert stab["nonfinite_total"] == 0
    worst = next(r for r in stab["parity"] if r["case"] == "all")
    assert 0 <= worst["worst_segment"] < 1e-4 and worst["rays"] > 500
    assert (out / "volumetric.png").is_file() and (out / "report.md").is_file()
    assert "## Numerical stability" in (out / "report.md").read_text()


def test_cli_bench_bad_arguments(tmp_path, capsys):
    assert main(["bench", "volumetrc", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "unknown sweep 'volumetrc'" in err and "did you mean 'volumetric'?" in err
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["bench", "exposure", "--out", str(f)]) == 2
    assert "--out must be a folder" in capsys.readouterr().err


def test_cli_bench_reuse_rewrites_from_results_json(tmp_path, tiny_exposure, capsys):
    out = tmp_path / "b"
    results = {"machine": report.machine_info(), "quick": True,
               "sweeps": {"exposure": dict(tiny_exposure, seconds=1.0)}}
    report.write_report(results, out, notes_dir=None)
    (out / "report.md").unlink()
    docs = tmp_path / "bench.md"
    assert main(["bench", "--reuse", "--out", str(out), "--docs", str(docs)]) == 0
    assert "## Light meter" in (out / "report.md").read_text()
    assert "## Light meter" in docs.read_text()
    assert main(["bench", "--reuse", "--out", str(tmp_path / "none")]) == 2
    assert "--reuse: cannot read" in capsys.readouterr().err


def test_cli_bench_merge_keeps_the_other_sweeps(tmp_path, tiny_exposure, monkeypatch):
    out = tmp_path / "b"
    old = {"machine": report.machine_info(), "quick": True,
           "sweeps": {"exposure": dict(tiny_exposure, seconds=1.0),
                      "cone": {"title": "Cone", "tables": [], "curves": [], "seconds": 2.0}}}
    report.write_report(old, out, notes_dir=None)
    new_cone = {"title": "Cone again", "tables": [], "curves": [], "seconds": 3.0}
    monkeypatch.setattr(report, "run_sweeps", lambda names, quick, progress=None: {
        "machine": old["machine"], "quick": quick, "sweeps": {"cone": new_cone}})
    assert main(["bench", "cone", "--quick", "--merge", "--out", str(out)]) == 0
    data = json.loads((out / "results.json").read_text())
    assert list(data["sweeps"]) == ["exposure", "cone"]
    assert data["sweeps"]["cone"]["title"] == "Cone again"
    assert data["sweeps"]["exposure"]["tables"][0]["rows"][0][0] == "meter, 1 point"
    # A full run does not merge into quick results.
    assert main(["bench", "cone", "--merge", "--out", str(out)]) == 2


def test_printed_tables_of_a_wrapped_script_become_tables():
    text = ("# GL, 960x540\n\n### warehouse\n\n| a | b |\n|---|---:|\n| 1 | 2 |\n| 3 | 4 |\n\n"
            "| c |\n|---|\n| 5 |\nplot: x.png\n")
    tables, other = report.parse_printed(text)
    assert [t["name"] for t in tables] == ["warehouse", "warehouse (2)"]
    assert tables[0]["columns"] == ["a", "b"] and tables[0]["rows"] == [["1", "2"], ["3", "4"]]
    assert tables[1]["rows"] == [["5"]]
    assert other == ["# GL, 960x540", "### warehouse", "plot: x.png"]


def test_frame_curves_from_printed_tables():
    times = {"name": "w", "columns": ["preset", "total ms"], "rows": [["low", "130"], ["high", "190"],
                                                                     ["medium", "133"]]}
    errs = {"name": "w (2)", "columns": ["preset", "moving MAE"],
            "rows": [["low", "0.33"], ["high", "0.26"], ["medium", "0.32"]]}
    (c,) = report.frame_curves([times, errs])
    assert c["points"] == [(130.0, 0.33), (133.0, 0.32), (190.0, 0.26)]
    assert c["labels"] == ["low", "medium", "high"] and c["default"] == (133.0, 0.32)

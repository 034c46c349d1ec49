"""tools/mutation.py's bookkeeping: the equivalents registry, the score, the report.

No mutant is run here (the runner is replaced by a stub that records what it was given),
so these take milliseconds; the mutation runs themselves are not part of the suite.
"""

from __future__ import annotations

import importlib.util
import json
import sys
from dataclasses import asdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("umbra_mutation_tool", ROOT / "tools" / "mutation.py")
M = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = M      # dataclasses look their module up there
_spec.loader.exec_module(M)


def _toml(folder: Path, name: str, entries: list[dict]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    body = []
    for e in entries:
        body.append("[[mutant]]")
        body += [f"{k} = {json.dumps(v)}" for k, v in e.items()]
        body.append("")
    p = folder / name
    p.write_text("\n".join(body))
    return p


ENTRY = {"file": "engine/x.py", "line": "  y = a + b  ", "text": "a + b", "new": "a - b",
         "why": "b is always 0"}


def test_equivalents_are_keyed_by_file_stripped_line_text_and_new(tmp_path):
    _toml(tmp_path, "a.toml", [ENTRY])
    _toml(tmp_path, "b.toml", [dict(ENTRY, text="1", new="2", why="unused constant")])
    got = M.equivalents(tmp_path)
    assert got == {("engine/x.py", "y = a + b", "a + b", "a - b", "", 0): "b is always 0",
                   ("engine/x.py", "y = a + b", "1", "2", "", 0): "unused constant"}
    assert M.equivalents(tmp_path / "missing") == {}


@pytest.mark.parametrize("drop", ["why", "line"])
def test_an_entry_missing_a_key_is_a_one_line_error_naming_file_and_index(tmp_path, drop):
    bad = {k: v for k, v in ENTRY.items() if k != drop}
    p = _toml(tmp_path, "w.toml", [ENTRY, bad])
    with pytest.raises(SystemExit) as exc:
        M.equivalents(tmp_path)
    assert str(exc.value) == f"{p}: mutant[1]: missing {drop}"


def test_the_project_registries_load():
    # Every shipped entry has its five keys (the loader raises otherwise) and a reason.
    known = M.equivalents()
    assert known and all(why.strip() for why in known.values())


def _m(status, line=1, text="a", new="b", detail=""):
    return M.Mutant("engine/x.py", line, 0, text, new, "arith", status=status, detail=detail,
                    source=f"line {line}")


def test_score_counts_errors_as_kills_and_leaves_out_equivalent_and_pending():
    ms = [_m("killed"), _m("error"), _m("survived"), _m("equivalent"), _m("pending"), _m("killed")]
    assert M.score(ms) == (3, 4)
    assert M.score([_m("equivalent")]) == (0, 0)


def test_a_registered_mutant_is_marked_equivalent_and_not_run(tmp_path, monkeypatch, capsys):
    load = M.equivalents
    mod = "engine/broadphase.py"
    args = [mod, "--max-per-module", "3", "--seed", "5"]
    monkeypatch.setattr(M, "equivalents", lambda: {})
    assert M.main(args + ["--list"]) == 0
    labels = capsys.readouterr().out.splitlines()
    assert len(labels) == 3
    sample = {m.label: m for m in M.python_mutants(mod)}
    first = sample[labels[0]]
    reg = tmp_path / "eq"
    _toml(reg, "t.toml", [{"file": first.file, "line": "   " + first.source, "text": first.text,
                           "new": first.new, "why": "because"}])
    monkeypatch.setattr(M, "equivalents", lambda: load(reg))
    assert M.main(args + ["--list"]) == 0
    listed = capsys.readouterr().out.splitlines()
    assert listed == ["[equivalent] " + labels[0], *labels[1:]]

    ran = []

    def fake_run(m, tests, scratch, timeout):
        ran.append(m.label)
        m.status = "killed" if len(ran) == 1 else "survived"
        return m

    monkeypatch.setattr(M, "run_mutant", fake_run)
    monkeypatch.setattr(M, "baseline_passes", lambda *a: True)
    monkeypatch.setattr(M, "_copy_tree", lambda dst: None)
    results, report = tmp_path / "results.json", tmp_path / "t.md"
    report.write_text("# Testing\n\nintro\n\n## Mutation score\n\nold table\n\n## Later\n\nkept\n")
    assert M.main(args + ["--results", str(results), "--report", str(report)]) == 0
    assert ran == labels[1:]
    store = json.loads(results.read_text())
    assert [m["status"] for m in store[mod]["mutants"]] == ["equivalent", "killed", "survived"]
    assert store[mod]["mutants"][0]["detail"] == "because"
    assert store[mod]["command"] == "python tools/mutation.py " + " ".join(
        args + ["--results", str(results), "--report", str(report)])
    text = report.read_text()
    assert text.startswith("# Testing\n\nintro\n\n## Mutation score\n")
    assert "old table" not in text and text.endswith("\n## Later\n\nkept\n")
    row = [ln for ln in text.splitlines() if ln.startswith(f"| `{mod}` |")]
    assert row and row[0].startswith(f"| `{mod}` | 3 | 1 | 1 | 50 % | 1 | ")


def test_write_report_renders_every_module_by_value(tmp_path):
    store = {
        "shaders": {"command": "python tools/mutation.py shaders", "commit": "abc1234",
                    "mutants": [asdict(_m("killed"))]},
        "engine/cone.py": {"command": "cmd c", "commit": "def5678+changes", "mutants": [
            asdict(_m("killed", 3)), asdict(_m("survived", 7, "x < y", "x <= y")),
            asdict(_m("equivalent", 9, "-1", "-2", detail="numpy infers it")),
            asdict(_m("error", 11))]},
        "engine/cone.py [semantic]": {"command": "cmd s", "commit": "def5678", "mutants": [
            asdict(_m("killed", 4)), asdict(_m("killed", 5)), asdict(_m("survived", 6, "lo", "hi"))]},
        "game/level/geometry.py [semantic]": {"command": "cmd g", "commit": "f00", "mutants": [
            asdict(_m("killed", 2))]},
    }
    out = tmp_path / "testing.md"
    M.write_report(store, out)
    assert out.read_text() == "\n".join([
        "# Testing", "",
        "## Mutation score", "",
        "Each module's latest run (`python tools/mutation.py MODULE ...`, operator mutants; with "
        "`--semantic`, semantic ones; the results are in `docs/mutation_results.json`). "
        "Score = killed / (run - equivalent).", "",
        "| module | sampled | equivalent | killed | score | survivors "
        "| semantic sampled | equivalent | killed | semantic score | survivors |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
        "| `engine/cone.py` | 4 | 1 | 2 | 67 % | 1 | 3 | 0 | 2 | 67 % | 1 |",
        "| `game/level/geometry.py` | - | - | - | - | - | 1 | 0 | 1 | 100 % | 0 |",
        "| `shaders` | 1 | 0 | 1 | 100 % | 0 | - | - | - | - | - |",
        "",
        "Runs:", "",
        "- `engine/cone.py`: `cmd c` at def5678+changes",
        "- `engine/cone.py [semantic]`: `cmd s` at def5678",
        "- `game/level/geometry.py [semantic]`: `cmd g` at f00",
        "- `shaders`: `python tools/mutation.py shaders` at abc1234",
        "",
        "Surviving mutants:", "",
        "- `engine/x.py:7` arith: `x < y` -> `x <= y`",
        "- `engine/x.py:6` arith: `lo` -> `hi`", "",
        "Equivalent mutants met in these runs (reasons from `tools/mutants_equivalent/*.toml`):", "",
        "- `engine/x.py:9` `-1` -> `-2`: numpy infers it", ""])
    # Rendering again over its own output replaces the section rather than adding one.
    M.write_report({"shaders": store["shaders"]}, out)
    text = out.read_text()
    assert text.count("## Mutation score") == 1 and "engine/cone.py" not in text
    assert "No surviving mutants." in text


def test_an_entry_naming_twin_mutants_needs_function_or_occurrence(tmp_path, capsys):
    # engine/cone.py has the line `zero, one = dt(0.0), dt(1.0)` in three defs, and
    # game/world/detection.py's light-term line has two `0.0` tokens: an entry without
    # function/occurrence marks none of them; with them, exactly the one it names.
    cone = M.python_mutants("engine/cone.py")
    twins = [m for m in cone if m.source == "zero, one = dt(0.0), dt(1.0)" and m.text == "1.0"]
    assert len({m.function for m in twins}) == len(twins) >= 3
    entry = {"file": "engine/cone.py", "line": "zero, one = dt(0.0), dt(1.0)", "text": "1.0",
             "new": "2.0", "why": "w"}
    _toml(tmp_path / "a", "t.toml", [entry])
    M.mark_equivalents(twins, M.equivalents(tmp_path / "a"))
    assert [m.status for m in twins] == ["pending"] * len(twins)
    assert "names %d mutants; add function" % len(twins) in capsys.readouterr().err
    _toml(tmp_path / "b", "t.toml", [dict(entry, function="_exposure_local")])
    M.mark_equivalents(twins, M.equivalents(tmp_path / "b"))
    assert [m.function for m in twins if m.status == "equivalent"] == ["_exposure_local"]

    det = M.python_mutants("game/world/detection.py")
    pair = sorted((m for m in det if m.source.startswith("light_term = np.where(seen.any(axis=1)")
                   and m.text == "0.0"), key=lambda m: m.offset)
    assert len(pair) == 2            # the clip's lower bound, then the final 0.0
    _toml(tmp_path / "c", "t.toml", [{"file": pair[0].file, "line": pair[0].source, "text": "0.0",
                                      "new": "1.0", "why": "w", "occurrence": 2}])
    M.mark_equivalents(pair, M.equivalents(tmp_path / "c"))
    assert [m.status for m in pair] == ["pending", "equivalent"]


def test_occurrence_must_be_a_positive_integer(tmp_path):
    p = _toml(tmp_path, "w.toml", [dict(ENTRY, occurrence="2")])
    with pytest.raises(SystemExit) as exc:
        M.equivalents(tmp_path)
    assert str(exc.value) == f"{p}: mutant[0]: occurrence must be an integer >= 1"


def test_write_report_keeps_the_prose_subsection_and_the_next_section(tmp_path):
    out = tmp_path / "testing.md"
    out.write_text("# Testing\n\n## Mutation score\n\nold table\n\n### Reading the survivors\n\n"
                   "prose\n\n## After\n\nmore\n")
    M.write_report({"shaders": {"command": "c", "commit": "k", "mutants": [asdict(_m("killed"))]}},
                   out)
    text = out.read_text()
    assert "old table" not in text and "| `shaders` | 1 | 0 | 1 | 100 % | 0 | - | - | - | - | - |" in text
    assert "- `shaders`: `c` at k" in text
    assert text.endswith("No surviving mutants.\n\n### Reading the survivors\n\nprose\n\n## After\n\nmore\n")


def test_a_failing_baseline_stops_the_run_before_any_mutant(tmp_path, monkeypatch, capsys):
    # Tests that fail on the unmodified tree would count every mutant as killed.
    ran = []
    monkeypatch.setattr(M, "run_mutant", lambda m, *a: ran.append(m) or m)
    monkeypatch.setattr(M, "baseline_passes", lambda *a: False)
    monkeypatch.setattr(M, "_copy_tree", lambda dst: None)
    results = tmp_path / "results.json"
    assert M.main(["engine/broadphase.py", "--max-per-module", "2", "--results", str(results)]) == 2
    assert ran == [] and not results.exists()
    assert "engine/broadphase.py: its tests fail without any mutant" in capsys.readouterr().err


# --- semantic mutants ---------------------------------------------------------------

SRC = '''"""Doc."""
from .limits import MAX_A, MAX_B, clamp
import numpy as np
LIMIT = 3
OTHER = 4


def width(box_min, box_max, lo: float, hi: float, scale: float):
    """Docstring lines are never mutated: box_min - box_max."""
    a, b = lo, hi
    ok = a < b and box_min < LIMIT
    m = (box_min > 0) & np.isfinite(box_max)
    return clamp(box_max - box_min, scale, hi), np.minimum(a, b), max(a, b), ok, m


def height(x0, x1, y):
    return width(x0, x1, y, y, y) + MAX_A
'''


def _sem(src=SRC):
    import ast as _ast
    skip = M._docstring_lines(_ast.parse(src))
    return [(c.kind, c.text, c.new) for c in M.semantic_candidates(src, skip)]


def test_semantic_mutants_of_each_kind_by_value():
    got = _sem()
    for want in [
        ("swap-names", "a < b", "b < a"), ("swap-names", "box_min < LIMIT", "LIMIT < box_min"),
        ("swap-names", "box_max - box_min", "box_min - box_max"),
        ("wrong-name", "box_min", "box_max"), ("wrong-name", "x0", "x1"), ("wrong-name", "a", "b"),
        ("wrong-name", "lo", "hi"), ("wrong-name", "hi", "lo"),
        ("drop-operand", "a < b and box_min < LIMIT", "(a < b)"),
        ("drop-operand", "a < b and box_min < LIMIT", "(box_min < LIMIT)"),
        ("drop-operand", "(box_min > 0) & np.isfinite(box_max)", "np.isfinite(box_max)"),
        ("swap-args", "box_max - box_min, scale", "scale, box_max - box_min"),
        ("swap-args", "scale, hi", "hi, scale"),
        ("module-name", "LIMIT", "OTHER"), ("module-name", "MAX_A", "MAX_B"),
        ("module-name", "np.minimum", "np.maximum"), ("module-name", "max", "min"),
    ]:
        assert want in got, want
    # Commutative operators and symmetric calls are not swapped; the docstring and
    # names of another type (an annotated float for an unannotated name) are left alone.
    assert ("swap-args", "a, b", "b, a") not in got
    assert not [g for g in got if g[1] == "box_min - box_max"]
    assert ("wrong-name", "scale", "box_min") not in got
    assert not [g for g in got if g[0] == "module-name" and g[1] == "clamp"]   # its only import of a kind
    assert ("module-name", "width", "height") not in got      # 5 positional parameters, not 3


def test_semantic_mutants_keep_the_file_parsing_and_point_at_their_text():
    import ast as _ast
    for c in M.semantic_candidates(SRC):
        assert SRC[c.offset:c.offset + len(c.text)] == c.text
        _ast.parse(SRC[:c.offset] + c.new + SRC[c.offset + len(c.text):])
    assert M.twins("box_min") == ["box_max"] and set(M.twins("x0")) == {"z0", "y0", "x1"}
    assert set(M.twins("lo1")) == {"hi1", "lo2", "lo0"}


def test_semantic_run_is_stored_beside_the_operator_run_and_registry_marks_it(tmp_path, monkeypatch, capsys):
    mod = "game/level/geometry.py"
    args = [mod, "--semantic", "--max-per-module", "2", "--seed", "0"]
    monkeypatch.setattr(M, "equivalents", lambda: {})
    assert M.main(args + ["--list"]) == 0
    labels = capsys.readouterr().out.splitlines()
    assert len(labels) == 2 and all(any(f": {k}: " in lb for k in M.SEMANTIC_KINDS) for lb in labels)
    first = {m.label: m for m in M.python_mutants(mod, semantic=True)}[labels[0]]
    reg = tmp_path / "eq"
    _toml(reg, "t.toml", [{"file": mod, "line": first.source, "text": first.text, "new": first.new,
                           "why": "same", "function": first.function}])
    monkeypatch.setattr(M, "equivalents", lambda: M._load_equivalents(reg))
    monkeypatch.setattr(M, "run_mutant", lambda m, *a: setattr(m, "status", "killed") or m)
    monkeypatch.setattr(M, "baseline_passes", lambda *a: True)
    monkeypatch.setattr(M, "_copy_tree", lambda dst: None)
    results = tmp_path / "r.json"
    results.write_text(json.dumps({mod: {"command": "op", "commit": "c", "mutants": []}}))
    assert M.main(args + ["--results", str(results)]) == 0
    store = json.loads(results.read_text())
    assert store[mod]["command"] == "op"      # the operator run is kept
    sem = store[mod + " [semantic]"]["mutants"]
    assert [m["status"] for m in sem] == ["equivalent", "killed"] and sem[0]["detail"] == "same"


def test_survivors_rerun_only_the_stored_survivors_and_keep_the_rest(tmp_path, monkeypatch):
    mod = "engine/broadphase.py"
    ms = [_m("killed", 1), _m("survived", 2, "a", "b"), _m("survived", 3, "c", "d"), _m("equivalent", 4)]
    for m in ms:
        m.file = mod
    results = tmp_path / "r.json"
    results.write_text(json.dumps({mod + " [semantic]": {"command": "python tools/mutation.py X",
                                                         "commit": "c0", "mutants": [asdict(m) for m in ms]}}))
    reg = tmp_path / "eq"
    _toml(reg, "t.toml", [{"file": mod, "line": "line 3", "text": "c", "new": "d", "why": "now known"}])
    monkeypatch.setattr(M, "equivalents", lambda: M._load_equivalents(reg))
    # mark_equivalents looks twins up in the module's own mutants: none of these.
    monkeypatch.setattr(M, "python_mutants", lambda f, semantic=False: [m for m in ms if m.line == 3])
    ran = []
    monkeypatch.setattr(M, "run_mutant", lambda m, *a: ran.append(m.line) or setattr(m, "status", "killed") or m)
    monkeypatch.setattr(M, "baseline_passes", lambda *a: True)
    monkeypatch.setattr(M, "_copy_tree", lambda dst: None)
    assert M.main([mod, "--semantic", "--survivors", "--results", str(results)]) == 0
    entry = json.loads(results.read_text())[mod + " [semantic]"]
    assert ran == [2]
    assert [m["status"] for m in entry["mutants"]] == ["killed", "killed", "equivalent", "equivalent"]
    assert entry["command"].startswith("python tools/mutation.py X then python tools/mutation.py ")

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


# --- every path and module a doc names exists -----------------------------------------

DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
TOP = sorted(p.name for p in ROOT.iterdir()
             if p.is_dir() and p.name not in (".git", ".hypothesis", ".pytest_cache")
             and not p.name.endswith(".egg-info") and p.name not in ("build", "dist", "out"))
_LINK = re.compile(r"\]\(([^)\s#]+)(?:#[^)]*)?\)")
_PATH = re.compile(r"(?<![\w./-])((?:%s)/[\w./*<>-]*)" % "|".join(map(re.escape, TOP)))
_MODULE = re.compile(r"(?<![\w./-])(umbra(?:\.[A-Za-z_]\w*)+)")


def _placeholder(path: str) -> bool:
    """A stand-in, not a file: `<sweep>`, an ALL-CAPS word (MODULE, LEVEL, DIR) or a
    one-letter stem (the `levels/x.toml` of the example error messages)."""
    return "<" in path or any(
        Path(part).stem.isupper() or (len(Path(part).stem) == 1 and Path(part).stem.islower())
        for part in Path(path).parts)


def named_paths(doc: Path) -> list[tuple[int, str, Path]]:
    """(line, as written, where it must exist) of every repository path ``doc`` names.

    A path is (1) a Markdown link or image target that is not a URL, resolved from the
    doc's own folder, or (2) anywhere else in the text (prose, code spans, fenced
    commands), a run of ``[A-Za-z0-9_./*<>-]`` that starts with one of the repository's
    top-level folders and a slash (``game/level/tuning.py``, ``levels/stress.toml``,
    ``bench/``, ``.ci/run``) and is not preceded by a word character, ``.``, ``/`` or
    ``-`` (so URLs and ``umbra/game/...`` inside longer paths are not re-read). Trailing
    full stops are sentence ends. A ``*`` is a glob that must match something;
    placeholders (:func:`_placeholder`) are skipped.
    """
    out = []
    for n, line in enumerate(doc.read_text().splitlines(), 1):
        for m in _LINK.finditer(line):
            target = m.group(1)
            if "://" not in target and not target.startswith("mailto:"):
                out.append((n, target, doc.parent / target))
        rest = _LINK.sub("]()", line)
        for m in _PATH.finditer(rest):
            p = m.group(1).rstrip(".")
            if not _placeholder(p):
                out.append((n, p, ROOT / p))
    return out


def test_the_path_finder_reads_links_code_and_prose_and_skips_placeholders(tmp_path):
    doc = tmp_path / "d.md"
    doc.write_text("See `game/level/tuning.py`, then bench/planner.py.\n"
                   "![fig](img/a.png) [site](https://x.org/game/a.py) `levels/x.toml`\n"
                   "`python tools/mutation.py game/level/MODULE.py` and docs/bench_notes/<s>.md\n"
                   "umbra/game/world is not read twice\n")
    found = [(n, p) for n, p, _ in named_paths(doc)]
    assert found == [(1, "game/level/tuning.py"), (1, "bench/planner.py"), (2, "img/a.png"),
                     (3, "tools/mutation.py"), (4, "umbra/game/world")]
    assert named_paths(doc)[2][2] == tmp_path / "img" / "a.png"


def test_every_repository_path_the_docs_name_exists():
    missing = [f"{doc.relative_to(ROOT)}:{n}: {p}" for doc in DOCS
               for n, p, where in named_paths(doc)
               if not (list(where.parent.glob(where.name)) if "*" in p else where.exists())]
    assert not missing, "docs name files that do not exist:\n" + "\n".join(missing)


def test_every_umbra_module_and_name_the_docs_cite_imports():
    # `umbra.game.level.tuning.Tuning`: the longest importable prefix is the module, the
    # rest are attributes of it (a class, a function, a method).
    import importlib

    bad = []
    for doc in DOCS:
        for n, line in enumerate(doc.read_text().splitlines(), 1):
            for m in _MODULE.finditer(line):
                parts = m.group(1).split(".")
                for i in range(len(parts), 0, -1):
                    try:
                        obj = importlib.import_module(".".join(parts[:i]))
                        break
                    except ImportError:
                        continue
                for attr in parts[i:]:
                    if not hasattr(obj, attr):
                        bad.append(f"{doc.relative_to(ROOT)}:{n}: {m.group(1)} (no {attr})")
                        break
                    obj = getattr(obj, attr)
    assert not bad, "docs cite names that do not exist:\n" + "\n".join(bad)

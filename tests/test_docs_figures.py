"""Published figures name the command that prints them.

* Every markdown table in docs/benchmarks.md has a command in the text between the
  heading or table before it and its first row: a backticked ``python bench/....py ...``,
  ``python -m pytest ...`` or ``umbra ...`` (the generated file writes it as a line
  ``Command: `...```). A table whose numbers no command prints fails here.
* Every ``python bench/X.py --opt`` cited in any docs/*.md names a script that exists
  and options that script defines, and every ``umbra CMD`` a command the CLI has, so a
  cited command cannot rot into one that no longer runs.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
DOCS = sorted((ROOT / "docs").glob("*.md"))
BENCHMARKS = ROOT / "docs" / "benchmarks.md"
COMMAND = re.compile(r"`((?:python3? (?:bench/\S+\.py|-m pytest)|umbra )[^`]*)`")


def tables(text: str):
    """(first line index, lines before it back to the previous heading or table)."""
    lines = text.splitlines()
    out = []
    start = 0                              # where the text before the next table begins
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("#"):
            start = i
        is_table = (line.lstrip().startswith("|") and i + 1 < len(lines)
                    and re.match(r"^\s*\|[\s:|-]*-[\s:|-]*\|?\s*$", lines[i + 1]))
        if is_table:
            out.append((i + 1, "\n".join(lines[start:i])))
            while i < len(lines) and lines[i].lstrip().startswith("|"):
                i += 1
            start = i
            continue
        i += 1
    return out


def test_table_finder_sees_tables_and_their_text():
    doc = ("# T\n\nCommand: `python bench/ao.py`\n\n| a | b |\n|---|---:|\n| 1 | 2 |\n\n"
           "text\n\n| c |\n|---|\n| 3 |\n\n## S\n`umbra bench`\n| d |\n|:-:|\n")
    found = tables(doc)
    assert [n for n, _ in found] == [5, 11, 17]
    assert COMMAND.search(found[0][1]) and not COMMAND.search(found[1][1])
    assert COMMAND.search(found[2][1]).group(1) == "umbra bench"


def test_every_benchmarks_table_names_its_command():
    found = tables(BENCHMARKS.read_text())
    assert len(found) >= 3
    missing = [f"docs/benchmarks.md:{n}" for n, before in found if not COMMAND.search(before)]
    assert not missing, ("tables without a command (a backticked `python bench/...`, "
                         f"`python -m pytest ...` or `umbra ...` before them): {missing}")


def _cited():
    for doc in DOCS:
        for m in COMMAND.finditer(doc.read_text()):
            yield doc.name, m.group(1)


def _umbra_commands() -> set[str]:
    from umbra.cli import build_parser

    parser = build_parser()
    subs = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return set(subs.choices)


@pytest.mark.parametrize("doc, cmd", sorted(set(_cited())))
def test_cited_commands_exist(doc, cmd):
    words = shlex.split(cmd.replace("\\|", "|"))
    if words[0].startswith("python") and words[1] != "-m":
        script = ROOT / words[1]
        assert script.is_file(), f"{doc}: `{cmd}`: no such script {words[1]}"
        src = script.read_text()
        for opt in (w.split("=")[0] for w in words[2:] if w.startswith("--")):
            assert f'"{opt}"' in src, f"{doc}: `{cmd}`: {words[1]} has no option {opt}"
    elif words[0].startswith("python"):          # python -m pytest FILES...
        for w in words[3:]:
            if w.startswith("tests/"):
                assert (ROOT / w.split("::")[0]).is_file(), f"{doc}: `{cmd}`: no {w}"
    else:
        placeholder = words[1].startswith("-") or words[1].rstrip(":").isupper()
        assert placeholder or words[1] in _umbra_commands(), \
            f"{doc}: `{cmd}`: umbra has no command {words[1]!r}"


# -- docs/gameplay.md's catch times follow from the meter's own code ------------------
CATCH = re.compile(r"next to a guard is caught in about ([\d.]+) s, at ([\d.]+) m in about "
                   r"([\d.]+) s, and\s+sneaking at the threshold \+ ([\d.]+) at ([\d.]+) m in "
                   r"about ([\d.]+) s")


def _catch_time(rate: float, tuning) -> float:
    """Seconds of 60 Hz steps of update_meters until the alarm, suspicious from the step
    after the meter reaches ``suspicious_at`` (the guards' state machine's order)."""
    import numpy as np

    from umbra.game.world import DT
    from umbra.game.world.detection import update_meters

    m, t = 0.0, 0.0
    while m < tuning.alert_at:
        m = update_meters(np.array([m]), np.array([True]), np.array([rate]), DT, tuning,
                          suspicious=np.array([m >= tuning.suspicious_at]))[0]
        t += DT
    return t


def test_gameplay_catch_times_follow_from_the_meter():
    from umbra.game.level.tuning import Tuning

    text = (ROOT / "docs" / "gameplay.md").read_text()
    m = CATCH.search(text)
    assert m, "docs/gameplay.md: the catch-time sentence changed; update this test with it"
    near, far_d, far, above, sneak_d, sneak = map(float, m.groups())
    T = Tuning()

    def rate(light, vis, d):
        return T.fill_rate * vis * min(light, 1.0) / (1 + (d / T.falloff_distance) ** 2)

    for doc_s, r in ((near, rate(1.0, T.walk_visibility, 0.0)),
                     (far, rate(1.0, T.walk_visibility, far_d)),
                     (sneak, rate(above, T.sneak_visibility, sneak_d))):
        assert _catch_time(r, T) == pytest.approx(doc_s, rel=0.1), (doc_s, _catch_time(r, T))
    # The constants the sentence quotes in brackets are the Tuning defaults.
    for name in ("fill_rate", "suspicious_gain", "decay_rate", "suspicious_at", "alert_at",
                 "falloff_distance"):
        quoted = re.search(rf"`{name}`\s+\(([\d.]+)", text)
        assert quoted and float(quoted.group(1)) == getattr(T, name), name

"""Mutation testing of Umbra's core modules and shaders: does the suite notice a bug?

    python tools/mutation.py [MODULE ...] [--max-per-module 40] [--seed 0] [--semantic]
                             [--report docs/testing.md] [--list]

Each mutant is one small, realistic change to one line of a core module (an operator
swapped, a comparison loosened, a constant nudged, a branch negated) or one of a
hand-written set of shader mutants (the AO estimator, blur weights, the equi-angular
pdf, the cone). With ``--semantic`` the mutants are the edits that go wrong in meaning
rather than in an operator (``tools/semantic_mutants.py``): two names an operator
combines swapped, a local confused with another of its type, one operand of a condition
dropped, two arguments of a call swapped, a module-level name replaced by another of the
same module; their results are stored as ``MODULE [semantic]`` and reported beside the
operator score. For each mutant the script copies the repository to a scratch folder,
applies the change there (never to the working tree), and runs the tests that cover
that module, stopping at the first failure. A mutant is *killed* when a test fails or
the run times out, *survives* when every test passes.

Why not mutmut or cosmic-ray: both rewrite every function of the module under test
(mutmut's trampolines) or need a session database and a per-project runner config, and
neither mutates GLSL. Ours has to run tests that start subprocesses (the CLI, Xvfb),
compile shaders from files and compare float32 GLSL with numpy, which only work on an
unmodified copy of the tree plus one edited line. The mutation operators are the
classic ones (Offutt's sufficient set: arithmetic, relational, logical, constant).

Equivalent mutants (ones that cannot change behaviour, e.g. ``reshape(-1, 3)`` ->
``reshape(-2, 3)``) are listed with the reason in ``tools/mutants_equivalent/*.toml``
(one ``[[mutant]]`` table each: ``file``, ``line`` (the source line, stripped, so the
entry survives edits elsewhere in the file), ``text``, ``new``, ``why``; and where those name
several mutants of the file, ``function`` (the enclosing ``def``) and/or ``occurrence``
(1-based, in source order), see :func:`mark_equivalents`); they are not run, and the score
is killed / (run - equivalent).

Results are kept per module in ``docs/mutation_results.json`` (with the commit and the
command of the run that produced them), so modules can be run one at a time; ``--report``
renders every module's latest result into the Markdown file.

Not in CI (minutes per module).
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
from semantic_mutants import SEMANTIC_KINDS, semantic_candidates, twins  # noqa: E402,F401  (beside this file)

EQUIVALENT_DIR = ROOT / "tools" / "mutants_equivalent"
RESULTS = ROOT / "docs" / "mutation_results.json"

# Core module -> the tests that cover it (run in this order; the first failure kills).
MODULES: dict[str, list[str]] = {
    "engine/cone.py": ["tests/test_cone_segment.py", "tests/test_numeric_extremes.py", "tests/test_cone_reference.py", "tests/test_cone_exposure.py"],
    "engine/occlusion.py": ["tests/test_occlusion.py", "tests/test_occlusion_ends.py", "tests/test_cone_occlusion.py", "tests/test_bodies.py"],
    "engine/broadphase.py": ["tests/test_occlusion.py", "tests/test_occlusion_ends.py", "tests/test_batched_world.py"],
    "game/world/detection.py": ["tests/test_game_detection.py",
                                "tests/test_bodies.py", "tests/test_game_logic.py"],
    "game/world/reference.py": ["tests/test_step_backends.py", "tests/test_world_off_origin.py", "tests/test_game_detection.py", "tests/test_batched_world.py",
                                "tests/test_game_logic.py", "tests/test_game_determinism.py",
                                "tests/test_lamp_steps.py", "tests/test_lamp_rules.py"],
    "game/world/batch.py": ["tests/test_step_backends.py", "tests/test_game_detection.py", "tests/test_batched_world.py",
                            "tests/test_game_logic.py", "tests/test_game_determinism.py"],
    # events.py holds the relight events and step.py wires the lamp kernels into the step:
    # both lists end with the lamp steps' kernel-against-reference tests.
    "game/world/compiled/events.py": ["tests/test_step_backends.py", "tests/test_batched_world.py",
                                      "tests/test_game_detection.py", "tests/test_game_logic.py",
                                      "tests/test_game_determinism.py", "tests/test_lamp_steps.py"],
    "game/world/compiled/step.py": ["tests/test_step_backends.py", "tests/test_batched_world.py",
                                    "tests/test_game_detection.py", "tests/test_game_logic.py",
                                    "tests/test_lamp_steps.py"],
    "game/world/compiled/tables.py": ["tests/test_step_backends.py", "tests/test_batched_world.py",
                                      "tests/test_game_detection.py", "tests/test_game_logic.py"],
    "game/world/compiled/common.py": ["tests/test_step_backends.py", "tests/test_batched_world.py",
                                      "tests/test_game_detection.py", "tests/test_game_logic.py"],
    "game/world/compiled/move.py": ["tests/test_step_backends.py", "tests/test_batched_world.py",
                                    "tests/test_game_detection.py", "tests/test_game_logic.py"],
    "game/world/compiled/sight.py": ["tests/test_step_backends.py", "tests/test_batched_world.py",
                                     "tests/test_game_detection.py", "tests/test_game_logic.py"],
    "game/world/lamps.py": ["tests/test_lamp_rules.py", "tests/test_lamp_kernels.py", "tests/test_lamp_steps.py",
                            "tests/test_step_backends.py", "tests/test_game_logic.py"],
    "game/world/compiled/lamps.py": ["tests/test_lamp_kernels.py", "tests/test_lamp_steps.py",
                                     "tests/test_step_backends.py", "tests/test_lamp_rules.py"],
    "game/level/sections.py": ["tests/test_error_places.py", "tests/test_level_corpus.py", "tests/test_level_loader.py", "tests/test_level_limits.py", "tests/test_level_geometry.py", "tests/test_level_start_and_exit.py"],
    "game/level/geometry.py": ["tests/test_level_loader.py", "tests/test_level_start_and_exit.py", "tests/test_level_corpus.py", "tests/test_level_geometry.py"],
    "game/level/footprints.py": ["tests/test_walkgrid.py", "tests/test_level_geometry.py", "tests/test_fairness_footprints.py"],
    "game/level/walkgrid.py": ["tests/test_walkgrid.py", "tests/test_level_geometry.py", "tests/test_fairness_footprints.py"],
    "game/agents/planner.py": ["tests/test_planner.py", "tests/test_game_support.py", "tests/test_sim.py", "tests/test_fairness.py"],
    "game/sim/episodes.py": ["tests/test_sim_summary.py", "tests/test_sim_batched.py", "tests/test_sim.py"],
}

# Environment of a module's test run. The kernels' tests run with numba's bounds checks on:
# numba does not check indices by default, so a mutant that reads past an array (a cell
# range one too long, a wrong coordinate index) would read whatever memory lies there, and
# the run would pass or fail by chance; checked, it raises IndexError and fails every time.
_CHECKED = {"NUMBA_BOUNDSCHECK": "1"}
MODULE_ENV: dict[str, dict[str, str]] = {
    "game/world/compiled/step.py": _CHECKED,
    "game/world/compiled/tables.py": _CHECKED,
    "game/world/compiled/common.py": _CHECKED,
    "game/world/compiled/move.py": _CHECKED,
    "game/world/compiled/sight.py": _CHECKED,
    "game/world/compiled/lamps.py": _CHECKED,
}

# Hand-written shader mutants: (file, exact text, replacement, what it breaks).
SHADER_MUTANTS: list[tuple[str, str, str, str]] = [
    ("shaders/common/cone.glsl", "t * t * (3.0 - 2.0 * t)", "t", "linear angular falloff"),
    ("shaders/common/cone.glsl", "cos_theta >= cos_outer ? 1.0 : 0.0", "cos_theta > cos_outer ? 1.0 : 0.0",
     "hard edge excludes the boundary"),
    ("shaders/ao_alchemy.frag", " + z_c * AO_BETA", "", "Alchemy's beta term removed"),
    ("shaders/ao_alchemy.frag", "max(0.0, dot(v, n)", "abs(dot(v, n)", "AO counts back-facing samples"),
    ("shaders/blur_bilateral.frag", "exp(-float(i * i)", "exp(float(i * i)", "blur weights grow with distance"),
    ("shaders/blur_bilateral.frag", "c *= c; c *= c; c *= c;", "c *= c;", "normal weight cos^2, not cos^8"),
    ("shaders/volumetric.frag", "sum *= dth / (float(n) * hp);", "sum *= dth / float(n);",
     "equi-angular pdf without its 1/h"),
    ("shaders/volumetric.frag", "* (dot(x, x) + VL_SOFT);", "* dot(x, x);", "equi-angular pdf's soft term"),
]
SHADER_TESTS = ["tests/test_cone_glsl.py", "tests/test_ao.py", "tests/test_volumetric_gl.py", "tests/test_render_cache.py", "tests/test_render_cli.py",
                "tests/test_temporal_rejection.py"]

_SWAP_BIN = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult,
             ast.FloorDiv: ast.Mult, ast.Pow: ast.Mult}
_SWAP_CMP = {ast.Lt: ast.LtE, ast.LtE: ast.Lt, ast.Gt: ast.GtE, ast.GtE: ast.Gt,
             ast.Eq: ast.NotEq, ast.NotEq: ast.Eq}
_SWAP_BOOL = {ast.And: ast.Or, ast.Or: ast.And}


@dataclass
class Mutant:
    """One change to one file: ``text`` replaced by ``new`` at byte ``offset``."""

    file: str
    line: int
    offset: int
    text: str
    new: str
    kind: str
    status: str = "pending"
    detail: str = ""
    seconds: float = 0.0
    source: str = ""     # the mutated source line, stripped
    function: str = ""   # the innermost enclosing def ("" at module level, in shaders)

    @property
    def key(self) -> tuple[str, str, str, str]:
        """What identifies the mutant across edits elsewhere in its file."""
        return (self.file, self.source, self.text, self.new)

    @property
    def label(self) -> str:
        return f"{self.file}:{self.line}: {self.kind}: `{self.text}` -> `{self.new}`"


def _docstring_lines(tree: ast.AST) -> set[int]:
    lines = set()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr) \
                and isinstance(getattr(body[0], "value", None), ast.Constant) \
                and isinstance(body[0].value.value, str):
            lines.update(range(body[0].lineno, body[0].end_lineno + 1))
    return lines


def python_mutants(path: str, semantic: bool = False) -> list[Mutant]:
    """Every single-token mutant of ``path`` (operators, comparisons, constants, not), or
    with ``semantic`` every semantic one (``tools/semantic_mutants.py``: names swapped or
    confused, a condition's operand dropped, a call's arguments swapped)."""
    src = (ROOT / path).read_text()
    if semantic:
        return _semantic(path, src)
    tree = ast.parse(src)
    skip = _docstring_lines(tree)
    lines = src.splitlines(keepends=True)
    line_start = [0]
    for ln in lines:
        line_start.append(line_start[-1] + len(ln))

    # Innermost enclosing def of each line (defs nest, so the shortest span wins).
    owner: dict[int, tuple[int, str]] = {}
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            span = node.end_lineno - node.lineno
            for ln in range(node.lineno, node.end_lineno + 1):
                if ln not in owner or span < owner[ln][0]:
                    owner[ln] = (span, node.name)

    def seg(node) -> tuple[int, str]:
        # Single-line nodes only (add() checks). col_offset counts UTF-8 bytes; the offset
        # into src counts characters. Sliced here: ast.get_source_segment re-splits the
        # whole source on every call (seconds for engine/cone.py).
        raw = lines[node.lineno - 1].encode()
        col = len(raw[:node.col_offset].decode())
        return line_start[node.lineno - 1] + col, raw[node.col_offset:node.end_col_offset].decode()

    out: list[Mutant] = []

    def add(node, new_node, kind):
        if node.lineno in skip or getattr(node, "end_lineno", node.lineno) != node.lineno:
            return
        off, text = seg(node)
        if not text:
            return
        new = ast.unparse(new_node)
        if new != text:
            out.append(Mutant(path, node.lineno, off, text, new, kind,
                              source=lines[node.lineno - 1].strip(),
                              function=owner.get(node.lineno, (0, ""))[1]))

    for node in ast.walk(tree):
        if isinstance(node, ast.BinOp) and type(node.op) in _SWAP_BIN:
            add(node, ast.BinOp(node.left, _SWAP_BIN[type(node.op)](), node.right), "arith")
        elif isinstance(node, ast.Compare) and len(node.ops) == 1 and type(node.ops[0]) in _SWAP_CMP:
            add(node, ast.Compare(node.left, [_SWAP_CMP[type(node.ops[0])]()], node.comparators), "compare")
        elif isinstance(node, ast.BoolOp) and type(node.op) in _SWAP_BOOL:
            add(node, ast.BoolOp(_SWAP_BOOL[type(node.op)](), node.values), "logic")
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
            add(node, node.operand, "negation")
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            add(node, node.operand, "sign")
        elif isinstance(node, ast.Constant) and type(node.value) in (int, float) \
                and not isinstance(node.value, bool):
            v = node.value
            add(node, ast.Constant(v * 2 if v not in (0, 1) else v + 1), "constant")
    return out


def _owners(tree: ast.AST) -> dict[int, str]:
    """Line -> the innermost def enclosing it (defs nest, so the shortest span wins)."""
    owner: dict[int, tuple[int, str]] = {}
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            span = node.end_lineno - node.lineno
            for ln in range(node.lineno, node.end_lineno + 1):
                if ln not in owner or span < owner[ln][0]:
                    owner[ln] = (span, node.name)
    return {ln: name for ln, (_, name) in owner.items()}


def _semantic(path: str, src: str) -> list[Mutant]:
    tree = ast.parse(src)
    owner, lines = _owners(tree), src.splitlines()
    return [Mutant(path, c.line, c.offset, c.text, c.new, c.kind, source=lines[c.line - 1].strip(),
                   function=owner.get(c.line, ""))
            for c in semantic_candidates(src, _docstring_lines(tree))]


def shader_mutants() -> list[Mutant]:
    out = []
    for file, text, new, why in SHADER_MUTANTS:
        src = (ROOT / file).read_text()
        off = src.find(text)
        if off < 0:
            print(f"shader mutant not applicable (text not found): {file}: {text!r}", file=sys.stderr)
            continue
        line = src[:off].count("\n") + 1
        out.append(Mutant(file, line, off, text, new, f"shader ({why})",
                          source=src.splitlines()[line - 1].strip()))
    return out


def _copy_tree(dst: Path) -> None:
    ignore = shutil.ignore_patterns(".git", "__pycache__", "*.egg-info", "build", ".hypothesis",
                                    ".pytest_cache", "out", "mutants")
    shutil.copytree(ROOT, dst, ignore=ignore, dirs_exist_ok=True)


def _clear_numba_cache(scratch: Path) -> None:
    """Delete numba's disk cache in the scratch tree. Its index only notices edits to a
    kernel's own file: a kernel calling a mutated function of another file would run the
    cached, unmutated code (and a cached mutant would outlive its run)."""
    for f in scratch.rglob("*.nb[ic]"):
        f.unlink()


def run_mutant(m: Mutant, tests: list[str], scratch: Path, timeout: float) -> Mutant:
    """Apply ``m`` in ``scratch`` (a copy of the tree), run ``tests``, restore the file."""
    target = scratch / m.file
    original = target.read_text()
    # A kernel file's mutant, or bounds-checked kernels (compiled differently), starts
    # from an empty cache.
    jit = "@njit" in original or "NUMBA_BOUNDSCHECK" in MODULE_ENV.get(m.file, {})
    if jit:
        _clear_numba_cache(scratch)
    assert original[m.offset:m.offset + len(m.text)] == m.text, m.label
    target.write_text(original[:m.offset] + m.new + original[m.offset + len(m.text):])
    env = dict(os.environ, PYTHONPATH=str(scratch), HYPOTHESIS_PROFILE="ci",
               PYTHONDONTWRITEBYTECODE="1", **MODULE_ENV.get(m.file, {}))
    t0 = time.perf_counter()
    try:
        r = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
                            *tests], cwd=scratch, env=env, capture_output=True, text=True,
                           timeout=timeout)
        if r.returncode == 0:
            m.status = "survived"
        elif r.returncode == 1:
            m.status = "killed"
            failed = [ln for ln in r.stdout.splitlines() if ln.startswith("FAILED")]
            m.detail = failed[0][7:] if failed else ""
        else:
            m.status = "error"   # collection error or crash: the mutant broke imports
            m.detail = (r.stdout + r.stderr).strip().splitlines()[-1:][0] if (r.stdout + r.stderr).strip() else ""
    except subprocess.TimeoutExpired:
        m.status, m.detail = "killed", f"timeout after {timeout:g} s"
    finally:
        target.write_text(original)
        if jit:
            _clear_numba_cache(scratch)
    m.seconds = time.perf_counter() - t0
    return m


def equivalents(folder: Path = EQUIVALENT_DIR) -> dict[tuple[str, str, str, str, str, int], str]:
    """Known equivalent mutants: (file, source line, text, new, function, occurrence) -> why
    (function "" and occurrence 0 for an entry that gives neither)."""
    out = {}
    for f in sorted(folder.glob("*.toml")) if folder.is_dir() else ():
        for i, e in enumerate(tomllib.loads(f.read_text()).get("mutant", [])):
            missing = {"file", "line", "text", "new", "why"} - set(e)
            if missing:
                raise SystemExit(f"{f}: mutant[{i}]: missing {', '.join(sorted(missing))}")
            occ = e.get("occurrence", 0)
            if not isinstance(occ, int) or occ < 0:
                raise SystemExit(f"{f}: mutant[{i}]: occurrence must be an integer >= 1")
            out[(e["file"], e["line"].strip(), e["text"], e["new"], e.get("function", ""), occ)] = e["why"]
    return out


_load_equivalents = equivalents


def mark_equivalents(ms: list[Mutant], known: dict) -> None:
    """Mark the mutants the registry lists as equivalent (status and reason).

    An entry names a mutant by its line, text and replacement; where that names several
    mutants of the file (the same line twice, or the same token twice on one line) it must
    also give ``function`` (the enclosing def) and/or ``occurrence`` (1-based, in source
    order among the mutants it still names). An ambiguous entry matches nothing (the
    mutants run) and a warning says what to add: it can never mark a twin equivalent.
    """
    index: dict[tuple, list[tuple[str, int, str]]] = {}
    for (file, line, text, new, fn, occ), why in known.items():
        index.setdefault((file, line, text, new), []).append((fn, occ, why))
    full: dict[tuple[str, bool], list[Mutant]] = {}
    for m in ms:
        for fn, occ, why in index.get(m.key, ()):
            if fn and fn != m.function:
                continue
            # Twins are counted within the mutant's own family (operator or semantic).
            fam = (m.file, m.kind in SEMANTIC_KINDS)
            if fam not in full:
                full[fam] = python_mutants(*fam) if m.file.endswith(".py") else list(ms)
            group = sorted(x.offset for x in full[fam]
                           if x.key == m.key and (not fn or x.function == fn))
            if occ:
                if occ <= len(group) and group[occ - 1] == m.offset:
                    m.status, m.detail = "equivalent", why
            elif len(group) == 1:
                m.status, m.detail = "equivalent", why
            else:
                print(f"equivalent entry for {m.file}: {m.source!r} ({m.text!r} -> {m.new!r}) names "
                      f"{len(group)} mutants; add function = {m.function!r} and/or occurrence = "
                      f"{group.index(m.offset) + 1 if m.offset in group else '?'}", file=sys.stderr)


def baseline_passes(file: str, tests: list[str], scratch: Path, timeout: float) -> bool:
    """Whether ``tests`` pass on the unmodified scratch tree (run as for a mutant of
    ``file``, in its environment). A test that already fails would "kill" every mutant
    that reaches it."""
    m = run_mutant(Mutant(file, 0, 0, "", "", "baseline"), tests, scratch, timeout)
    if m.status != "survived":   # say which test failed, or that the run timed out
        print(f"baseline of {file}: {m.detail or m.status} after {m.seconds:.0f} s", file=sys.stderr)
    return m.status == "survived"


def score(ms: list[Mutant]) -> tuple[int, int]:
    """(killed, total) over the non-equivalent mutants run, a crash of the tests
    counting as a kill."""
    done = [m for m in ms if m.status not in ("pending", "equivalent")]
    return sum(m.status in ("killed", "error") for m in done), len(done)


def _commit() -> str:
    try:
        r = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                           text=True, check=True)
        # Edits under docs/ (this results file among them) do not change what was tested.
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".",
                                ":(exclude)docs"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
        return r.stdout.strip() + ("+changes" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def store_results(results: dict[str, list[Mutant]], path: Path, command: str,
                  commit: str) -> dict:
    """Merge this run's modules into the results file; returns the whole store.
    ``commit`` is the tree's when the run copied it (it may have moved on since)."""
    store = json.loads(path.read_text()) if path.exists() else {}
    for mod, ms in results.items():
        store[mod] = {"command": command, "commit": commit, "mutants": [asdict(m) for m in ms]}
    path.write_text(json.dumps(store, indent=1, sort_keys=True) + "\n")
    return store


SEMANTIC_SUFFIX = " [semantic]"   # results-store key of a module's semantic run


def _cells(entry: dict | None) -> list[str]:
    """sampled, equivalent, killed, score, survivors of one stored run ("-" for none)."""
    if entry is None:
        return ["-"] * 5
    ms = [Mutant(**m) for m in entry["mutants"]]
    k, n = score(ms)
    eq = sum(m.status == "equivalent" for m in ms)
    return [str(len(ms)), str(eq), str(k), f"{100.0 * k / max(n, 1):.0f} %", str(n - k)]


def write_report(store: dict, path: Path) -> None:
    """Render every module of the results store into ``path``'s score section: one row
    per module with its operator and its semantic run side by side, then each run's
    command and commit, the survivors and the equivalents met."""
    lines = ["## Mutation score", "",
             "Each module's latest run (`python tools/mutation.py MODULE ...`, operator mutants; "
             "with `--semantic`, semantic ones; the results are in `docs/mutation_results.json`). "
             "Score = killed / (run - equivalent).", "",
             "| module | sampled | equivalent | killed | score | survivors "
             "| semantic sampled | equivalent | killed | semantic score | survivors |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    order = [*MODULES, "shaders"]
    keys = sorted(store, key=lambda k: (order.index(k.removesuffix(SEMANTIC_SUFFIX))
                                        if k.removesuffix(SEMANTIC_SUFFIX) in order else len(order),
                                        k.endswith(SEMANTIC_SUFFIX)))
    mods = list(dict.fromkeys(k.removesuffix(SEMANTIC_SUFFIX) for k in keys))
    for mod in mods:
        cells = _cells(store.get(mod)) + _cells(store.get(mod + SEMANTIC_SUFFIX))
        lines.append(f"| `{mod}` | " + " | ".join(cells) + " |")
    lines += ["", "Runs:", ""]
    lines += [f"- `{k}`: `{store[k]['command']}` at {store[k]['commit']}" for k in keys]
    surv = [m for k in keys for m in map(lambda d: Mutant(**d), store[k]["mutants"])
            if m.status == "survived"]
    lines += ["", "Surviving mutants:" if surv else "No surviving mutants."]
    lines += [""] if surv else []
    for m in surv:
        lines.append(f"- `{m.file}:{m.line}` {m.kind}: `{m.text}` -> `{m.new}`")
    eqs = [(m, why) for k in keys for m in map(lambda d: Mutant(**d), store[k]["mutants"])
           if m.status == "equivalent" for why in [m.detail]]
    if eqs:
        lines += ["", "Equivalent mutants met in these runs (reasons from "
                  "`tools/mutants_equivalent/*.toml`):", ""]
        for m, why in eqs:
            lines.append(f"- `{m.file}:{m.line}` `{m.text}` -> `{m.new}`: {why}")
    body = "\n".join(lines).rstrip("\n") + "\n"
    old = path.read_text() if path.exists() else "# Testing\n"
    start = old.find("## Mutation score")
    if start >= 0:
        # The generated part ends at the next heading: a "###" subsection (the prose
        # reading the survivors) is kept, as is the next "##" section.
        ends = [e for e in (old.find("\n## ", start + 3), old.find("\n### ", start + 3)) if e >= 0]
        end = min(ends) if ends else -1
        tail = old[end + 1:] if end >= 0 else ""
        old = old[:start].rstrip() + "\n\n" + body + ("\n" + tail if tail else "")
        path.write_text(old)
    else:
        path.write_text(old.rstrip() + "\n\n" + body)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("modules", nargs="*", help=f"core modules (default: all, plus 'shaders'): "
                                                 f"{', '.join(MODULES)}")
    ap.add_argument("--max-per-module", type=int, default=40,
                    help="sample at most this many mutants per module (default 40; 0 = all)")
    ap.add_argument("--seed", type=int, default=0, help="sampling seed (default 0)")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per mutant run (default 300)")
    ap.add_argument("--report", type=Path, default=None,
                    help="render every module's latest result into this Markdown file's score section")
    ap.add_argument("--results", type=Path, default=RESULTS,
                    help="results store updated with this run's modules (default docs/mutation_results.json)")
    ap.add_argument("--json", type=Path, default=None, help="also write this run's mutants here")
    ap.add_argument("--list", action="store_true", help="list the mutants and stop")
    ap.add_argument("--semantic", action="store_true",
                    help="semantic mutants (tools/semantic_mutants.py) instead of operator ones")
    ap.add_argument("--survivors", action="store_true",
                    help="rerun only the survivors of each module's stored run (after new tests "
                         "or equivalents); the other mutants keep their stored results")
    args = ap.parse_args(argv)
    chosen = args.modules or [*MODULES, "shaders"]
    if args.semantic and "shaders" in chosen:
        chosen = [m for m in chosen if m != "shaders"]
        if not chosen:
            ap.error("the shaders have no semantic mutants")
    for m in chosen:
        if m != "shaders" and m not in MODULES:
            ap.error(f"unknown module {m!r}; choose from {', '.join(MODULES)} or 'shaders'")
    plan: dict[str, tuple[list[Mutant], list[str]]] = {}
    stored = json.loads(args.results.read_text()) if args.survivors and args.results.exists() else {}
    for mod in chosen:
        if args.survivors:
            entry = stored.get(mod + (SEMANTIC_SUFFIX if args.semantic else ""))
            if entry is None:
                ap.error(f"--survivors: no stored run of {mod} in {args.results}")
            ms = [Mutant(**d) for d in entry["mutants"]]
            for m in ms:
                m.status = "pending" if m.status == "survived" else m.status
            plan[mod] = (ms, SHADER_TESTS if mod == "shaders" else MODULES[mod])
            continue
        ms = shader_mutants() if mod == "shaders" else python_mutants(mod, args.semantic)
        if args.max_per_module and len(ms) > args.max_per_module:
            # A generator per module: a module's sample does not depend on which other
            # modules the same command runs.
            rng = random.Random(args.seed)
            ms = sorted(rng.sample(ms, args.max_per_module), key=lambda m: m.offset)
        plan[mod] = (ms, SHADER_TESTS if mod == "shaders" else MODULES[mod])
    known = equivalents()
    for ms, _ in plan.values():
        mark_equivalents([m for m in ms if m.status == "pending"], known)
    if args.list:
        for mod, (ms, _) in plan.items():
            for m in ms:
                print(("[equivalent] " if m.status == "equivalent" else "") + m.label)
        return 0
    results: dict[str, list[Mutant]] = {}
    commit = _commit()   # of the tree copied below
    with tempfile.TemporaryDirectory(prefix="umbra-mut-") as tmp:
        scratch = Path(tmp) / "tree"
        _copy_tree(scratch)
        total = sum(m.status == "pending" for ms, _ in plan.values() for m in ms)
        done = 0
        passed: set[tuple] = set()   # (tests, environment) whose baseline passed
        for mod, (ms, tests) in plan.items():
            # The tests must pass on the unmodified tree first: a test that already fails
            # would "kill" every mutant that reaches it. Modules sharing a test list and
            # an environment (the kernels' files) share one baseline run (minutes each).
            pending = any(m.status == "pending" for m in ms)
            base = (tuple(tests), tuple(sorted(MODULE_ENV.get(ms[0].file, {}).items())))
            if pending and base not in passed:
                if not baseline_passes(ms[0].file, tests, scratch, args.timeout):
                    print(f"{mod}: its tests fail without any mutant; fix them first", file=sys.stderr)
                    return 2
                passed.add(base)
            results[mod + (SEMANTIC_SUFFIX if args.semantic else "")] = ms
            for m in ms:
                if m.status != "pending":   # equivalent, or kept from the stored run
                    continue
                run_mutant(m, tests, scratch, args.timeout)
                done += 1
                print(f"[{done}/{total}] {m.status:8s} {m.seconds:5.1f} s  {m.label}", flush=True)
    for mod, ms in results.items():
        k, n = score(ms)
        print(f"{mod}: {k}/{n} killed ({100.0 * k / max(n, 1):.0f} %)")
    command = "python tools/mutation.py " + " ".join(argv if argv is not None else sys.argv[1:])
    if args.survivors:    # the sample is the stored run's: say which command drew it
        command = " then ".join([stored[k]["command"] for k in results][:1] + [command.strip()])
    store = store_results(results, args.results, command.strip(), commit)
    if args.report:
        write_report(store, args.report)
    if args.json:
        args.json.write_text(json.dumps({k: [asdict(m) for m in v] for k, v in results.items()}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

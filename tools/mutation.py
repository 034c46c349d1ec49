"""Mutation testing of Umbra's core modules and shaders: does the suite notice a bug?

    python tools/mutation.py [MODULE ...] [--max-per-module 40] [--seed 0] [--jobs 1]
                             [--report docs/testing.md] [--list]

Each mutant is one small, realistic change to one line of a core module (an operator
swapped, a comparison loosened, a constant nudged, a branch negated) or one of a
hand-written set of shader mutants (the AO estimator, blur weights, the equi-angular
pdf, the cone). For each mutant the script copies the repository to a scratch folder,
applies the change there (never to the working tree), and runs the tests that cover
that module, stopping at the first failure. A mutant is *killed* when a test fails or
the run times out, *survives* when every test passes.

Why not mutmut or cosmic-ray: both rewrite every function of the module under test
(mutmut's trampolines) or need a session database and a per-project runner config, and
neither mutates GLSL. Ours has to run tests that start subprocesses (the CLI, Xvfb),
compile shaders from files and compare float32 GLSL with numpy, which only work on an
unmodified copy of the tree plus one edited line. The mutation operators are the
classic ones (Offutt's sufficient set: arithmetic, relational, logical, constant).

Not in CI (minutes per module). The report lists the score per module and every
surviving mutant; docs/testing.md says which survivors are equivalent.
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
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# Core module -> the tests that cover it (run in this order; the first failure kills).
MODULES: dict[str, list[str]] = {
    "engine/cone.py": ["tests/test_cone_segment.py", "tests/test_cone_reference.py",
                       "tests/test_cone_exposure.py"],
    "engine/occlusion.py": ["tests/test_mutants_occlusion.py", "tests/test_occlusion.py",
                            "tests/test_occlusion_ends.py",
                            "tests/test_gaps_occlusion.py", "tests/test_cone_occlusion.py",
                            "tests/test_bodies.py"],
    "engine/broadphase.py": ["tests/test_mutants_occlusion.py", "tests/test_occlusion.py",
                             "tests/test_occlusion_ends.py", "tests/test_batched_world.py"],
    "game/world/detection.py": ["tests/test_mutants_world.py", "tests/test_game_detection.py", "tests/test_gaps_detection.py",
                                "tests/test_bodies.py", "tests/test_game_logic.py"],
    "game/world/batch_sight.py": ["tests/test_mutants_world.py", "tests/test_batched_world.py", "tests/test_game_detection.py",
                                  "tests/test_bodies.py", "tests/test_game_logic.py"],
    "game/world/batch.py": ["tests/test_mutants_world.py", "tests/test_batched_world.py", "tests/test_game_logic.py",
                            "tests/test_game_determinism.py"],
    "game/level/sections.py": ["tests/test_error_places.py", "tests/test_level_corpus.py", "tests/test_level_loader.py",
                               "tests/test_level_limits.py", "tests/test_gaps_level.py"],
    "game/level/geometry.py": ["tests/test_level_corpus.py", "tests/test_level_geometry.py",
                               "tests/test_level_loader.py", "tests/test_gaps_level.py"],
    "game/level/footprints.py": ["tests/test_walkgrid.py", "tests/test_level_geometry.py",
                                 "tests/test_gaps_level.py", "tests/test_fairness_footprints.py"],
    "game/level/walkgrid.py": ["tests/test_walkgrid.py", "tests/test_level_geometry.py",
                               "tests/test_gaps_level.py", "tests/test_fairness_footprints.py"],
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
SHADER_TESTS = ["tests/test_cone_glsl.py", "tests/test_ao.py", "tests/test_volumetric_gl.py",
                "tests/test_gaps_ao_beta.py", "tests/test_render_cache.py", "tests/test_gaps_render.py"]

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


def python_mutants(path: str) -> list[Mutant]:
    """Every single-token mutant of ``path`` (operators, comparisons, constants, not)."""
    src = (ROOT / path).read_text()
    tree = ast.parse(src)
    skip = _docstring_lines(tree)
    lines = src.splitlines(keepends=True)
    line_start = [0]
    for ln in lines:
        line_start.append(line_start[-1] + len(ln))

    def seg(node) -> tuple[int, str]:
        # col_offset counts UTF-8 bytes; the offset into src counts characters.
        col = len(lines[node.lineno - 1].encode()[:node.col_offset].decode())
        return line_start[node.lineno - 1] + col, ast.get_source_segment(src, node) or ""

    out: list[Mutant] = []

    def add(node, new_node, kind):
        if node.lineno in skip or getattr(node, "end_lineno", node.lineno) != node.lineno:
            return
        off, text = seg(node)
        if not text:
            return
        new = ast.unparse(new_node)
        if new != text:
            out.append(Mutant(path, node.lineno, off, text, new, kind))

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


def shader_mutants() -> list[Mutant]:
    out = []
    for file, text, new, why in SHADER_MUTANTS:
        src = (ROOT / file).read_text()
        off = src.find(text)
        if off < 0:
            print(f"shader mutant not applicable (text not found): {file}: {text!r}", file=sys.stderr)
            continue
        out.append(Mutant(file, src[:off].count("\n") + 1, off, text, new, f"shader ({why})"))
    return out


def _copy_tree(dst: Path) -> None:
    ignore = shutil.ignore_patterns(".git", "__pycache__", "*.egg-info", "build", ".hypothesis",
                                    ".pytest_cache", "out", "mutants")
    shutil.copytree(ROOT, dst, ignore=ignore, dirs_exist_ok=True)


def run_mutant(m: Mutant, tests: list[str], scratch: Path, timeout: float) -> Mutant:
    """Apply ``m`` in ``scratch`` (a copy of the tree), run ``tests``, restore the file."""
    target = scratch / m.file
    original = target.read_text()
    assert original[m.offset:m.offset + len(m.text)] == m.text, m.label
    target.write_text(original[:m.offset] + m.new + original[m.offset + len(m.text):])
    env = dict(os.environ, PYTHONPATH=str(scratch), HYPOTHESIS_PROFILE="ci",
               PYTHONDONTWRITEBYTECODE="1")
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
    m.seconds = time.perf_counter() - t0
    return m


def score(ms: list[Mutant]) -> tuple[int, int]:
    """(killed, total) counting a crash of the tests as a kill."""
    done = [m for m in ms if m.status != "pending"]
    return sum(m.status in ("killed", "error") for m in done), len(done)


def write_report(results: dict[str, list[Mutant]], path: Path, command: str) -> None:
    lines = ["## Mutation score", "", f"Command: `{command}`", "",
             "| module | mutants run | killed | score | survivors |", "|---|---:|---:|---:|---:|"]
    for mod, ms in results.items():
        k, n = score(ms)
        lines.append(f"| `{mod}` | {n} | {k} | {100.0 * k / max(n, 1):.0f} % | {n - k} |")
    lines += ["", "Surviving mutants:", ""]
    for mod, ms in results.items():
        for m in ms:
            if m.status == "survived":
                lines.append(f"- `{m.file}:{m.line}` {m.kind}: `{m.text}` -> `{m.new}`")
    body = "\n".join(lines) + "\n"
    old = path.read_text() if path.exists() else "# Testing\n"
    start = old.find("## Mutation score")
    if start >= 0:
        end = old.find("\n## ", start + 3)
        old = old[:start] + (old[end + 1:] if end >= 0 else "")
    path.write_text(old.rstrip() + "\n\n" + body)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("modules", nargs="*", help=f"core modules (default: all, plus 'shaders'): "
                                                 f"{', '.join(MODULES)}")
    ap.add_argument("--max-per-module", type=int, default=40,
                    help="sample at most this many mutants per module (default 40; 0 = all)")
    ap.add_argument("--seed", type=int, default=0, help="sampling seed (default 0)")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per mutant run (default 300)")
    ap.add_argument("--report", type=Path, default=None, help="update this Markdown file's score section")
    ap.add_argument("--json", type=Path, default=None, help="write every mutant's result here")
    ap.add_argument("--list", action="store_true", help="list the mutants and stop")
    args = ap.parse_args(argv)
    chosen = args.modules or [*MODULES, "shaders"]
    for m in chosen:
        if m != "shaders" and m not in MODULES:
            ap.error(f"unknown module {m!r}; choose from {', '.join(MODULES)} or 'shaders'")
    rng = random.Random(args.seed)
    plan: dict[str, tuple[list[Mutant], list[str]]] = {}
    for mod in chosen:
        ms = shader_mutants() if mod == "shaders" else python_mutants(mod)
        if args.max_per_module and len(ms) > args.max_per_module:
            ms = sorted(rng.sample(ms, args.max_per_module), key=lambda m: m.offset)
        plan[mod] = (ms, SHADER_TESTS if mod == "shaders" else MODULES[mod])
    if args.list:
        for mod, (ms, _) in plan.items():
            for m in ms:
                print(m.label)
        return 0
    results: dict[str, list[Mutant]] = {}
    with tempfile.TemporaryDirectory(prefix="umbra-mut-") as tmp:
        scratch = Path(tmp) / "tree"
        _copy_tree(scratch)
        total = sum(len(ms) for ms, _ in plan.values())
        done = 0
        for mod, (ms, tests) in plan.items():
            results[mod] = ms
            for m in ms:
                run_mutant(m, tests, scratch, args.timeout)
                done += 1
                print(f"[{done}/{total}] {m.status:8s} {m.seconds:5.1f} s  {m.label}", flush=True)
    for mod, ms in results.items():
        k, n = score(ms)
        print(f"{mod}: {k}/{n} killed ({100.0 * k / max(n, 1):.0f} %)")
    command = "python tools/mutation.py " + " ".join(argv if argv is not None else sys.argv[1:])
    if args.report:
        write_report(results, args.report, command.strip())
    if args.json:
        args.json.write_text(json.dumps({k: [asdict(m) for m in v] for k, v in results.items()}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

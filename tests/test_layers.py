"""The import rule of docs/architecture.md, checked on the source: inside game/, imports
flow one way (rl -> view -> sim -> agents -> world -> level), engine never imports game,
and only umbra.game.view (and umbra.game.rl's optional renderer) may name GL or pygame modules, and
only inside functions."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
ORDER = ["level", "world", "agents", "sim", "view", "rl"]   # each may import those before it
GL = ("moderngl", "pygame", "umbra.engine.gl", "glcontext")


def _imports(path: Path):
    """(module name, lazy) for every import in ``path``; lazy = inside a function."""
    tree = ast.parse(path.read_text())
    out = []

    def visit(node, lazy):
        for child in ast.iter_child_nodes(node):
            inner = lazy or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            if isinstance(child, ast.Import):
                out.extend((a.name, inner) for a in child.names)
            elif isinstance(child, ast.ImportFrom) and child.module and child.level == 0:
                out.append((child.module, inner))
            visit(child, inner)

    visit(tree, False)
    return out


def _package(path: Path) -> str:
    parts = path.relative_to(ROOT / "game").parts
    return parts[0] if len(parts) > 1 else ""


GAME_FILES = sorted((ROOT / "game").rglob("*.py"))


@pytest.mark.parametrize("path", GAME_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_game_imports_flow_one_way(path):
    pkg = _package(path)
    if pkg not in ORDER:
        return   # game/__init__.py
    allowed = set(ORDER[:ORDER.index(pkg) + 1])
    for name, _ in _imports(path):
        if name.startswith("umbra.game."):
            target = name.split(".")[2]
            assert target in allowed, f"{path.relative_to(ROOT)} imports {name} (above {pkg})"


@pytest.mark.parametrize("path", GAME_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_only_the_view_names_gl_and_then_lazily(path):
    pkg = _package(path)
    for name, lazy in _imports(path):
        if name.startswith(GL):
            assert pkg in ("view", "rl"), f"{path.relative_to(ROOT)} imports {name}"
            assert lazy, f"{path.relative_to(ROOT)} imports {name} at module level"


@pytest.mark.parametrize("path", sorted((ROOT / "engine").rglob("*.py")),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_engine_never_imports_game(path):
    for name, _ in _imports(path):
        # umbra.paths (where the shaders are) imports nothing of Umbra: a leaf, below all.
        if name == "umbra.paths":
            continue
        if name == "umbra.engine" or name.startswith("umbra.engine."):
            continue
        assert not name.startswith(("game", "engine", "umbra")), \
            f"{path.relative_to(ROOT)} imports {name}"


def test_umbra_paths_is_a_leaf():
    assert not [n for n, _ in _imports(ROOT / "umbra" / "paths.py")
                if n.startswith(("game", "engine", "umbra"))]


SOURCE_FILES = sorted(p for top in ("game", "engine", "umbra", "tests", "bench", "tools")
                      for p in (ROOT / top).rglob("*.py"))


@pytest.mark.parametrize("path", SOURCE_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_everything_is_imported_under_the_one_name_umbra(path):
    # Installed, only umbra/ reaches site-packages: a bare `game` or `engine` import
    # would find a user's own game.py (or the unrelated PyPI package) instead.
    bare = [n for n, _ in _imports(path) if n.split(".")[0] in ("game", "engine")]
    assert not bare, f"{path.relative_to(ROOT)} imports {bare} (use umbra.{bare[0]})"


def test_the_rule_catches_an_upward_import(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from umbra.game.view.scene import build_frame\n")
    assert ("umbra.game.view.scene", False) in _imports(bad)


# -- one import graph without cycles, no private names across modules, short functions --
def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return "umbra." + ".".join(parts) if parts[0] in ("game", "engine") else ".".join(parts)


def _modules(*tops: str) -> dict[str, Path]:
    return {_module_name(p): p for top in tops for p in sorted((ROOT / top).rglob("*.py"))}


def _edges(path: Path, known) -> set[str]:
    """Modules of ``known`` that ``path`` imports (at module level or inside functions):
    ``from pkg import mod`` names the module ``pkg.mod`` when there is one."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name in known)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                if sub in known:
                    out.add(sub)
                elif node.module in known:
                    out.add(node.module)
    return out


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1 or v in graph[v]:
                    out.append(sorted(comp))
    return out


def test_no_module_of_game_and_engine_imports_itself_round_a_cycle():
    # Lazy imports (inside functions) count: a cycle broken only by importing late is
    # still two modules that need each other.
    mods = _modules("game", "engine")
    graph = {m: _edges(p, mods) - {m} for m, p in mods.items()}
    assert _cycles(graph) == []


def test_the_cycle_check_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def _private_uses(path: Path) -> list[str]:
    """``from umbra.x import _name`` and ``mod._name`` for a module ``mod`` of Umbra
    imported in ``path``."""
    tree = ast.parse(path.read_text())
    modules, found = set(), []
    umbra_mods = _modules("game", "engine", "umbra")
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("umbra") and a.asname:
                    modules.add(a.asname)
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("umbra"):
            for a in node.names:
                if a.name.startswith("_") and not a.name.startswith("__"):
                    found.append(f"from {node.module} import {a.name}")
                elif f"{node.module}.{a.name}" in umbra_mods:
                    modules.add(a.asname or a.name)
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in modules and node.attr.startswith("_")
                and not node.attr.startswith("__")):
            found.append(f"{node.value.id}.{node.attr} (line {node.lineno})")
    return found


@pytest.mark.parametrize("path", sorted(p for top in ("game", "engine", "umbra")
                                        for p in (ROOT / top).rglob("*.py")),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_no_private_name_is_used_from_another_module(path):
    assert _private_uses(path) == [], path.relative_to(ROOT)


def test_the_private_name_check_finds_both_spellings(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from umbra.game.world.state import _hidden\n"
                   "from umbra.game.world import state\n"
                   "import umbra.engine.cone as cone\n"
                   "x = state._other + cone._onb(1)\n"
                   "y = self._fine\n")
    assert _private_uses(bad) == ["from umbra.game.world.state import _hidden",
                                  "state._other (line 4)", "cone._onb (line 4)"]


MAX_FUNCTION_LINES = 80


def _long_functions(path: Path) -> list[str]:
    return [f"{n.name} ({n.end_lineno - n.lineno + 1} lines, line {n.lineno})"
            for n in ast.walk(ast.parse(path.read_text()))
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))
            and n.end_lineno - n.lineno + 1 > MAX_FUNCTION_LINES]


@pytest.mark.parametrize("path", sorted(p for top in ("game", "engine")
                                        for p in (ROOT / top).rglob("*.py")),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_no_function_is_over_eighty_lines(path):
    assert _long_functions(path) == [], path.relative_to(ROOT)

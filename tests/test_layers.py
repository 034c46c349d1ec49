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

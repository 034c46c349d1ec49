"""The wheel carries every Python package, shader and level of the checkout."""

import os
import subprocess
import sys
import tomllib
import zipfile
from fnmatch import fnmatch
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
CONFIG = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def _package_dir(package: str) -> Path:
    mapped = CONFIG.get("package-dir", {})
    # The longest mapped prefix decides, as setuptools does (umbra.game.world -> game/world).
    parts = package.split(".")
    for n in range(len(parts), 0, -1):
        head = ".".join(parts[:n])
        if head in mapped:
            return ROOT / mapped[head] / "/".join(parts[n:])
    return ROOT / package.replace(".", "/")


def test_every_python_package_is_listed():
    listed = set(CONFIG["packages"])
    for top in ("engine", "game", "umbra"):
        for init in (ROOT / top).rglob("__init__.py"):
            parts = init.parent.relative_to(ROOT).parts
            name = ".".join(parts if top == "umbra" else ("umbra",) + parts)
            assert name in listed, f"{name} is missing from [tool.setuptools] packages"


def test_every_shipped_data_file_matches_package_data():
    data = CONFIG["package-data"]
    folders = {package: _package_dir(package) for package in data}
    test_only = ROOT / "shaders" / "tests"  # compute shaders used by the test-suite only
    for package, folder in folders.items():
        nested = [f for f in folders.values() if f != folder and f.is_relative_to(folder)]
        for path in folder.rglob("*"):
            if (not path.is_file() or "__pycache__" in path.parts or path.is_relative_to(test_only)
                    or any(path.is_relative_to(n) for n in nested)):
                continue
            rel = path.relative_to(folder).as_posix()
            assert any(fnmatch(rel, pattern) for pattern in data[package]), \
                f"{package}: {rel} would not be installed"


def _build_wheel(out: Path) -> Path:
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps",
                    "-w", str(out), str(ROOT)], check=True, capture_output=True, text=True)
    (wheel,) = out.glob("umbra-*.whl")
    return wheel


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    return _build_wheel(tmp_path_factory.mktemp("wheel"))


def test_the_wheel_installs_one_top_level_package(wheel):
    with zipfile.ZipFile(wheel) as z:
        tops = {n.split("/")[0] for n in z.namelist() if not n.split("/")[0].endswith(".dist-info")}
        names = z.namelist()
    assert tops == {"umbra"}
    assert "umbra/game/world/__init__.py" in names and "umbra/engine/cone.py" in names
    assert "umbra/levels/tutorial.toml" in names and "umbra/shaders/common/cone.glsl" in names


@pytest.mark.slow
def test_installed_umbra_ignores_a_users_own_game_and_engine(wheel, tmp_path):
    # A fresh venv (the dependencies come from this interpreter's site-packages, as no
    # network is assumed), run from a folder that holds a pygame user's usual game.py and
    # engine/: Umbra must import its own modules and never theirs.
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    py = venv / "bin" / "python"
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--force-reinstall", str(wheel)],
                   check=True, capture_output=True, text=True)
    user = tmp_path / "mygame"
    (user / "engine").mkdir(parents=True)
    (user / "game.py").write_text("raise ImportError('the user game.py was imported')\n")
    (user / "engine" / "__init__.py").write_text("raise ImportError('the user engine was imported')\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    code = ("import umbra.game.world, umbra.engine.cone, umbra.game.sim, sys; "
            "print(umbra.game.world.__file__)")
    out = subprocess.run([str(py), "-c", code], cwd=user, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert str(venv) in out.stdout
    sim = subprocess.run([str(venv / "bin" / "umbra"), "sim", "tutorial", "--episodes", "1"],
                         cwd=user, env=env, capture_output=True, text=True, timeout=600)
    assert sim.returncode == 0, sim.stderr[-2000:]
    assert "escaped" in sim.stdout or "caught" in sim.stdout or "timeout" in sim.stdout, sim.stdout

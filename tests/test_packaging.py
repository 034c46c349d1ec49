"""The wheel carries every Python package, shader and level of the checkout."""

import tomllib
from fnmatch import fnmatch
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CONFIG = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def _package_dir(package: str) -> Path:
    mapped = CONFIG.get("package-dir", {})
    return ROOT / mapped.get(package, package.replace(".", "/"))


def test_every_python_package_is_listed():
    listed = set(CONFIG["packages"])
    for top in ("engine", "game", "umbra"):
        for init in (ROOT / top).rglob("__init__.py"):
            name = ".".join(init.parent.relative_to(ROOT).parts)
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

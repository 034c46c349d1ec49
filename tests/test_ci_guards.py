"""The suite's own guards: skips fail under CI=true; the CI Hypothesis profile is fixed."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from hypothesis import settings

ROOT = Path(__file__).resolve().parent.parent

SKIPPING = '''
import pytest

def test_needs_something():
    pytest.skip("something is missing")

def test_fine():
    assert True
'''


def _run(tmp_path, ci: str) -> subprocess.CompletedProcess:
    (tmp_path / "test_skipping.py").write_text(SKIPPING)
    # The repository's conftest, copied beside the probe, so its hooks apply there.
    (tmp_path / "conftest.py").write_text((ROOT / "tests" / "conftest.py").read_text())
    env = {k: v for k, v in os.environ.items() if k not in ("CI", "PYTEST_ADDOPTS")}
    env["CI"] = ci
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           str(tmp_path)], capture_output=True, text=True, cwd=ROOT, env=env,
                          timeout=120)


def test_a_skip_fails_under_ci(tmp_path):
    r = _run(tmp_path, "true")
    assert r.returncode == 1, r.stdout + r.stderr
    assert "1 failed, 1 passed" in r.stdout
    assert "skipped under CI=true" in r.stdout and "something is missing" in r.stdout


def test_a_skip_is_a_skip_outside_ci(tmp_path):
    r = _run(tmp_path, "")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "1 passed, 1 skipped" in r.stdout


def test_ci_profile_is_derandomised_and_dev_explores_more():
    ci, dev = settings.get_profile("ci"), settings.get_profile("dev")
    assert ci.derandomize and ci.database is None and ci.print_blob
    assert dev.max_examples > settings.get_profile("default").max_examples


def test_ci_script_selects_the_ci_profile_and_fails_on_skips():
    text = (ROOT / ".ci" / "run").read_text()
    assert "export HYPOTHESIS_PROFILE=ci" in text and "export CI=true" in text

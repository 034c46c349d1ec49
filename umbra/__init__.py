"""Umbra: a stealth game on deferred ambient occlusion and volumetric spotlights.

Installed, everything lives under this one name: ``umbra.engine`` (the light model and
the renderer), ``umbra.game`` (levels, the world, agents, simulations, the window) and
the data packages ``umbra.shaders`` and ``umbra.levels``. In a checkout those folders sit
beside this one at the repository's root (``pyproject.toml`` maps them into the wheel);
so that a checkout runs without installing, and each git worktree runs its own code, the
root joins this package's search path there.
"""

from pathlib import Path as _Path

_ROOT = _Path(__file__).resolve().parent.parent
# Only in a checkout: the root holds this project's pyproject.toml and the mapped
# folders, which an installed wheel has inside umbra/ itself.
if (_ROOT / "pyproject.toml").is_file() and (_ROOT / "game" / "__init__.py").is_file() \
        and not (_ROOT / "umbra" / "game").exists():
    __path__.append(str(_ROOT))  # noqa: F821  (a package's __path__)


"""Where the bundled data lives: a checkout's ``shaders/`` and ``levels/``, or the wheel's copy."""

from __future__ import annotations

from pathlib import Path

_ROOT = Path(__file__).resolve().parent.parent


def _data_dir(checkout_name: str) -> Path:
    # A checkout keeps shaders/ and levels/ beside umbra/; an installed wheel holds them
    # as umbra/shaders and umbra/levels (see the package-dir mapping in pyproject.toml).
    # pyproject.toml marks a checkout: an installed umbra sits in site-packages, where a
    # folder called shaders/ or levels/ could belong to some other distribution.
    checkout = _ROOT / checkout_name
    if (_ROOT / "pyproject.toml").is_file() and checkout.is_dir():
        return checkout
    return Path(__file__).resolve().parent / checkout_name


def shader_dir() -> Path:
    """Directory holding the GLSL sources."""
    return _data_dir("shaders")


def level_dir() -> Path:
    """Directory holding the bundled level files."""
    return _data_dir("levels")


DEFAULT_LEVEL = "warehouse"
CAMPAIGN_FILE = "campaign.toml"
"""The campaign's level list in the levels folder: TOML, but not a level."""


def campaign_path() -> Path:
    """The bundled campaign file (``levels/campaign.toml``)."""
    return level_dir() / CAMPAIGN_FILE


def resolve_level(name_or_path: str | Path) -> Path:
    """Turn ``levels/x.toml``, ``x.toml`` or a bundled level name ``x`` into a path.

    A path that exists wins; otherwise the name is looked up among the bundled levels.
    The returned path may not exist (the loader reports that as a level error).
    """
    p = Path(name_or_path)
    if p.exists():
        return p
    bundled = level_dir() / (p.name if p.suffix == ".toml" else p.name + ".toml")
    return bundled if bundled.exists() and bundled.name != CAMPAIGN_FILE else p


def bundled_levels() -> list[str]:
    """Names of the bundled levels, sorted."""
    return sorted(p.stem for p in level_dir().glob("*.toml") if p.name != CAMPAIGN_FILE)


def level_not_found(name: str) -> str:
    """One line for a level that is neither a file nor a bundled level, with a suggestion."""
    import difflib

    names = bundled_levels()
    stem = Path(name).stem if Path(name).suffix == ".toml" else Path(name).name
    close = difflib.get_close_matches(stem, names, n=1, cutoff=0.6)
    hint = f"; did you mean '{close[0]}'?" if close else \
        (f" (bundled levels: {', '.join(names)})" if names else "")
    return f"{name}: no such level file or bundled level{hint}"


def cache_dir() -> Path:
    """Umbra's disk cache: ``$UMBRA_CACHE_DIR``, else ``~/.cache/umbra`` (generated levels,
    guards' shortest-path trees)."""
    import os

    root = os.environ.get("UMBRA_CACHE_DIR")
    return Path(root) if root else Path.home() / ".cache" / "umbra"

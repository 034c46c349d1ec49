"""``UMBRA_RENDER``: fields of the play window's render settings set from the environment.

``UMBRA_RENDER="upscale_sharp_from=1.0,shadow_fit=0"`` plays with those
:class:`umbra.engine.gl.settings.RenderSettings` fields changed from the preset's, so
``bench/play_fps.py`` can compare a setting on and off in one checkout, round after
round. Values are read as the field's own type (``true``/``false``/``1``/``0`` for
booleans). Plain Python, no GL import.
"""

from __future__ import annotations

import dataclasses

RENDER_ENV = "UMBRA_RENDER"


def _value(field: str, text: str, like):
    if isinstance(like, bool):
        low = text.strip().lower()
        if low not in ("1", "0", "true", "false"):
            raise ValueError(f"{RENDER_ENV}: {field}: {text!r} is not true/false/1/0")
        return low in ("1", "true")
    try:
        return type(like)(text.strip())
    except ValueError:
        raise ValueError(f"{RENDER_ENV}: {field}: {text!r} is not a valid {type(like).__name__}") from None


def with_overrides(settings, text: str | None):
    """``settings`` with the fields ``text`` names (``"a=1,b=x"``) set; ``settings`` if empty.

    Raises
    ------
    ValueError
        One line naming ``UMBRA_RENDER``, the field and the problem (unknown field, bad
        value, a pair without ``=``, or what the settings' own check says).
    """
    if not text or not text.strip():
        return settings
    names = {f.name for f in dataclasses.fields(settings)}
    changes = {}
    for pair in text.split(","):
        if not pair.strip():
            continue
        if "=" not in pair:
            raise ValueError(f"{RENDER_ENV}: {pair.strip()!r}: want FIELD=VALUE")
        field, raw = (p.strip() for p in pair.split("=", 1))
        if field not in names:
            raise ValueError(f"{RENDER_ENV}: {field}: no such render setting")
        changes[field] = _value(field, raw, getattr(settings, field))
    try:
        return dataclasses.replace(settings, **changes)
    except ValueError as exc:
        raise ValueError(f"{RENDER_ENV}: {exc}") from None

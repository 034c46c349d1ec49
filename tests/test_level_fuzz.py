"""Random mutations of valid levels either load or raise LevelError: nothing else.

Mutations act on the parsed document (delete / rename keys, change types, NaN, inf,
negative and huge numbers, drop tables, shorten or lengthen arrays) and on the text
(truncation, byte noise); the document is written back with a tiny TOML writer.
"""

from __future__ import annotations

import copy
import json
import math
import tomllib
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from umbra.game.level import LevelError, load_level_text

LEVELS = Path(__file__).parent.parent / "levels"
SOURCES = {name: (LEVELS / f"{name}.toml") for name in ("tutorial", "warehouse", "courtyard")}
TEXTS = {name: p.read_text("utf-8") for name, p in SOURCES.items()}


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def dumps(doc: dict) -> str:
    """Minimal TOML writer: scalars first, then tables, then arrays of tables."""
    out = [f"{json.dumps(k)} = {_value(v)}" for k, v in doc.items()
           if not isinstance(v, dict) and not (isinstance(v, list) and v and
                                                all(isinstance(t, dict) for t in v))]
    for k, v in doc.items():
        if isinstance(v, dict):
            out.append(f"[{json.dumps(k)}]")
            out += [f"{json.dumps(kk)} = {_value(vv)}" for kk, vv in v.items()]
        elif isinstance(v, list) and v and all(isinstance(t, dict) for t in v):
            for t in v:
                out.append(f"[[{json.dumps(k)}]]")
                out += [f"{json.dumps(kk)} = {_value(vv)}" for kk, vv in t.items()]
    return "\n".join(out) + "\n"


def test_writer_round_trips():
    for text in TEXTS.values():
        doc = tomllib.loads(text)
        assert tomllib.loads(dumps(doc)) == doc


WEIRD = st.sampled_from([math.nan, math.inf, -math.inf, -1.0, 0.0, -1e9, 1e9, 1e300, 1e-300,
                         "text", "", True, [], [1.0], [1.0, 2.0, 3.0, 4.0], {}, {"a": 1},
                         [[0.0, 0.0]], 7, -3, [math.nan, 1.0], ["a", "b"], [0.0, 0.0, 0.0]])


def _containers(node, path=()):
    """All (container, key) pairs inside the document."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield node, k
            yield from _containers(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield node, i
            yield from _containers(v, path + (i,))


@st.composite
def mutated_doc(draw):
    name = draw(st.sampled_from(sorted(TEXTS)))
    doc = copy.deepcopy(tomllib.loads(TEXTS[name]))
    for _ in range(draw(st.integers(1, 4))):
        slots = list(_containers(doc))
        if not slots:
            break
        parent, key = draw(st.sampled_from(slots))
        op = draw(st.sampled_from(["delete", "weird", "rename", "scale", "negate", "dup"]))
        if op == "delete":
            del parent[key]
        elif op == "weird":
            parent[key] = draw(WEIRD)
        elif op == "rename" and isinstance(parent, dict):
            parent[key + draw(st.sampled_from(["s", "_", "x"]))] = parent.pop(key)
        elif op == "scale" and isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
            parent[key] = parent[key] * draw(st.sampled_from([0.0, 0.5, 2.0, 10.0, 1e6]))
        elif op == "negate" and isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
            parent[key] = -parent[key]
        elif op == "dup" and isinstance(parent, list):
            parent.append(copy.deepcopy(parent[key]))
    return name, doc


def _load(name, text):
    try:
        load_level_text(text, SOURCES[name])
    except LevelError as exc:
        assert exc.errors and all(isinstance(e, str) and e for e in exc.errors)
        assert str(exc) == "\n".join(exc.errors)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated_doc())
def test_mutated_documents_load_or_raise_level_error(case):
    name, doc = case
    # dumps writes every type the mutations produce; a TypeError is a bug of the writer
    # (pytest.skip here would have skipped the whole test at the first such example).
    _load(name, dumps(doc))


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(sorted(TEXTS)), st.floats(0.0, 1.0), st.binary(max_size=4), st.booleans())
def test_truncated_or_noisy_text(name, frac, noise, insert):
    text = TEXTS[name]
    cut = int(len(text) * frac)
    if insert:
        text = text[:cut] + noise.decode("latin-1") + text[cut:]
    else:
        text = text[:cut]
    _load(name, text)

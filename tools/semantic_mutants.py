"""Semantic mutants for tools/mutation.py: the one-line bugs a developer makes while editing.

The operator mutants (``+`` -> ``-``, ``<`` -> ``<=``, a constant nudged) change how an
expression computes; these change *what* it computes with, the way real edits go wrong:

``swap-names``
    the two names (or attributes) an asymmetric operator combines, swapped:
    ``hi - lo`` -> ``lo - hi``, ``t < t_end`` -> ``t_end < t`` (two names one operator
    combines have the same type; commutative operators are left out, their swap is
    equivalent by construction);
``wrong-name``
    one use of a local name replaced by another local of the same type: a parameter
    with the same annotation, a sibling of the same unpacking (``lo, hi = ...``), or a
    twin spelling (``box_min``/``box_max``, ``x0``/``x1``, ``i``/``j``, ``near``/``far``);
    attributes likewise (``b.box_min`` -> ``b.box_max`` where the module uses both);
``drop-operand``
    one operand of a boolean condition dropped: ``a and b`` -> ``a``, and the same for
    ``&`` / ``|`` of numpy masks (an operand that is a comparison or a negated mask);
``swap-args``
    two neighbouring arguments of a call swapped (positional, or the values of two
    keywords), except for calls that are symmetric in them (``max``, ``np.minimum``...);
``module-name``
    a name the module defines or imports replaced by another of the same module and
    kind: a top-level function by another with as many positional parameters, a
    constant by another constant, an imported name by another imported from the same
    module, and the twin functions of numpy and the builtins (``np.minimum`` /
    ``np.maximum``, ``min`` / ``max``, ``any`` / ``all``, ``floor`` / ``ceil``).

Each candidate is kept only if the mutated file still parses. Where a use has several
replacements, the two most similar names are kept (a slip of the finger or the memory
picks a near name), so no single busy line dominates a sample.
"""

from __future__ import annotations

import ast
import difflib
import re
from typing import NamedTuple

SEMANTIC_KINDS = ("swap-names", "wrong-name", "drop-operand", "swap-args", "module-name")

# Word pairs a wrong variable is made of; a name's '_'-separated part (with any digit
# suffix) equal to one side becomes the other.
_TWINS = [("lo", "hi"), ("min", "max"), ("x", "z"), ("x", "y"), ("start", "end"), ("near", "far"),
          ("i", "j"), ("a", "b"), ("inner", "outer"), ("left", "right"), ("w", "h"),
          ("width", "height"), ("src", "dst"), ("first", "last"), ("old", "new"), ("u", "v"),
          ("lower", "upper"), ("top", "bottom"), ("row", "col"), ("rows", "cols"),
          ("enter", "exit"), ("before", "after"), ("prev", "next"), ("ok", "bad"),
          ("player", "guard"), ("players", "guards"), ("suspicious", "alert"), ("sneak", "sprint"),
          ("walk", "sprint"), ("dx", "dz"), ("nx", "nz"), ("cx", "cz"), ("px", "pz")]
_TWIN = {}
for _a, _b in _TWINS:
    _TWIN.setdefault(_a, []).append(_b)
    _TWIN.setdefault(_b, []).append(_a)

# Functions whose neighbouring arguments commute (their swap cannot be a bug).
_SYMMETRIC = {"min", "max", "np.minimum", "np.maximum", "np.hypot", "math.hypot", "np.add",
              "np.multiply", "np.logical_and", "np.logical_or", "set", "frozenset", "print",
              "np.fmin", "np.fmax", "_min", "_max", "zip", "np.union1d", "np.intersect1d"}
# Twin functions of numpy and the builtins.
_FUNC_TWINS = [("min", "max"), ("any", "all"), ("minimum", "maximum"), ("floor", "ceil"),
               ("argmin", "argmax"), ("sin", "cos"), ("amin", "amax"), ("nanmin", "nanmax"),
               ("hstack", "vstack"), ("fmin", "fmax"), ("isinf", "isnan"), ("ones", "zeros"),
               ("ones_like", "zeros_like"), ("_min", "_max"), ("floor_divide", "true_divide")]
_FUNC_TWIN = {}
for _a, _b in _FUNC_TWINS:
    _FUNC_TWIN[_a], _FUNC_TWIN[_b] = _b, _a
_NONCOMMUTATIVE = (ast.Sub, ast.Div, ast.FloorDiv, ast.Mod, ast.Pow, ast.LShift, ast.RShift, ast.MatMult)
_ORDERING = (ast.Lt, ast.LtE, ast.Gt, ast.GtE)
_PART = re.compile(r"([A-Za-z]+)(\d*)$")


class Candidate(NamedTuple):
    """One semantic mutant: ``text`` at character ``offset`` (line ``line``) becomes ``new``."""

    line: int
    offset: int
    text: str
    new: str
    kind: str


def twins(name: str) -> list[str]:
    """Twin spellings of ``name``: one '_'-part swapped for its twin word, or its digit
    suffix moved by one (``box_min`` -> ``box_max``, ``x0`` -> ``x1``, ``lo1`` -> ``hi1``)."""
    parts = name.split("_")
    out = []
    for k, part in enumerate(parts):
        m = _PART.match(part)
        if not m:
            continue
        word, digits = m.groups()
        alts = [w + digits for w in _TWIN.get(word, [])]
        if digits:
            d = int(digits)
            alts += [word + str(d + 1)] + ([word + str(d - 1)] if d > 0 else [])
        out += ["_".join(parts[:k] + [a] + parts[k + 1:]) for a in alts]
    return [n for n in out if n != name]


def _simple(node) -> bool:
    return isinstance(node, (ast.Name, ast.Attribute, ast.Subscript))


def _stored(body: list) -> set[str]:
    names = set()
    for stmt in body:
        for n in ast.walk(stmt):
            if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store):
                names.add(n.id)
    return names


def _params(fn) -> dict[str, str]:
    """Parameter name -> its annotation's text ("" without one)."""
    a = fn.args
    out = {}
    for p in [*a.posonlyargs, *a.args, *a.kwonlyargs, *(x for x in (a.vararg, a.kwarg) if x)]:
        out[p.arg] = ast.unparse(p.annotation) if p.annotation is not None else ""
    return out


def _unpack_siblings(body: list) -> dict[str, set[str]]:
    """Name -> the other names bound by the same tuple target (``lo, hi = ...``)."""
    sib: dict[str, set[str]] = {}
    for stmt in body:
        for n in ast.walk(stmt):
            targets = []
            if isinstance(n, ast.Assign):
                targets = n.targets
            elif isinstance(n, (ast.For, ast.comprehension)):
                targets = [n.target]
            for t in targets:
                if isinstance(t, (ast.Tuple, ast.List)):
                    names = {e.id for e in t.elts if isinstance(e, ast.Name)}
                    for x in names:
                        sib.setdefault(x, set()).update(names - {x})
    return sib


class _Module:
    """What the module defines and imports, for the module-name kind."""

    def __init__(self, tree: ast.Module):
        self.funcs: dict[str, int] = {}        # top-level def -> positional parameter count
        self.consts: set[str] = set()          # top-level UPPER_CASE names
        self.imported: dict[str, tuple] = {}   # name -> (source module, kind of spelling)
        self.globals: set[str] = set()
        for stmt in tree.body:
            if isinstance(stmt, (ast.FunctionDef, ast.AsyncFunctionDef)):
                self.funcs[stmt.name] = len(stmt.args.posonlyargs) + len(stmt.args.args)
                self.globals.add(stmt.name)
            elif isinstance(stmt, ast.ClassDef):
                self.globals.add(stmt.name)
            elif isinstance(stmt, (ast.Assign, ast.AnnAssign)):
                for t in (stmt.targets if isinstance(stmt, ast.Assign) else [stmt.target]):
                    for n in ast.walk(t):
                        if isinstance(n, ast.Name):
                            self.globals.add(n.id)
                            if n.id.isupper() or (n.id.startswith("_") and n.id[1:].isupper()):
                                self.consts.add(n.id)
            elif isinstance(stmt, ast.ImportFrom):
                src = "." * stmt.level + (stmt.module or "")
                for a in stmt.names:
                    name = a.asname or a.name
                    self.imported[name] = (src, _spelling(name))
                    self.globals.add(name)
        self.attrs = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}

    def replacements(self, name: str, inside: str) -> list[str]:
        """Other names of the same module and kind as ``name`` (not the def it is used in)."""
        if name in _FUNC_TWIN and name not in self.globals:
            return [_FUNC_TWIN[name]]
        if name in self.funcs:
            pool = [f for f, k in self.funcs.items() if k == self.funcs[name]]
        elif name in self.consts:
            pool = list(self.consts)
        elif name in self.imported:
            pool = [n for n, v in self.imported.items() if v == self.imported[name]]
        else:
            return []
        return [p for p in pool if p not in (name, inside)]


def _spelling(name: str) -> str:
    bare = name.lstrip("_")
    return "const" if bare.isupper() else "class" if bare[:1].isupper() else "lower"


def semantic_candidates(src: str, skip_lines: set[int] = frozenset()) -> list[Candidate]:
    """Every semantic mutant of the Python source ``src`` (lines in ``skip_lines``, the
    docstrings, are left alone), in source order."""
    tree = ast.parse(src)
    lines = src.splitlines(keepends=True)
    starts = [0]
    for ln in lines:
        starts.append(starts[-1] + len(ln))

    def pos(lineno: int, col: int) -> int:
        raw = lines[lineno - 1].encode()
        return starts[lineno - 1] + len(raw[:col].decode())

    def span(a, b=None) -> tuple[int, str] | None:
        b = b or a
        if a.lineno != b.end_lineno or a.lineno in skip_lines:
            return None
        lo, hi = pos(a.lineno, a.col_offset), pos(b.end_lineno, b.end_col_offset)
        return lo, src[lo:hi]

    out: list[Candidate] = []
    seen: set[tuple[int, str]] = set()

    def add(node_a, node_b, new: str, kind: str) -> None:
        s = span(node_a, node_b)
        if s is None or s[1] == new or (s[0], new) in seen:
            return
        off, text = s
        try:
            ast.parse(src[:off] + new + src[off + len(text):])
        except SyntaxError:
            return
        seen.add((off, new))
        out.append(Candidate(node_a.lineno, off, text, new, kind))

    def text(node) -> str | None:
        s = span(node)
        return s[1] if s else None

    def wrap(node) -> str:
        t = text(node) or ast.unparse(node)
        return t if isinstance(node, (ast.Name, ast.Attribute, ast.Call, ast.Subscript, ast.Constant)) \
            else f"({t})"

    mod = _Module(tree)
    scopes = [(tree, "", set(mod.globals), {}, {})]
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            params = _params(fn)
            body = fn.body if isinstance(fn.body, list) else [fn.body]
            scopes.append((fn, getattr(fn, "name", ""), set(params) | _stored(body), params,
                           _unpack_siblings(body)))

    # Innermost scope of each name node (scopes nest; the latest-starting one wins).
    owner: dict[int, tuple] = {}
    for sc in scopes:
        for n in ast.walk(sc[0]):
            if isinstance(n, (ast.Name, ast.Attribute)):
                prev = owner.get(id(n))
                if prev is None or getattr(sc[0], "lineno", 0) >= getattr(prev[0], "lineno", 0):
                    owner[id(n)] = sc

    def closest(name: str, pool) -> list[str]:
        pool = sorted(n for n in set(pool) - {name} if n != "_")
        return difflib.get_close_matches(name, pool, n=2, cutoff=0.0)

    for node in ast.walk(tree):
        if isinstance(node, ast.BinOp) and isinstance(node.op, _NONCOMMUTATIVE) \
                and _simple(node.left) and _simple(node.right):
            lt, rt = text(node.left), text(node.right)
            if lt and rt and lt != rt:
                add(node, node, f"{rt}{text(node)[len(lt):len(text(node)) - len(rt)]}{lt}", "swap-names")
        elif isinstance(node, ast.Compare) and len(node.ops) == 1 and isinstance(node.ops[0], _ORDERING) \
                and _simple(node.left) and _simple(node.comparators[0]):
            lt, rt, whole = text(node.left), text(node.comparators[0]), text(node)
            if lt and rt and whole and lt != rt:
                add(node, node, f"{rt}{whole[len(lt):len(whole) - len(rt)]}{lt}", "swap-names")

        if isinstance(node, ast.BoolOp):
            for k in range(len(node.values)):
                rest = node.values[:k] + node.values[k + 1:]
                keep = rest[0] if len(rest) == 1 else ast.BoolOp(node.op, rest)
                add(node, node, wrap(keep) if len(rest) == 1 else ast.unparse(keep), "drop-operand")
        elif isinstance(node, ast.BinOp) and isinstance(node.op, (ast.BitAnd, ast.BitOr)) and any(
                isinstance(v, ast.Compare) or (isinstance(v, ast.UnaryOp) and isinstance(v.op, ast.Invert))
                for v in (node.left, node.right)):
            for keep in (node.left, node.right):
                add(node, node, wrap(keep), "drop-operand")

        if isinstance(node, ast.Call):
            fname = ast.unparse(node.func)
            if fname not in _SYMMETRIC:
                args = [a for a in node.args if not isinstance(a, ast.Starred)]
                for a, b in zip(args, args[1:]):
                    ta, tb, whole = text(a), text(b), span(a, b)
                    if ta and tb and whole and ta != tb:
                        add(a, b, tb + whole[1][len(ta):len(whole[1]) - len(tb)] + ta, "swap-args")
                kws = [k for k in node.keywords if k.arg is not None]
                for a, b in zip(kws, kws[1:]):
                    ta, tb, whole = text(a.value), text(b.value), span(a.value, b.value)
                    if ta and tb and whole and ta != tb:
                        add(a.value, b.value, tb + whole[1][len(ta):len(whole[1]) - len(tb)] + ta,
                            "swap-args")

        if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Load) and node.id not in ("self", "_"):
            sc = owner.get(id(node), scopes[0])
            _, fname, local, params, sib = sc
            if sc[0] is not tree and node.id in local:
                pool = set(twins(node.id)) | sib.get(node.id, set())
                ann = params.get(node.id)
                if ann:
                    pool |= {p for p, a in params.items() if a == ann}
                for new in closest(node.id, pool & local - {fname}):
                    add(node, node, new, "wrong-name")
            elif node.id not in local or sc[0] is tree:
                for new in closest(node.id, mod.replacements(node.id, fname)):
                    add(node, node, new, "module-name")
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Load):
            base = text(node.value)
            if base in ("np", "math", "numpy"):
                alt = _FUNC_TWIN.get(node.attr)
                if alt:
                    add(node, node, f"{text(node)[:-len(node.attr)]}{alt}", "module-name")
            else:
                for new in closest(node.attr, set(twins(node.attr)) & mod.attrs):
                    t = text(node)
                    if t and t.endswith(node.attr):
                        add(node, node, t[:-len(node.attr)] + new, "wrong-name")
    out.sort(key=lambda c: (c.offset, c.kind, c.new))
    return out

"""``umbra bench``: run the speed-against-error sweeps and write the report.

Each sweep is a script in ``bench/`` that exposes ``run(quick, progress) -> dict``::

    {"title": str,
     "tables": [{"name": str, "columns": [...], "rows": [[...], ...]}, ...],
     "curves": [{"method": str, "points": [(time, error), ...], "default": (t, e) or None,
                 "labels": [str, ...] (optional, one per point)}, ...],
     "x_label": str, "y_label": str (optional), "notes": str (markdown, optional),
     ...anything else JSON can hold (raw numbers)}

and :func:`run_sweeps` calls them; a script without ``run()`` is wrapped: its ``main()``
runs with a small argument list and its printed output goes into the report verbatim,
marked as such. :func:`write_report` writes ``report.md`` (the tables), one PNG plot per
sweep with curves (error against time, a curve per method, the default marked) and
``results.json`` (every number, the machine, the GL renderer, versions, date).
:func:`write_docs` writes ``docs/benchmarks.md`` from the same results plus the
hand-written findings in ``docs/bench_notes/<sweep>.md``, copied verbatim under each
sweep's section (``_intro.md`` under the page's header), so regenerating never loses
them.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
import math
import os
import platform
import subprocess
import sys
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

SWEEPS = {
    # name: (script, argv of a wrapped main() with --quick, argv of a wrapped main() without)
    "ao": ("ao.py", ["--size", "320x180", "--levels", "warehouse", "--runs", "3",
                     "--rays", "16", "--stride", "8", "--no-frame", "--plot", os.devnull],
           ["--size", "480x270", "--runs", "5", "--plot", os.devnull]),
    "volumetric": ("volumetric.py", ["--size", "240x135", "--repeats", "3", "--quick"],
                   ["--plot", os.devnull]),
    "exposure": ("exposure.py", ["--quick"], []),
    "frame": ("frame.py", ["presets", "--runs", "3", "--size", "320x180", "--moving", "4"],
              ["presets", "--runs", "3", "--moving", "8"]),
    "sim": ("sim.py", ["--quick"], []),
    "cone": ("cone.py", ["--rays", "20000", "--points", "2000", "--baseline", "300"], []),
    "stability": ("stability.py", [], []),
}
"""The sweeps of ``umbra bench all``, in report order."""

NOTES_DIR = ROOT / "docs" / "bench_notes"

AXES = {"sim": ("worlds per batch B", "world-ticks per second")}
"""Plot axis labels of a sweep whose result does not name them (x_label / y_label)."""


def load_module(name: str):
    """Import ``bench/<script>`` of sweep ``name`` (bench/ is not a package)."""
    script = ROOT / "bench" / SWEEPS[name][0]
    if not script.is_file():
        raise FileNotFoundError(f"{script} not found (umbra bench needs a source checkout)")
    spec = importlib.util.spec_from_file_location(f"umbra_bench_{name}", script)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def parse_printed(text: str):
    """Markdown tables printed by a script -> (tables, other lines). A table is named by
    the last heading or text line printed before it."""
    tables, other, name = [], [], ""
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        ln = lines[i].strip()
        nxt = lines[i + 1].strip() if i + 1 < len(lines) else ""
        if ln.startswith("|") and nxt.startswith("|") and set(nxt) <= set("|-: "):
            cols = [c.strip() for c in ln.strip("|").split("|")]
            rows = []
            i += 2
            while i < len(lines) and lines[i].strip().startswith("|"):
                rows.append([c.strip() for c in lines[i].strip().strip("|").split("|")])
                i += 1
            label = name or f"table {len(tables) + 1}"
            same = sum(t["name"].split(" (")[0] == label for t in tables)
            tables.append({"name": label + (f" ({same + 1})" if same else ""), "columns": cols,
                           "rows": rows})
            continue
        if ln:
            name = ln.lstrip("#").strip()
            other.append(lines[i])
        i += 1
    return tables, other


def frame_curves(tables) -> list:
    """Error against time of the presets, from bench/frame.py's two printed tables (time per
    pass with "total ms", errors with "moving MAE"): one point per preset, per level."""
    curves = []
    times = [t for t in tables if "total ms" in t["columns"]]
    errs = [t for t in tables if "moving MAE" in t["columns"]]
    for tt, te in zip(times, errs):
        ti, ei = tt["columns"].index("total ms"), te["columns"].index("moving MAE")
        tot = {r[0]: r[ti] for r in tt["rows"]}
        pts, labels = [], []
        for r in te["rows"]:
            try:
                pts.append((float(tot[r[0]]), float(r[ei])))
                labels.append(r[0])
            except (KeyError, ValueError):
                continue
        if pts:
            default = next((p for p, lab in zip(pts, labels) if lab == "medium"), None)
            order = sorted(range(len(pts)), key=lambda k: pts[k][0])   # a curve along time
            pts, labels = [pts[k] for k in order], [labels[k] for k in order]
            curves.append({"method": f"presets, {tt['name']}", "points": pts,
                           "labels": labels, "default": default})
    return curves


def _wrapped(mod, name: str, quick: bool) -> dict:
    """A script without ``run()``: its ``main()`` output, tables parsed, the rest verbatim."""
    argv = SWEEPS[name][1] if quick else SWEEPS[name][2]
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        mod.main(argv)
    tables, other = parse_printed(buf.getvalue())
    notes = (f"(`bench/{SWEEPS[name][0]}` has no `run()` yet: these tables are parsed from "
             f"the output of `python bench/{SWEEPS[name][0]} {' '.join(argv)}`.)")
    other = [ln for ln in other if not ln.lstrip().startswith("#")]   # headings name tables
    if other:
        notes += "\n\n```\n" + "\n".join(other) + "\n```"
    curves = frame_curves(tables) if name == "frame" else []
    title = (mod.__doc__ or name).strip().splitlines()[0].rstrip(".").replace("``", "")
    return {"title": title, "tables": tables, "curves": curves, "notes": notes, "wrapped": True,
            "printed": buf.getvalue(), "x_label": "frame time (ms, total of the passes)",
            "y_label": "MAE of final (0-255) against the converged reference, moving"}


def run_sweep(name: str, quick: bool, progress=None) -> dict:
    """Run one sweep; failures become a result with ``error`` (the report says so)."""
    t0 = time.perf_counter()
    try:
        mod = load_module(name)
        if hasattr(mod, "run"):
            res = mod.run(quick=quick, progress=progress)
        else:
            res = _wrapped(mod, name, quick)
    except Exception as exc:   # one broken sweep must not lose the others
        res = {"title": name, "tables": [], "curves": [],
               "error": f"{type(exc).__name__}: {exc}",
               "traceback": traceback.format_exc(limit=6)}
    res["seconds"] = round(time.perf_counter() - t0, 2)
    res["date"] = time.strftime("%Y-%m-%d %H:%M:%S %Z")
    res.setdefault("title", name)
    return res


def gl_renderer() -> str:
    try:
        from umbra.engine.gl.context import create_headless

        ctx = create_headless()
        info = f"{ctx.info.get('GL_RENDERER', '?')} (OpenGL {ctx.info.get('GL_VERSION', '?')})"
        ctx.release()
        return info
    except Exception as exc:
        return f"none ({type(exc).__name__}: {exc})"


def machine_info() -> dict:
    """Where and with what the numbers were measured."""
    def ver(mod):
        try:
            return __import__(mod).__version__
        except Exception:
            return None

    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                                capture_output=True, text=True, timeout=5).stdout.strip() or None
    except Exception:
        commit = None
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        load = os.getloadavg()
    except OSError:
        load = None
    from umbra.cli import version

    return {"date": time.strftime("%Y-%m-%d %H:%M:%S %Z"), "host": platform.node(),
            "platform": platform.platform(), "cpu": cpu, "cores": os.cpu_count(),
            "load_average": load, "python": platform.python_version(),
            "numpy": ver("numpy"), "scipy": ver("scipy"), "moderngl": ver("moderngl"),
            "matplotlib": ver("matplotlib"), "umbra": version(), "commit": commit,
            "gl_renderer": gl_renderer()}


def run_sweeps(names, quick: bool, progress=None) -> dict:
    """``{"machine": ..., "quick": ..., "sweeps": {name: result}}``."""
    out = {"machine": machine_info(), "quick": bool(quick), "sweeps": {}}
    for i, name in enumerate(names):
        def prog(done, total, label, _i=i):
            if progress:
                progress(_i + done / max(total, 1), len(names), label)
        if progress:
            progress(i, len(names), f"{name}: starting")
        out["sweeps"][name] = run_sweep(name, quick, prog)
        if progress:
            progress(i + 1, len(names), f"{name}: done")
    return out


# -- writing ----------------------------------------------------------------------------
def _cell(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v).replace("|", "\\|")


def markdown_table(t: dict) -> str:
    lines = ["| " + " | ".join(_cell(c) for c in t["columns"]) + " |",
             "|" + "---|" * len(t["columns"])]
    lines += ["| " + " | ".join(_cell(c) for c in r) + " |" for r in t["rows"]]
    return "\n".join(lines)


def plot_sweep(res: dict, path: Path, name: str = "") -> bool:
    """Error against time, a curve per method, the default marked; False if no curves."""
    curves = [c for c in res.get("curves", []) if c.get("points")]
    if not curves:
        return False
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.8), dpi=110)
    positive = all(x > 0 and y > 0 for c in curves for x, y in c["points"])
    colours = plt.cm.tab20.colors if len(curves) > 10 else plt.cm.tab10.colors
    for k, c in enumerate(curves):
        xs, ys = zip(*c["points"])
        line, = ax.plot(xs, ys, marker="o", ms=3.5, lw=1.1, label=c["method"],
                        color=colours[k % len(colours)])
        for x, y, lab in zip(xs, ys, c.get("labels") or []):
            ax.annotate(lab, (x, y), fontsize=6, xytext=(2, 2), textcoords="offset points")
        if c.get("default"):
            ax.plot(*c["default"], marker="*", ms=14, color=line.get_color(), mec="k",
                    ls="none")
            ax.annotate("default", c["default"], fontsize=7, xytext=(6, -10),
                        textcoords="offset points")
    xs_all = [x for c in curves for x, _ in c["points"]]
    ys_all = [y for c in curves for _, y in c["points"]]
    if all(x > 0 for x in xs_all):
        ax.set_xscale("log")
    if positive:
        ax.set_yscale("log")
    elif all(y >= 0 for y in ys_all) and any(y > 0 for y in ys_all):
        # An exact 0 (a variant that matches its reference): log above the smallest error.
        ax.set_yscale("symlog", linthresh=min(y for y in ys_all if y > 0))
    xl, yl = AXES.get(name, ("time (ms)", "error"))
    ax.set_xlabel(res.get("x_label", xl))
    ax.set_ylabel(res.get("y_label", yl))
    ax.set_title(res.get("title", ""), fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6, ncol=2 if len(curves) > 6 else 1)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return True


def machine_line(m: dict) -> str:
    load = m.get("load_average")
    load = f", load average {load[0]:.2f} at the end" if load else ""
    return (f"Measured on {m['cpu']} ({m['cores']} cores{load}), {m['platform']}; GL: "
            f"{m['gl_renderer']}; Python {m['python']}, numpy {m['numpy']}, moderngl "
            f"{m['moderngl']}; umbra {m['umbra']} at commit {m['commit']} (last run "
            f"{m['date']}; each section says when it was measured).")


def section(name: str, res: dict, image: str | None, quick: bool, notes_dir: Path | None) -> str:
    cmd = f"umbra bench {name}" + (" --quick" if quick else "")
    out = [f"## {res.get('title', name)}", ""]
    if res.get("error"):
        out += [f"Command: `{cmd}`", "", f"**This sweep failed:** `{res['error']}`", ""]
    for t in res.get("tables", []):
        out += [f"Command: `{cmd}` -- {t['name']}", "", markdown_table(t), ""]
    if image:
        out += [f"![{res.get('title', name)}]({image})", ""]
    if res.get("notes"):
        if not res.get("tables"):
            out += [f"Command: `{cmd}`", ""]
        out += [res["notes"], ""]
    when = f", measured {res['date']}" if res.get("date") else ""
    out.append(f"({res.get('seconds', 0):g} s{when}.)")
    out.append("")
    if notes_dir is not None:
        note = notes_dir / f"{name}.md"
        if note.is_file():
            # Headings one level down, so the notes nest under this sweep's section.
            body = "\n".join("#" + ln if ln.startswith("#") else ln
                              for ln in note.read_text("utf-8").strip().splitlines())
            shown = note.relative_to(ROOT) if note.is_relative_to(ROOT) else note.name
            out += [f"### Findings (`{shown}`)", "", body, ""]
    return "\n".join(out)


def render_markdown(results: dict, images: dict, title: str, notes_dir: Path | None,
                    intro: str = "") -> str:
    m = results["machine"]
    parts = [f"# {title}", "", intro.strip(), "", machine_line(m), "",
             "Runs " + ("quick sweeps (`--quick`: small sizes, few rounds)" if results["quick"]
                        else "the full sweeps") + "; every table names the command that "
             "reproduces it. Timings vary with the machine's load; errors do not.", ""]
    for name, res in results["sweeps"].items():
        parts.append(section(name, res, images.get(name), results["quick"], notes_dir))
    return "\n".join(p for p in parts if p is not None).rstrip() + "\n"


def _json_default(o):
    try:
        import numpy as np

        if isinstance(o, np.ndarray):
            return o.tolist()
        if isinstance(o, np.generic):
            return o.item()
    except ImportError:
        pass
    if isinstance(o, (set, tuple)):
        return list(o)
    return str(o)


def _finite(o):
    """JSON has no NaN/Inf: write them as strings."""
    if isinstance(o, float) and not math.isfinite(o):
        return str(o)
    if isinstance(o, dict):
        return {str(k): _finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite(v) for v in o]
    return o


def write_report(results: dict, out_dir: Path, notes_dir: Path | None = NOTES_DIR) -> dict:
    """Write ``report.md``, ``<sweep>.png`` and ``results.json`` into ``out_dir``.

    Returns ``{"report": path, "json": path, "plots": {sweep: path}}``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    plots = {}
    for name, res in results["sweeps"].items():
        p = out_dir / f"{name}.png"
        if plot_sweep(res, p, name):
            plots[name] = p
    md = render_markdown(results, {k: v.name for k, v in plots.items()},
                         "Umbra benchmark report", notes_dir)
    (out_dir / "report.md").write_text(md, "utf-8")
    data = json.loads(json.dumps(results, default=_json_default))
    (out_dir / "results.json").write_text(json.dumps(_finite(data), indent=1,
                                                     allow_nan=False), "utf-8")
    return {"report": out_dir / "report.md", "json": out_dir / "results.json", "plots": plots}


DOCS_INTRO = """
Speed against error for every approximation the renderer and the game make, each
against its reference and its baseline measured in the same run. **This file is
generated** by `umbra bench all --out docs/bench --docs docs/benchmarks.md` (plots in
`docs/bench/`);
do not edit it by hand: hand-written findings live in `docs/bench_notes/<sweep>.md` and
are copied under their sweep's section ("Findings") on every regeneration. Raw numbers:
`docs/bench/results.json`.
"""


def docs_markdown(results: dict, docs_path: Path, plot_dir: Path,
                  notes_dir: Path | None = NOTES_DIR) -> str:
    """The text :func:`write_docs` writes to ``docs_path`` (plots linked from ``plot_dir``,
    relative to ``docs_path``'s folder), without writing it."""
    docs_path = Path(docs_path)
    images = {}
    for name in results["sweeps"]:
        p = Path(plot_dir) / f"{name}.png"
        if p.is_file():
            images[name] = os.path.relpath(p, docs_path.parent)
    intro = DOCS_INTRO
    if notes_dir is not None and (Path(notes_dir) / "_intro.md").is_file():
        intro += "\n" + (Path(notes_dir) / "_intro.md").read_text("utf-8").strip() + "\n"
    return render_markdown(results, images, "Benchmarks", notes_dir, intro)


def write_docs(results: dict, docs_path: Path, plot_dir: Path,
               notes_dir: Path | None = NOTES_DIR) -> Path:
    """Write the generated ``docs/benchmarks.md``; plots are linked from ``plot_dir``."""
    docs_path = Path(docs_path)
    docs_path.write_text(docs_markdown(results, docs_path, plot_dir, notes_dir), "utf-8")
    return docs_path


def notes_from_docs(text: str, results: dict) -> dict:
    """The findings of each sweep as they stand in a generated page's ``text``, in the
    form of ``docs/bench_notes/<sweep>.md`` (headings one level up again): what to write
    back into the notes after ``docs/benchmarks.md`` was edited by hand, so that the next
    regeneration keeps the edit. A sweep's findings run from its ``### Findings`` heading
    to the next sweep's section heading."""
    lines = text.splitlines()
    titles = [f"## {res.get('title', name)}" for name, res in results["sweeps"].items()]
    starts = [lines.index(t) if t in lines else None for t in titles]
    out = {}
    for k, name in enumerate(results["sweeps"]):
        if starts[k] is None:
            continue
        ends = [s for s in starts[k + 1:] if s is not None] + [len(lines)]
        head = f"### Findings (`docs/bench_notes/{name}.md`)"
        try:
            i = lines.index(head, starts[k], ends[0])
        except ValueError:
            continue
        body = [ln[1:] if ln.startswith("##") else ln for ln in lines[i + 1:ends[0]]]
        out[name] = "\n".join(body).strip() + "\n"
    return out


def main(argv=None) -> int:
    """``python bench/report.py --notes-from docs/benchmarks.md``: write each sweep's
    findings as they stand on that page back into ``docs/bench_notes/`` (after a hand edit
    of the page, for instance by merged branches), then say which notes changed."""
    import argparse

    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("--notes-from", type=Path, required=True, metavar="PAGE")
    ap.add_argument("--results", type=Path, default=ROOT / "docs" / "bench" / "results.json")
    args = ap.parse_args(argv)
    results = json.loads(args.results.read_text("utf-8"))
    for name, body in notes_from_docs(args.notes_from.read_text("utf-8"), results).items():
        path = NOTES_DIR / f"{name}.md"
        old = path.read_text("utf-8") if path.is_file() else ""
        if old.strip() != body.strip():
            path.write_text(body, "utf-8")
            print(f"{path.relative_to(ROOT)}: {len(old.splitlines())} -> {len(body.splitlines())} lines")
    return 0


if __name__ == "__main__":
    sys.exit(main())

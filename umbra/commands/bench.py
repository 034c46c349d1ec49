"""``umbra bench [SWEEP...] [--out DIR] [--quick] [--docs FILE]``: the speed-against-error report.

Runs the sweeps of ``bench/`` (see ``bench/report.py``) with a progress bar and writes
``DIR/report.md`` (the tables), one PNG plot per sweep (error against time, a curve per
method, the default marked) and ``DIR/results.json`` (every number, the machine, the GL
renderer, versions, date). ``--docs docs/benchmarks.md`` also regenerates that page,
with the hand-written findings of ``docs/bench_notes/``. Needs a source checkout (the
sweeps live in ``bench/``) and OpenGL for the render sweeps; ``exposure`` and ``sim``
run without a GPU (the exposure sweep then skips its GPU probe rows).

::

    umbra bench all --quick --out /tmp/bench          # under 2 minutes on llvmpipe
    umbra bench ao volumetric --out bench-out
    umbra bench all --out docs/bench --docs docs/benchmarks.md
    umbra bench --reuse --out docs/bench --docs docs/benchmarks.md   # notes edited: no rerun
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from umbra.cli import UserError

SWEEP_NAMES = ("ao", "volumetric", "exposure", "frame", "sim", "cone", "stability")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "bench", help="run the speed-against-error sweeps, write report.md, plots, results.json",
        description="Run the benchmark sweeps (each against its reference and baseline in "
                    "the same run) and write DIR/report.md, DIR/<sweep>.png and "
                    "DIR/results.json.")
    p.add_argument("sweeps", nargs="*", metavar="SWEEP", default=["all"],
                   help=f"any of {', '.join(SWEEP_NAMES)}, or all (default: all)")
    p.add_argument("--out", "-o", type=Path, default=Path("bench-report"), metavar="DIR",
                   help="folder for report.md, the plots and results.json (created)")
    p.add_argument("--quick", action="store_true",
                   help="small sizes and few rounds (under 2 minutes on llvmpipe)")
    p.add_argument("--docs", type=Path, default=None, metavar="FILE",
                   help="also write the generated docs page (docs/benchmarks.md) linking "
                        "the plots in --out")
    p.add_argument("--merge", action="store_true",
                   help="keep the other sweeps of --out's results.json and replace only the "
                        "ones run now")
    p.add_argument("--reuse", action="store_true",
                   help="run nothing: rewrite report.md, the plots and --docs from "
                        "--out's results.json (after editing docs/bench_notes/)")
    p.set_defaults(func=cmd_bench)


def sweep_list(names) -> list[str]:
    out = []
    for n in names:
        if n == "all":
            out += [s for s in SWEEP_NAMES if s not in out]
        elif n in SWEEP_NAMES:
            if n not in out:
                out.append(n)
        else:
            import difflib

            close = difflib.get_close_matches(n, SWEEP_NAMES + ("all",), n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise UserError(f"unknown sweep {n!r}: choose from {', '.join(SWEEP_NAMES)}, "
                            f"all{hint}")
    return out


class ProgressBar:
    """One line on stderr, redrawn in place on a terminal, one line per sweep otherwise."""

    def __init__(self, stream=None, width: int = 30):
        self.stream = stream or sys.stderr
        self.width = width
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.perf_counter()
        self.last_label = None

    def __call__(self, done: float, total: int, label: str) -> None:
        frac = min(max(done / max(total, 1), 0.0), 1.0)
        n = int(round(frac * self.width))
        line = (f"[{'#' * n}{'.' * (self.width - n)}] {100 * frac:3.0f}% "
                f"{time.perf_counter() - self.t0:5.0f} s  {label}")
        if self.tty:
            self.stream.write("\r" + line[:120].ljust(120))
            self.stream.flush()
        elif label.endswith(("done", "starting")) and label != self.last_label:
            self.stream.write(line + "\n")
            self.stream.flush()
        self.last_label = label

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


def cmd_bench(args) -> int:
    names = sweep_list(args.sweeps)
    if args.out.exists() and not args.out.is_dir():
        raise UserError(f"--out must be a folder, got a file: {args.out}")
    if args.docs is not None and (args.docs.suffix != ".md" or not args.docs.parent.is_dir()):
        raise UserError(f"--docs must be a .md file in an existing folder, got {args.docs}")
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"cannot create --out {args.out}: {exc.strerror or exc}") from None
    root = Path(__file__).resolve().parent.parent.parent
    if not (root / "bench" / "report.py").is_file():
        raise UserError("umbra bench needs a source checkout: bench/ is not beside umbra/")
    sys.path.insert(0, str(root / "bench"))
    try:
        import report
    finally:
        sys.path.pop(0)
    if args.reuse:
        import json

        src = args.out / "results.json"
        try:
            results = json.loads(src.read_text("utf-8"))
        except (OSError, ValueError) as exc:
            raise UserError(f"--reuse: cannot read {src}: {exc}") from None
        if args.sweeps != ["all"]:
            results["sweeps"] = {k: v for k, v in results["sweeps"].items() if k in names}
    else:
        bar = ProgressBar()
        try:
            results = report.run_sweeps(names, args.quick, bar)
        finally:
            bar.close()
        if args.merge and (args.out / "results.json").is_file():
            import json

            old = json.loads((args.out / "results.json").read_text("utf-8"))
            if old.get("quick") != results["quick"]:
                raise UserError("--merge: results.json holds "
                                f"{'quick' if old.get('quick') else 'full'} sweeps; run "
                                f"with{'' if old.get('quick') else 'out'} --quick to merge")
            merged = dict(old.get("sweeps", {}))
            merged.update(results["sweeps"])
            results["sweeps"] = {k: merged[k] for k in
                                 [s for s in SWEEP_NAMES if s in merged] +
                                 [s for s in merged if s not in SWEEP_NAMES]}
    paths = report.write_report(results, args.out)
    if args.docs is not None:
        report.write_docs(results, args.docs, args.out)
    failed = [n for n, r in results["sweeps"].items() if r.get("error")]
    for n, r in results["sweeps"].items():
        state = f"FAILED: {r['error']}" if r.get("error") else \
            ("wrapped (no run())" if r.get("wrapped") else "ok")
        print(f"{n:<11} {r.get('seconds', 0):7.1f} s  {state}")
    print(f"{paths['report']}, {paths['json']}, {len(paths['plots'])} plots"
          + (f"; {args.docs}" if args.docs else ""))
    return 1 if failed else 0

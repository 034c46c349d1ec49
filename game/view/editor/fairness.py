"""``level check --beatable`` of the editor's unsaved state, in a background process.

The current text is written beside the level file (so its meshes resolve as they will
when saved; the system's temporary folder when that folder is read-only) and a spawned
process runs :func:`umbra.game.sim.fairness.fairness` on it -- the very function behind
``umbra level check --beatable`` -- reporting each policy as it starts, then the four
results and the planner's route (its seed-0 plan replayed step by step).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue as _queue
import tempfile
from pathlib import Path

from umbra.game.sim.fairness import RULES


def _scratch(text: str, path: Path) -> Path:
    for folder in (path.parent, Path(tempfile.gettempdir())):
        try:
            fd, name = tempfile.mkstemp(prefix=f".{path.stem}.fairness-", suffix=".toml",
                                        dir=folder)
        except OSError:
            continue
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        return Path(name)
    raise OSError("no writable folder for the fairness check")


def planner_route(level_path, seed: int = 0):
    """(N, 2) floor positions of the planner's seed-``seed`` plan, and whether it escapes."""
    import numpy as np

    from umbra.game.agents.planner import plan_escape
    from umbra.game.sim.episodes import load_arena
    from umbra.game.world import Inputs, new_world, step
    from umbra.game.world.state import DT

    arena = load_arena(level_path)
    plan = plan_escape(arena, seed=seed)
    w = new_world(arena, seed=seed)
    pts = [np.array(w.player_pos, float)]
    for row in plan.inputs:
        w = step(w, Inputs.from_array(row), DT)
        pts.append(np.array(w.player_pos, float))
    return np.array(pts), plan.won


def _child(text: str, path: str, seeds: int, seconds: float, out) -> None:
    scratch = None
    try:
        from umbra.game.sim.fairness import fairness

        scratch = _scratch(text, Path(path))
        f = fairness(scratch, seeds=range(seeds), episode_seconds=seconds,
                     progress=lambda policy: out.put(("progress", policy)))
        out.put(("progress", "route"))
        route, won = planner_route(scratch)
        out.put(("done", {"line": f.line(), "failures": list(f.failures), "fair": f.fair,
                          "beatable": f.beatable, "route": route.tolist(), "route_won": won,
                          "counts": {"planner": f.planner_escaped, "rush": f.rush_caught,
                                     "idle": f.idle_caught, "random": f.random_escaped},
                          "episodes": f.episodes}))
    except Exception as exc:   # reported in the editor in one line
        out.put(("error", f"fairness check failed: {type(exc).__name__}: {exc}"))
    finally:
        if scratch is not None:
            scratch.unlink(missing_ok=True)


class FairnessCheck:
    """One running (or finished) check. :meth:`poll` each frame."""

    STAGES = RULES + ("route",)

    def __init__(self, text: str, path, seeds: int = 20, seconds: float = 120.0):
        ctx = mp.get_context("spawn")   # no GL context or threads forked into the child
        self.queue = ctx.Queue()
        self.proc = ctx.Process(target=_child, args=(text, str(path), seeds, seconds, self.queue),
                                daemon=True)
        self.proc.start()
        self.stage = None
        self.stages: list[str] = []
        self.result = None
        self.error = None

    @property
    def progress(self) -> float:
        """0..1: the stages started (four policies, then the route)."""
        if self.result is not None:
            return 1.0
        return 0.0 if self.stage is None else self.STAGES.index(self.stage) / len(self.STAGES)

    @property
    def running(self) -> bool:
        return self.result is None and self.error is None

    def poll(self) -> None:
        while True:
            try:
                kind, value = self.queue.get_nowait()
            except _queue.Empty:
                break
            if kind == "progress":
                self.stage = value
                self.stages.append(value)
            elif kind == "done":
                self.result = value
            else:
                self.error = value
        if self.running and not self.proc.is_alive() and self.queue.empty():
            self.error = self.error or f"fairness check process ended (exit code {self.proc.exitcode})"

    def wait(self, timeout: float = 600.0) -> None:
        import time

        end = time.monotonic() + timeout
        while self.running and time.monotonic() < end:
            self.poll()
            time.sleep(0.05)

    def cancel(self) -> None:
        if self.proc.is_alive():
            self.proc.terminate()
            self.proc.join(2.0)

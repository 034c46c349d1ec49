"""Where one frame of the play loop goes: wall and main-thread CPU time per part.

:class:`FrameParts` is started at the top of a frame and marked after each part
(events, step, camera, scene, render, window pass, HUD paint, HUD to screen, flip,
adaptive controller); :meth:`FrameParts.entry` is what ``umbra play --log`` records per
frame as ``parts_ms``. The wall clock always; with ``UMBRA_PLAY_PARTS=cpu`` (or ``sync``)
also the main thread's CPU time (``time.thread_time``, which leaves out llvmpipe's
rasteriser threads and waiting; off by default: reading it is a system call, about
2 us here, more while the rasteriser threads run).

OpenGL calls only queue work; llvmpipe rasterises it on its own threads and the main
thread waits wherever a call needs the result, mostly inside the flip. So by default a
part's wall time is what the main thread spent in it, and the frame's rasterisation
shows up in whichever part happened to wait for it. With ``UMBRA_PLAY_PARTS=sync`` the
context is finished after each part that draws, so each one's wall time includes
its own rasterisation (the passes then no longer overlap the Python of the next ones, so
the frame's own time changes too). Plain Python, no GL import: the session passes its
context's ``finish``.
"""

from __future__ import annotations

import os
import time

PARTS_ENV = "UMBRA_PLAY_PARTS"
"""``wall`` (default), ``cpu`` (the main thread's CPU time too) or ``sync`` (``cpu``, and
the GL context finished after each drawing part; see the module's text)."""
PARTS_MODES = ("wall", "cpu", "sync")


def parts_mode() -> str:
    """The timing ``UMBRA_PLAY_PARTS`` asks for (an unknown value counts as ``wall``)."""
    mode = os.environ.get(PARTS_ENV, "wall").strip().lower()
    return mode if mode in PARTS_MODES else "wall"


class FrameParts:
    """Wall and main-thread CPU milliseconds of the named parts of one frame.

    Parameters
    ----------
    finish : callable, optional
        Called before a part marked ``gl=True`` is closed, in mode ``sync`` (the GL
        context's ``finish``: the part's rasterisation is then inside its time).
    mode : str, optional
        ``"wall"``, ``"cpu"`` or ``"sync"`` (default: :func:`parts_mode`).
    """

    def __init__(self, finish=None, mode: str | None = None):
        self.finish = finish
        self.mode = parts_mode() if mode is None else mode
        if self.mode not in PARTS_MODES:
            raise ValueError(f"mode must be one of {PARTS_MODES}, got {mode!r}")
        self.sync = self.mode == "sync"
        self.clock_cpu = self.mode != "wall"
        self.wall: dict[str, float] = {}
        self.cpu: dict[str, float] = {}
        self._t = self._c = 0.0

    def start(self) -> None:
        """Begin a frame: forget the last one's parts, restart both clocks."""
        self.wall, self.cpu = {}, {}
        self._t, self._c = time.perf_counter(), self._cpu_now()

    def _cpu_now(self) -> float:
        return time.thread_time() if self.clock_cpu else 0.0

    def mark(self, name: str, gl: bool = False) -> None:
        """Close the part ``name`` (its times add up if it is marked twice in a frame)."""
        if gl and self.sync and self.finish is not None:
            self.finish()
        t, c = time.perf_counter(), self._cpu_now()
        self.wall[name] = self.wall.get(name, 0.0) + (t - self._t) * 1e3
        if self.clock_cpu:
            self.cpu[name] = self.cpu.get(name, 0.0) + (c - self._c) * 1e3
        self._t, self._c = t, c

    def entry(self) -> dict:
        """This frame's parts as ``{"wall": {part: ms}}`` (rounded to us), with ``"cpu"``
        beside it in modes ``cpu`` and ``sync``."""
        out = {"wall": {k: round(v, 3) for k, v in self.wall.items()}}
        if self.clock_cpu:
            out["cpu"] = {k: round(v, 3) for k, v in self.cpu.items()}
        return out

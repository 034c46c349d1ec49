"""``umbra edit LEVEL`` / ``umbra edit --new FILE.toml``: the level editor window.

::

    umbra edit warehouse                    # a bundled level (saved back into levels/)
    umbra edit mine.toml
    umbra edit --new mine.toml              # starts from a minimal valid level
    umbra edit tutorial --script edits.json --frames 60 --save-as out.toml --screenshot-at-end

The map shows the level live; drag to move, resize (corner handles) or add boxes, move
the start, the exit, lamps (aim, cone and range handles) and patrol points; the panel
edits any field of the selection as TOML. Errors are listed and marked on the map after
every change. O overlays where the guards would see a player standing on each floor
cell (K: walking / sneaking), W the walk grid, F checks fairness (``level check
--beatable``) in the background, P plays the unsaved state (Esc twice returns), F4
toggles the 3D view. Ctrl+S saves (comments and layout kept), F2 saves as. See
``docs/levels.md``, "The editor".

Play from the editor runs the compiled step, as ``umbra play`` does: its kernels are
warmed up behind the game's loading screen before the first frame (compiled once on a
fresh install, about 15 s, then loaded from numba's disk cache), so play never freezes
mid-frame; ``UMBRA_STEP=reference`` plays the reference step instead (the same bits, no
compiler). The coverage overlay always uses the compiled stages, in its background
thread.
"""

from __future__ import annotations

import os
from pathlib import Path

from umbra.cli import UserError
from umbra.paths import level_not_found, resolve_level

KEYS_HELP = ("mouse: drag to move / resize (corners) / add a box on empty floor, Alt: no grid "
             "snap; with a guard selected a click adds a patrol point (the red x removes one), Shift+drag "
             "moves the whole patrol. "
             "keys: Ctrl+Z / Ctrl+Y undo / redo, Ctrl+S save (Ctrl+Shift+S: even with errors), "
             "F2 save as, Del delete, G / L new guard / lamp, [ ] reorder a patrol point, F3 grid "
             "step, Tab / Enter edit the panel's fields, O coverage, K stance, W walk grid, "
             "F fairness check, P play, F4 3D view, F12 screenshot, Esc deselect / quit.")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "edit", help="edit a level in a window (see where the guards would see you)",
        description="Edit a level file with the mouse: a live map, errors marked, an overlay "
                    "of where the guards would see you, fairness checks, play.",
        epilog=KEYS_HELP)
    p.add_argument("level", nargs="?", default=None, metavar="LEVEL",
                   help="level file or bundled level name")
    p.add_argument("--new", type=Path, default=None, metavar="FILE",
                   help="start a new level file (must not exist) from a minimal valid level")
    p.add_argument("--script", type=Path, default=None, metavar="FILE",
                   help="JSON events to play back: [frame, key], mouse events with floor "
                        "coordinates 'at' or pixels 'px', text events")
    p.add_argument("--frames", type=int, default=None, metavar="N", help="quit after N frames")
    p.add_argument("--save-as", type=Path, default=None, metavar="PATH",
                   help="write the level here when the run ends (refused while it has errors)")
    p.add_argument("--size", default="1400x820", metavar="WxH", help="window size")
    p.add_argument("--screenshot-dir", type=Path, default=Path("."), metavar="DIR",
                   help="where F12 writes PNG screenshots (created if missing)")
    p.add_argument("--screenshot-at-end", action="store_true",
                   help="also save a screenshot of the last frame (with --frames)")
    p.add_argument("--log", type=Path, default=None, metavar="FILE",
                   help="write a JSON log of the session (messages, errors, saves)")
    p.add_argument("--recover", choices=("ask", "yes", "no"), default="ask",
                   help="when an autosave with unsaved changes exists: ask, restore it, or "
                        "discard it")
    p.add_argument("--autosave", type=float, default=30.0, metavar="S",
                   help="seconds between autosaves of unsaved changes")
    p.add_argument("--coverage", action="store_true", help="start with the coverage overlay on")
    p.add_argument("--seeds", type=int, default=20, metavar="N",
                   help="episodes per policy of the fairness check")
    p.add_argument("--seconds", type=float, default=120.0, metavar="S",
                   help="game seconds of the fairness check's planner, rush and random episodes")
    p.set_defaults(func=cmd_edit)


def cmd_edit(args) -> int:
    from umbra.commands.play import check_outputs, headless_hint
    from umbra.commands.render import parse_size
    from umbra.game.view.editor import app
    from umbra.game.view.editor.script import load_editor_script
    from umbra.game.view.window import NoDisplay

    if (args.level is None) == (args.new is None):
        raise UserError("give a LEVEL to edit or --new FILE.toml (one of them)")
    path = args.new if args.new is not None else resolve_level(args.level)
    if args.new is None and not path.exists():
        hint = f" (umbra edit --new {args.level} starts one)" if args.level.endswith(".toml") else ""
        raise UserError(level_not_found(args.level) + hint)
    if args.frames is not None and args.frames < 1:
        raise UserError(f"--frames must be >= 1, got {args.frames}")
    if not 1.0 <= args.autosave <= 3600.0:
        raise UserError(f"--autosave must be in 1..3600 seconds, got {args.autosave:g}")
    if not 1 <= args.seeds <= 1000:
        raise UserError(f"--seeds must be in 1..1000, got {args.seeds}")
    if not 0 < args.seconds <= 3600:
        raise UserError(f"--seconds must be in (0, 3600], got {args.seconds:g}")
    script = []
    if args.script is not None:
        try:
            script = load_editor_script(args.script)
        except ValueError as exc:
            raise UserError(str(exc)) from None
    check_outputs(args.screenshot_dir, args.log)
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    opts = app.EditOptions(path=Path(path), new=args.new is not None, script=script,
                           frames=args.frames, save_as=args.save_as, size=parse_size(args.size),
                           screenshot_dir=args.screenshot_dir,
                           screenshot_at_end=args.screenshot_at_end, log_path=args.log,
                           recover=args.recover, autosave_seconds=args.autosave,
                           coverage=args.coverage, seeds=args.seeds,
                           seconds=args.seconds)
    try:
        log = app.run(opts)
    except app.EditError as exc:
        raise UserError(str(exc)) from None
    except NoDisplay as exc:
        hint = headless_hint()
        raise UserError(f"{exc}: cannot open the editor window here"
                        + (f"; {hint}" if hint else "")) from None
    if args.save_as is not None and log["saved_as"] is None:
        return 1
    return 0

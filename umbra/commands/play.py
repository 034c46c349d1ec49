"""``umbra play [LEVEL]``: play a level in a window.

::

    umbra play                         # the title menu: campaign, levels, settings
    umbra play warehouse               # one level directly, medium quality
    umbra play courtyard --quality low
    umbra play warehouse --script keys.json --frames 600 --log play.json --screenshot-dir shots
    umbra sim warehouse --save-inputs win.npy && \
    umbra play warehouse --replay win.npy --quality low --exit-on-end --screenshot-at-end

Keys (also in ``umbra play --help``): WASD / arrows move (relative to the camera), Shift
sprint, Ctrl or C sneak, E use (a lamp switch in reach), Z / X turn the camera, R restart, F5 reload the level file, V
guards' sight outlines, F1 cycle debug views, F12 screenshot, Esc pause (Esc again quits). ``--watch`` reloads the
level as F5 does whenever its file (or a mesh file it names) is saved. ``--script`` feeds key events from a JSON list
of ``[frame, key, "down"|"up"]`` (integer frames; the keys above as pygame spells them:
``w``, ``left shift``, ``f12``; ``shift``, ``ctrl`` and ``esc`` also work; any other name
is an error), and runs in lock step: one fixed 60 Hz game step per drawn frame. The
screenshot folder and the log's folder are created, and checked, before the window opens.

``--replay FILE`` plays a ``.npy`` of (T, 5) input rows ``[move_x, move_z, sprint,
sneak, use]`` (``umbra sim --save-inputs``; (T, 4) rows of older files have no use) instead of the movement keys: ``--steps-per-frame``
rows (default 4) per drawn frame, decoupled from wall time, so the window's world is
bit-identical to the headless run of the same rows and ``--seed``. ``--exit-on-end``
quits a few frames after the episode ends (or the rows run out); the log's ``final``
holds the end status, step and full-precision positions.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

from umbra.cli import UserError
from umbra.commands import level_name
from umbra.paths import resolve_level

# Replay speed: 4 steps (1/15 s of game time) per drawn frame is about real time at the
# ~15-18 fps llvmpipe draws `--quality low`, and keeps a 60 s level near a minute.
REPLAY_STEPS_PER_FRAME = 4
MAX_SEED = 2**63 - 1   # umbra.game.world.MAX_SEED, spelled here so the parser imports no game code
KEYS_HELP = ("keys: W A S D or the arrows move (relative to the camera), Shift sprints, "
             "Ctrl or C sneaks, E works a lamp switch in reach, Z / X (or a mouse drag) turn the camera, R restarts, F5 reloads "
             "the level file, V shows the guards' sight outlines, F1 cycles the debug views, "
             "F12 saves a screenshot, M mutes, Esc pauses (Esc again quits, or goes back to the "
             "menu). On the results screen Enter or N takes the next level, R retries, Esc "
             "goes to the menu. A gamepad's left stick or d-pad moves, X sneaks, Y sprints, "
             "LB / RB turn the camera, A confirms, B / Start pause and go back.")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "play", help="play the game (title menu and campaign), or one level in a window",
        description="Without LEVEL: the title menu, the campaign, saved progress "
                    "(docs/gameplay.md, 'The game'). With LEVEL: play that level directly. "
                    "Sneak past the guards' spotlights to the exit.",
        epilog=KEYS_HELP)
    p.add_argument("level", nargs="?", default=None, metavar="LEVEL", type=level_name,
                   help="level file or bundled level name to play directly (default: open "
                        "the title menu)")
    p.add_argument("--quality", choices=("baseline", "low", "medium", "high"), default=None,
                   help="renderer preset (default: medium, or the menu's setting)")
    p.add_argument("--fps", type=float, default=None, metavar="FPS",
                   help="frame rate the 3D view's internal resolution adapts to hold while the "
                        "HUD stays at window size; 0 renders at window size (default: 30, or "
                        "the menu's setting)")
    p.add_argument("--size", default=None, metavar="WxH", help="window size (default: the preset's)")
    p.add_argument("--script", type=Path, default=None, metavar="FILE",
                   help="JSON key events [[frame, key, 'down'|'up'], ...] to play back; "
                        "without LEVEL, {\"screens\": [[...], [...]]}: one list per screen "
                        "(menu, level, results, ...) in the order they open")
    p.add_argument("--frames", type=int, default=None, metavar="N", help="quit after N frames")
    p.add_argument("--screenshot-dir", type=Path, default=Path("."), metavar="DIR",
                   help="where F12 writes PNG screenshots, created if missing "
                        "(default: current directory)")
    p.add_argument("--screenshot-at-end", action="store_true",
                   help="also take a screenshot of the last frame (with --frames or --exit-on-end)")
    p.add_argument("--log", type=Path, default=None, metavar="FILE",
                   help="write a JSON log of per-frame player position, light meter and guards "
                        "(its folder is created if missing)")
    p.add_argument("--seed", type=int, default=0, help="random seed of the world (default 0)")
    p.add_argument("--replay", type=Path, action="append", default=None, metavar="FILE",
                   help="play the (T, 5) input rows (T, 4 in older files) of a .npy file "
                        "(umbra sim --save-inputs), one per 60 Hz step, instead of the "
                        "movement keys; without LEVEL it may be repeated: each file is used "
                        "by the next level started")
    p.add_argument("--steps-per-frame", type=int, default=None, metavar="K",
                   help=f"with --replay: game steps per drawn frame (default {REPLAY_STEPS_PER_FRAME})")
    p.add_argument("--exit-on-end", action="store_true",
                   help="quit shortly after the episode ends (escaped, caught, or the replay ran out)")
    p.add_argument("--view", default="final", metavar="NAME",
                   help="debug view to start in: final, ao, volumetric, direct, albedo, normal, depth")
    p.add_argument("--watch", action="store_true",
                   help="reload the level (as F5 does) whenever its file or a mesh file it "
                        "names is saved")
    p.set_defaults(func=cmd_play)


def headless_hint() -> str:
    """What to run instead of ``umbra play`` where no window opens: only commands that exist."""
    from umbra.cli import COMMAND_MODULES

    def exists(name: str) -> bool:
        return name in COMMAND_MODULES and importlib.util.find_spec(f"umbra.commands.{name}") is not None

    alternatives = []
    if exists("render"):
        alternatives.append("`umbra render LEVEL --out frame.png` for a still frame")
    if exists("sim"):
        alternatives.append("`umbra sim LEVEL` for a headless run")
    return "try " + " or ".join(alternatives) if alternatives else ""


def check_outputs(screenshot_dir: Path, log: Path | None) -> None:
    """Make the screenshot folder and check the log can be written, before any window opens."""
    try:
        screenshot_dir.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise UserError(f"--screenshot-dir is not a folder: {screenshot_dir}") from None
    except OSError as exc:
        raise UserError(f"cannot create --screenshot-dir {screenshot_dir}: "
                        f"{exc.strerror or exc}") from None
    if not os.access(screenshot_dir, os.W_OK | os.X_OK):
        raise UserError(f"cannot write to --screenshot-dir {screenshot_dir}")
    if log is None:
        return
    if log.is_dir():
        raise UserError(f"--log is a folder, not a file: {log}")
    existed = log.exists()
    try:
        log.parent.mkdir(parents=True, exist_ok=True)
        with open(log, "a"):   # opened for append: an existing log is not emptied yet
            pass
    except OSError as exc:
        raise UserError(f"cannot write --log {log}: {exc.strerror or exc}") from None
    if not existed:
        log.unlink(missing_ok=True)   # written for real after the session


def read_replay(path: Path):
    """Input rows of a ``--replay`` file (a one-line UserError when unusable)."""
    from umbra.game.sim import load_inputs

    try:
        return load_inputs(path)
    except ValueError as exc:
        msg = str(exc)
        if "pickle" in msg:   # numpy's advice to unpickle an untrusted file: not for users
            msg = (f"{path}: not a .npy array of input rows (write one with "
                   f"umbra sim LEVEL --save-inputs FILE)")
        raise UserError(f"--replay {msg}") from None


def cmd_game(args, size) -> int:
    """``umbra play`` without LEVEL: the title menu and the campaign."""
    from umbra.game.view import app
    from umbra.game.view.keys import parse_flow, read_json
    from umbra.game.view.session import NoDisplay

    flow = []
    if args.script is not None:
        try:
            flow = parse_flow(read_json(args.script))
        except ValueError as exc:
            raise UserError(str(exc)) from None
    replays = [read_replay(p) for p in args.replay or ()]
    steps = REPLAY_STEPS_PER_FRAME if args.steps_per_frame is None else args.steps_per_frame
    if steps < 1:
        raise UserError(f"--steps-per-frame must be >= 1, got {steps}")
    opts = app.GameOptions(quality=args.quality, fps=args.fps, size=size, flow=flow,
                           replays=replays, steps_per_frame=steps,
                           screenshot_dir=args.screenshot_dir, seed=args.seed, log_path=args.log)
    try:
        log = app.run_game(opts)
    except NoDisplay as exc:
        hint = headless_hint()
        raise UserError(f"{exc}: cannot open a game window here" + (f"; {hint}" if hint else "")) from None
    for run in log["runs"]:
        if run.get("fps"):
            print(f"{Path(run['level']).stem}: {run['status']} after {run['frames']} frames, "
                  f"{run['fps']:.1f} fps ({run['quality']}, 3D view {run['render_size'][0]}x"
                  f"{run['render_size'][1]})")
    return 0


def cmd_play(args) -> int:
    if not 0 <= args.seed <= MAX_SEED:
        raise UserError(f"--seed must be in 0 .. {MAX_SEED} (2**63 - 1), got {args.seed}")
    from umbra.game.view import session as play
    from umbra.game.view.hud import DEBUG_VIEWS
    from umbra.game.view.keys import load_script

    size = None
    if args.size:
        from umbra.commands.render import parse_size

        size = parse_size(args.size)
    if args.frames is not None and args.frames < 1:
        raise UserError(f"--frames must be >= 1, got {args.frames}")
    if args.fps is not None and not (0.0 <= args.fps <= 1000.0):
        raise UserError(f"--fps must be between 0 and 1000, got {args.fps:g}")
    if args.level is None:
        level_only = [flag for flag, given in (
            ("--frames", args.frames is not None), ("--exit-on-end", args.exit_on_end),
            ("--screenshot-at-end", args.screenshot_at_end), ("--watch", args.watch),
            ("--view", args.view != "final")) if given]
        if level_only:   # the title menu runs until quit: these would be ignored
            verb = "needs" if len(level_only) == 1 else "need"
            raise UserError(f"{', '.join(level_only)} {verb} a LEVEL (without one the title "
                            f"menu runs until you quit; drive it with --script)")
        check_outputs(args.screenshot_dir, args.log)
        return cmd_game(args, size)
    if args.replay is not None and len(args.replay) > 1:
        raise UserError("--replay can be given once with a LEVEL (several only for the menu's game)")
    args.replay = args.replay[0] if args.replay else None
    args.quality = args.quality or "medium"
    args.fps = 30.0 if args.fps is None else args.fps
    if args.view not in DEBUG_VIEWS:
        raise UserError(f"--view must be one of {', '.join(DEBUG_VIEWS)}, got {args.view!r}")
    script = []
    if args.script is not None:
        try:
            script = load_script(args.script)
        except ValueError as exc:
            raise UserError(str(exc)) from None
    replay = None
    steps = args.steps_per_frame
    if args.replay is not None:
        replay = read_replay(args.replay)
        steps = REPLAY_STEPS_PER_FRAME if steps is None else steps
        if steps < 1:
            raise UserError(f"--steps-per-frame must be >= 1, got {steps}")
    elif steps is not None:
        raise UserError("--steps-per-frame only applies with --replay")
    check_outputs(args.screenshot_dir, args.log)
    opts = play.PlayOptions(level_path=resolve_level(args.level), quality=args.quality, size=size,
                            script=script, frames=args.frames, screenshot_dir=args.screenshot_dir,
                            log_path=args.log, seed=args.seed, view=args.view,
                            screenshot_at_end=args.screenshot_at_end, replay=replay,
                            steps_per_frame=steps or 1, exit_on_end=args.exit_on_end,
                            watch=args.watch, fps=args.fps)
    try:
        log = play.run(opts)
    except play.OldOpenGL as exc:
        raise UserError(str(exc)) from None
    except play.NoDisplay as exc:
        hint = headless_hint()
        raise UserError(f"{exc}: cannot open a game window here" + (f"; {hint}" if hint else "")) from None
    except (play.PlayOutputError, play.BadRenderOverride) as exc:
        raise UserError(str(exc)) from None
    if log.get("fps"):
        print(f"{log['status']} after {len(log['frames'])} frames, {log['fps']:.1f} fps "
              f"({log['quality']}, {log['size'][0]}x{log['size'][1]}, {log['gl']})")
    return 0

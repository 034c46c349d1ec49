"""``umbra play [LEVEL]``: play a level in a window.

::

    umbra play                         # the default level, medium quality
    umbra play courtyard --quality low
    umbra play warehouse --script keys.json --frames 600 --log play.json --screenshot-dir shots

Keys: WASD / arrows move (relative to the camera), Shift sprint, Ctrl or C sneak, Q / E
turn the camera, R restart, F5 reload the level file, F1 cycle debug views, F12
screenshot, Esc pause (Esc again quits). ``--script`` feeds key events from a JSON list
of ``[frame, key, "down"|"up"]`` (key names as pygame spells them: ``w``, ``left shift``,
``f12``; ``shift``, ``ctrl`` and ``esc`` also work), and runs in lock step: one fixed
60 Hz game step per drawn frame.
"""

from __future__ import annotations

from pathlib import Path

from umbra.cli import UserError
from umbra.paths import DEFAULT_LEVEL, resolve_level


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "play", help="play a level in a window",
        description="Play a level: sneak past the guards' spotlights to the exit.")
    p.add_argument("level", nargs="?", default=DEFAULT_LEVEL, metavar="LEVEL",
                   help=f"level file or bundled level name (default {DEFAULT_LEVEL})")
    p.add_argument("--quality", choices=("low", "medium", "high"), default="medium",
                   help="renderer preset (default medium)")
    p.add_argument("--size", default=None, metavar="WxH", help="window size (default: the preset's)")
    p.add_argument("--script", type=Path, default=None, metavar="FILE",
                   help="JSON key events [[frame, key, 'down'|'up'], ...] to play back")
    p.add_argument("--frames", type=int, default=None, metavar="N", help="quit after N frames")
    p.add_argument("--screenshot-dir", type=Path, default=Path("."), metavar="DIR",
                   help="where F12 writes PNG screenshots (default: current directory)")
    p.add_argument("--screenshot-at-end", action="store_true",
                   help="also take a screenshot of the last frame (with --frames)")
    p.add_argument("--log", type=Path, default=None, metavar="FILE",
                   help="write a JSON log of per-frame player position, light meter and guards")
    p.add_argument("--seed", type=int, default=0, help="random seed of the world (default 0)")
    p.add_argument("--view", default="final", metavar="NAME",
                   help="debug view to start in: final, ao, volumetric, direct, albedo, normal, depth")
    p.set_defaults(func=cmd_play)


def cmd_play(args) -> int:
    from game import play

    size = None
    if args.size:
        from umbra.commands.render import parse_size

        size = parse_size(args.size)
    if args.frames is not None and args.frames < 1:
        raise UserError(f"--frames must be >= 1, got {args.frames}")
    if args.view not in play.DEBUG_VIEWS:
        raise UserError(f"--view must be one of {', '.join(play.DEBUG_VIEWS)}, got {args.view!r}")
    script = []
    if args.script is not None:
        try:
            script = play.load_script(args.script)
        except ValueError as exc:
            raise UserError(str(exc)) from None
    opts = play.PlayOptions(level_path=resolve_level(args.level), quality=args.quality, size=size,
                            script=script, frames=args.frames, screenshot_dir=args.screenshot_dir,
                            log_path=args.log, seed=args.seed, view=args.view,
                            screenshot_at_end=args.screenshot_at_end)
    try:
        log = play.run(opts)
    except play.NoDisplay as exc:
        raise UserError(f"{exc}: cannot open a game window here; try `umbra render LEVEL --out "
                        f"frame.png` for a still frame or `umbra sim LEVEL` for a headless run") from None
    if log.get("fps"):
        print(f"{log['status']} after {len(log['frames'])} frames, {log['fps']:.1f} fps "
              f"({log['quality']}, {log['size'][0]}x{log['size'][1]}, {log['gl']})")
    return 0

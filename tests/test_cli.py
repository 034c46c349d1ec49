"""The command line: --version, one-line errors (also for values starting with '-'),
did-you-mean for level names, defaults in --help, keys in play --help."""

from __future__ import annotations

import argparse
import re

import pytest

from umbra.cli import Parser, build_parser, join_dash_values, main, version


def run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_version(capsys):
    rc, out, _ = run(capsys, "--version")
    assert rc == 0 and out.strip() == f"umbra {version()}"
    assert re.fullmatch(r"\d+\.\d+\.\d+.*", version())


@pytest.mark.parametrize("argv, words", [
    (["render", "warehouse", "--size", "-5x10", "--out", "x.png"], ["umbra render:", "--size", "-5x10"]),
    (["render", "warehouse", "--time", "-1e300", "--out", "x.png"], ["umbra render:", "--time"]),
    (["render", "warehouse", "--out", "x.png", "--ao-samples", "-3"], ["umbra render:", "--ao-samples"]),
    (["sim", "warehouse", "--episodes", "x"], ["umbra sim:", "invalid int value: 'x'"]),
    (["play", "--quality", "ultra"], ["umbra play:", "invalid choice: 'ultra'"]),
    # the title menu runs until quit: options that only a level's run honours are refused
    (["play", "--frames", "90"], ["umbra play:", "--frames needs a LEVEL", "--script"]),
    (["play", "--exit-on-end", "--view", "ao"], ["umbra play:", "--exit-on-end, --view need a LEVEL"]),
    (["level", "map", "tutorial"], ["umbra level map:", "--out"]),
    (["level", "map", "tutorial", "--out", "m.png", "--scale", "-2"], ["umbra level map:", "--scale"]),
    (["level", "watch", "tutorial", "--interval", "-1"], ["umbra level watch:", "--interval"]),
    (["nosuchcommand"], ["umbra:", "invalid choice"]),
])
def test_bad_values_are_one_line(capsys, tmp_path, monkeypatch, argv, words):
    monkeypatch.chdir(tmp_path)
    rc, _, err = run(capsys, *argv)
    assert rc == 2
    err = err.strip()
    assert "\n" not in err and "usage:" not in err and "Traceback" not in err, err
    for w in words:
        assert w in err, err
    assert not (tmp_path / "x.png").exists()


def test_join_dash_values_only_joins_option_values():
    p = build_parser()
    assert join_dash_values(p, ["render", "--size", "-5x10", "--out", "a.png"]) == \
        ["render", "--size=-5x10", "--out", "a.png"]
    assert join_dash_values(p, ["render", "-o", "-x.png"]) == ["render", "-o-x.png"]
    # A flag is not a value; an option after an option is left alone.
    assert join_dash_values(p, ["render", "--no-ao", "--size", "--out"]) == \
        ["render", "--no-ao", "--size", "--out"]


@pytest.mark.parametrize("argv", [["level", "map", "wharehouse", "--out", "m.png"],
                                  ["play", "wharehouse"], ["render", "wharehouse", "--out", "f.png"],
                                  ["sim", "wharehouse"]])
def test_misspelled_level_gets_a_suggestion_before_anything_runs(capsys, tmp_path, monkeypatch, argv):
    monkeypatch.chdir(tmp_path)
    rc, _, err = run(capsys, *argv)
    assert rc == 2
    prefix = "umbra " + " ".join(a for a in argv[:2] if a in ("level", "map", "play", "render", "sim"))
    assert err.startswith(prefix + ":"), err
    assert "wharehouse: no such level file or bundled level; did you mean 'warehouse'?" in err
    assert "display" not in err      # play reports the file, not the missing display
    assert list(tmp_path.iterdir()) == []


def test_level_check_suggests_and_goes_on(capsys):
    rc, out, err = run(capsys, "level", "check", "tutoral", "tutorial")
    assert rc == 1
    assert "tutoral: no such level file or bundled level; did you mean 'tutorial'?" in err
    assert "ok: 'Tutorial'" in out


def test_unknown_level_lists_the_bundled_ones(capsys):
    rc, _, err = run(capsys, "play", "zzzzqqq")
    assert rc == 2 and "bundled levels: " in err and "warehouse" in err


def _options(parser):
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            for name, sub in a.choices.items():
                yield from _options(sub)
        elif a.option_strings and a.help is not argparse.SUPPRESS:
            yield parser.prog, a


def test_every_option_with_a_default_states_it():
    missing = []
    for prog, a in _options(build_parser()):
        if a.nargs == 0 or a.required or a.dest in ("help", "version"):
            continue
        parser = Parser(prog=prog)
        text = parser.formatter_class(prog)._get_help_string(a) % {"default": a.default}
        if "default" not in text:
            missing.append(f"{prog} {a.option_strings[0]}")
    assert not missing, missing


def test_play_help_lists_the_keys(capsys):
    with pytest.raises(SystemExit):
        build_parser().parse_args(["play", "--help"])
    out = capsys.readouterr().out
    for key in ("W A S D", "Shift", "Ctrl", "Z / X", "E works a lamp switch", "F5", "F1", "F12", "Esc", "--watch"):
        assert key in out
    # Every action key the session handles is in the help.
    from umbra.game.view.keys import ACTION_KEYS

    shown = {"escape": "Esc", "space": None, "return": None}
    flat = " ".join(out.split())
    for k in ACTION_KEYS:
        name = shown.get(k, k.upper())
        if name is not None:
            assert re.search(rf"\b{re.escape(name)}\b", flat), k


def test_render_help_view_list_has_volumetric(capsys):
    with pytest.raises(SystemExit):
        build_parser().parse_args(["render", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "volumetric" in out and "--camera" in out and "default" in out


def test_readme_command_table_lists_every_command():
    from pathlib import Path

    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    rows = [r.split("|")[1].strip(" `") for r in readme.splitlines() if r.startswith("| `umbra ")]
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, p in sub.choices.items():
        inner = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
        names = [f"umbra {name} {n}" for n in inner[0].choices] if inner else [f"umbra {name}"]
        for n in names:
            assert any(r.startswith(n) for r in rows), f"README command table lacks {n}"


def test_project_cites_no_file_outside_it():
    import subprocess
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    files = subprocess.run(["git", "ls-files"], cwd=root, capture_output=True, text=True,
                           check=True).stdout.split()
    bad = []
    needles = ("DESIGN" + ".md", "../" + "shared")   # spelled apart: this file must not match
    for f in files:
        p = root / f
        if p.suffix in (".py", ".md", ".glsl", ".frag", ".vert", ".comp", ".toml") and p.is_file():
            text = p.read_text("utf-8", errors="replace")
            if any(n in text for n in needles):
                bad.append(f)
    assert not bad, bad


def test_play_replay_junk_file_is_one_plain_line(capsys, tmp_path):
    junk = tmp_path / "junk.npy"
    junk.write_text("not an array at all")
    rc, _, err = run(capsys, "play", "tutorial", "--replay", str(junk))
    assert rc == 2 and "\n" not in err.strip()
    assert "not a .npy array of input rows" in err and "pickle" not in err


def test_render_bad_view_is_one_line(capsys, tmp_path):
    rc, _, err = run(capsys, "render", "tutorial", "--view", "bogus", "--size", "64x36",
                     "--out", str(tmp_path / "f.png"))
    assert rc == 2 and "unknown --view 'bogus'" in err and "volumetric" in err
    assert not (tmp_path / "f.png").exists()

"""Every broken level under tests/levels/bad/ fails with the error its header promises.

Each file starts with one or more ``# expect: <text>`` lines; each text must appear in
the LevelError message (the file name is not part of the expectation).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from umbra.game.level import LevelError, load_level

BAD = Path(__file__).parent / "levels" / "bad"
FILES = sorted(BAD.glob("*.toml"))


def expectations(path: Path) -> list[str]:
    return [line[len("# expect:"):].strip() for line in path.read_text("utf-8").splitlines()
            if line.startswith("# expect:")]


def test_corpus_is_big_enough():
    assert len(FILES) >= 30


@pytest.mark.parametrize("path", FILES, ids=[f.stem for f in FILES])
def test_bad_level(path):
    expected = expectations(path)
    assert expected, f"{path.name} has no '# expect:' line"
    with pytest.raises(LevelError) as info:
        load_level(path)
    err = info.value
    text = str(err)
    assert text == "\n".join(err.errors)
    for exp in expected:
        assert exp in text, f"{path.name}: expected {exp!r} in:\n{text}"
    # Every message names the file.
    for line in err.errors:
        assert line.startswith(str(path)), line


def test_many_errors_are_all_reported():
    err = pytest.raises(LevelError, load_level, BAD / "many_errors.toml").value
    assert len(err.errors) >= 3


def test_did_you_mean():
    err = pytest.raises(LevelError, load_level, BAD / "unknown_key_typo.toml").value
    assert "did you mean 'speed'?" in str(err)


@pytest.mark.parametrize("content", [b"\xff\xfe[level]\n", None, "dir"])
def test_unreadable_inputs(tmp_path, content):
    if content is None:
        path = tmp_path / "missing.toml"
    elif content == "dir":
        path = tmp_path / "folder.toml"
        path.mkdir()
    else:
        path = tmp_path / "latin.toml"
        path.write_bytes(content)
    with pytest.raises(LevelError) as info:
        load_level(path)
    assert str(path) in str(info.value)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "umbra.cli", "level", "check", *args],
                          capture_output=True, text=True, cwd=Path(__file__).parent.parent)


def test_cli_check_good_and_bad():
    bad = [str(p) for p in FILES[:3]]
    r = _cli("warehouse", *bad, "tutorial")
    assert r.returncode == 1
    assert "Traceback" not in r.stderr + r.stdout
    assert r.stdout.count(": ok: ") == 2
    for b in bad:
        assert Path(b).name in r.stderr


def test_cli_check_all_good():
    r = _cli("tutorial", "warehouse", "courtyard")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert len(lines) == 4 and "boxes" in lines[0] and "guards" in lines[0] and " m" in lines[0]


def test_cli_check_missing_dir_binary(tmp_path):
    (tmp_path / "bin.toml").write_bytes(b"\x00\xff\xfe")
    r = _cli(str(tmp_path / "nope.toml"), str(tmp_path), str(tmp_path / "bin.toml"))
    assert r.returncode == 1
    assert "Traceback" not in r.stderr
    assert "no such level file" in r.stderr and "is a directory" in r.stderr and "UTF-8" in r.stderr


def _map(*args):
    return subprocess.run([sys.executable, "-m", "umbra.cli", "level", "map", *args], check=False,
                          capture_output=True, text=True, cwd=Path(__file__).parent.parent)


def test_cli_map_writes_png(tmp_path):
    out = tmp_path / "map.png"
    r = _map("tutorial", "--scale", "10", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("out, words", [
    ("/proc/x.png", ["cannot write", "/proc/x.png"]),          # pygame.error from image.save
    ("TMP/map.txt", ["must end in .png"]),                      # was silently written as TGA
    ("TMP/missing/map.png", ["output folder does not exist"]),  # was created
    ("TMP/folder.png", ["is a folder"]),
])
def test_cli_map_bad_out_is_one_line_error(tmp_path, out, words):
    (tmp_path / "folder.png").mkdir()
    out = out.replace("TMP", str(tmp_path))
    r = _map("tutorial", "--scale", "10", "--out", out)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    err = r.stderr.strip()
    assert err.startswith("umbra level map:") and "\n" not in err, err
    for w in words:
        assert w in err, err
    assert not (tmp_path / "missing").exists() and not Path(out).is_file()


# -- limits: nesting, strings, tuning bounds -------------------------------------------
def test_tuning_bounds_cover_every_field_and_hold_the_defaults():
    from dataclasses import fields

    from umbra.game.level import Tuning
    from umbra.game.level.limits import TUNING_BOUNDS

    assert set(TUNING_BOUNDS) == {f.name for f in fields(Tuning)}
    for f in fields(Tuning):
        lo, hi = TUNING_BOUNDS[f.name]
        assert lo <= f.default <= hi and lo < hi, f.name


def _base_text() -> str:
    return (BAD / "tuning_negative.toml").read_text("utf-8").split("[tuning]")[0]


def test_tuning_at_the_bounds_is_accepted(tmp_path):
    from umbra.game.level import load_level_text

    text = _base_text() + ("[tuning]\nwalk_speed = 20.0\nsprint_speed = 20.0\nplayer_radius = 0.05\n"
                           "investigate_speed = 10.0\nguard_turn_stop = 180.0\n")
    lv = load_level_text(text, tmp_path / "limits.toml")
    assert lv.tuning.walk_speed == 20.0 and lv.tuning.player_radius == 0.05


@pytest.mark.parametrize("depth", [10, 200, 400, 900, 1000, 3000, 20000])
@pytest.mark.parametrize("kind", ["array", "table"])
def test_any_nesting_depth_is_a_level_error(tmp_path, depth, kind):
    from umbra.game.level import load_level_text

    value = "[" * depth + "]" * depth if kind == "array" else "{a = " * depth + "1" + "}" * depth
    with pytest.raises(LevelError) as info:   # never a RecursionError
        load_level_text(_base_text() + f"[tuning]\nwalk_speed = {value}\n", tmp_path / "deep.toml")
    assert all(line.startswith(str(tmp_path / "deep.toml")) for line in info.value.errors)


@pytest.mark.parametrize("char", ["\x00", "\t", "\n", "\x1b", "\x7f", "\x85"])
def test_control_characters_in_strings_are_rejected(tmp_path, char):
    from umbra.game.level import load_level_text

    esc = f"\\u{ord(char):04x}"
    text = _base_text().replace('name = "guard-1"', f'name = "guard{esc}1"')
    err = pytest.raises(LevelError, load_level_text, text, tmp_path / "c.toml").value
    assert f"guard[0].name: contains a control character U+{ord(char):04X}" in str(err)


def test_unicode_names_are_still_fine(tmp_path):
    from umbra.game.level import load_level_text

    text = _base_text().replace('name = "Bad base"', 'name = "Entrepôt – 倉庫 ✓"')
    assert load_level_text(text, tmp_path / "u.toml").name == "Entrepôt – 倉庫 ✓"


def test_cli_map_of_nul_name_is_one_line_error(tmp_path):
    """Used to pass `level check` and then crash pygame ('embedded null character')."""
    r = _map(str(BAD / "name_control_char.toml"), "--scale", "10", "--out", str(tmp_path / "m.png"))
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 2 and "control character U+0000" in lines[0], lines
    assert (tmp_path / "m.png").is_file()   # drawn with the error listed beside the map

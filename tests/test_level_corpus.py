"""Every broken level under tests/levels/bad/ fails with the error its header promises.

Each file starts with one or more ``# expect: <text>`` lines; each text must appear in
the LevelError message (the file name is not part of the expectation).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from game.level_loader import LevelError, load_level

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
    assert "no such file" in r.stderr and "is a directory" in r.stderr and "UTF-8" in r.stderr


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
    assert err.startswith("umbra level:") and "\n" not in err, err
    for w in words:
        assert w in err, err
    assert not (tmp_path / "missing").exists() and not Path(out).is_file()

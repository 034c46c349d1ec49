"""`umbra level map` on a level with errors: what parsed is drawn, each error's place in red."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import pygame  # noqa: F401  (a hard dependency)

from umbra.game.level import LevelError, load_level
from umbra.game.view.errormap import ERROR_COLOR, ERROR_PANEL_W, drawn_level, render_error_map
from umbra.game.view.levelmap import PANEL_W, default_scale, world_to_px
from umbra.cli import main

BAD = Path(__file__).parent / "levels" / "bad"


def load_error(name) -> LevelError:
    with pytest.raises(LevelError) as info:
        load_level(BAD / f"{name}.toml")
    return info.value


def pixels(surf) -> np.ndarray:
    return pygame.surfarray.array3d(surf).transpose(1, 0, 2).astype(int)   # (H, W, 3)


def is_red(rgb) -> bool:
    r, g, b = (int(v) for v in rgb)
    return r > 200 and g < 90 and b < 90


def test_places_of_geometric_errors():
    e = load_error("patrol_crosses_box")
    assert e.places == [("segment", ((3.0, 4.0), (10.0, 4.0)))]
    e = load_error("start_in_box")
    assert e.places[0][0] == "point"
    e = load_error("exit_unreachable")
    assert e.places == [("rect", ((17.0, 9.0), (19.5, 11.5)))]
    e = load_error("many_errors")
    # A bad value of a lamp or a guard is marked where that lamp or guard is.
    assert "lamp[0].range" in e.errors[0] and e.places[0] == ("point", (10.0, 6.0))
    assert "guard[0].speed" in e.errors[1] and e.places[1] == ("point", (3.0, 8.0))
    assert e.places[2] == ("point", (7.0, 4.0))
    assert e.partial is not None and len(e.partial.boxes) == 2
    assert load_error("zero_size_box").places[0][0] == "rect"
    assert load_error("unknown_key_typo").places[0] is not None      # the guard's typo
    assert load_error("toml_syntax").partial is None


def test_segment_error_is_drawn_red_on_its_segment():
    e = load_error("patrol_crosses_box")
    lv = drawn_level(e.partial, e.places)
    scale = default_scale(lv)
    img = pixels(render_error_map(e, scale))
    # On the segment, halfway between its end and the box: red.
    for x in (4.0, 5.0, 9.5):
        px, pz = world_to_px(lv, scale, (x, 4.0))
        assert is_red(img[int(round(pz)), int(round(px))]), x
    # Off the segment (1 m away, plain floor): not red.
    px, pz = world_to_px(lv, scale, (5.0, 5.0))
    assert not is_red(img[int(round(pz)), int(round(px))])


def test_point_and_rect_marks():
    e = load_error("exit_unreachable")
    lv = drawn_level(e.partial, e.places)
    scale = default_scale(lv)
    img = pixels(render_error_map(e, scale))
    (x0, z0), (x1, z1) = e.places[0][1]
    a = world_to_px(lv, scale, (x0, z0))
    b = world_to_px(lv, scale, (x1, z1))
    zmid = int(round((a[1] + b[1]) / 2))
    # The outline runs around the exit zone (just outside its edge), not through its middle.
    row = img[zmid, int(a[0]) - 5:int(a[0]) + 1]
    assert any(is_red(p) for p in row)
    assert not is_red(img[zmid, int(round((a[0] + b[0]) / 2))])


def test_panel_lists_every_error_and_the_map_keeps_what_parsed():
    e = load_error("many_errors")
    surf = render_error_map(e)
    w, h = surf.get_size()
    lv = drawn_level(e.partial, e.places)
    base_w = w - ERROR_PANEL_W
    img = pixels(surf)
    panel = img[:, base_w + 4:]
    # Three messages: the panel has text in red (placed) and light (unplaced) rows.
    red_rows = np.flatnonzero([any(is_red(p) for p in r) for r in panel[40:]])
    assert len(red_rows) > 0
    # The parsed box 'crate-2' is drawn (its grey fill at its centre).
    b = next(b for b in lv.boxes if b.name == "crate-2")
    c = world_to_px(lv, default_scale(lv), ((b.min[0] + b.max[0]) / 2, (b.min[2] + b.max[2]) / 2))
    fill = img[int(c[1]) + 12, int(c[0]) + 12]
    assert abs(int(fill[0]) - int(fill[1])) < 20 and fill[0] > 80   # grey, not floor/red
    assert base_w > PANEL_W


def test_place_outside_the_world_widens_the_drawn_floor():
    e = load_error("start_outside_world")
    lv = drawn_level(e.partial, e.places)
    assert lv.world_min[0] < e.partial.world_min[0]
    assert (lv.world_max >= e.partial.world_max).all()


def test_cli_map_of_a_bad_level_writes_png_and_exits_1(tmp_path, capsys):
    out = tmp_path / "bad.png"
    rc = main(["level", "map", str(BAD / "patrol_crosses_box.toml"), "--out", str(out)])
    assert rc == 1
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    err = capsys.readouterr().err
    assert "crosses box 'crate-1'" in err and "1 error (1 marked on the map)" in err
    img = pygame.surfarray.array3d(pygame.image.load(str(out)))
    assert (np.abs(img.astype(int) - ERROR_COLOR).sum(axis=2) < 30).sum() > 100


def test_cli_map_of_unparsable_toml_still_draws(tmp_path):
    out = tmp_path / "syntax.png"
    assert main(["level", "map", str(BAD / "toml_syntax.toml"), "--out", str(out)]) == 1
    assert out.is_file()


def test_cli_map_of_a_good_level_exits_0(tmp_path):
    out = tmp_path / "ok.png"
    assert main(["level", "map", "tutorial", "--scale", "10", "--out", str(out)]) == 0

"""Roof beams and gantries the player walks under are cut out of the camera's view (and
out of the camera's collisions), while they still cast shadows and block beams."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest

from umbra.engine.frame import Camera
from umbra.game.level import load_level
from umbra.game.view.camera import (CAMERA_HEIGHT, camera_occluders, cutaway, follow_camera,
                              overhead, project)
from umbra.game.view.scene import PLAYER_COLOR, frame_of
from umbra.game.world import Arena, new_world
from umbra.paths import resolve_level

UNDER = {"courtyard": ("beam-w", (5.0, 10.0), np.pi / 2),   # along the colonnade
         "warehouse": ("gantry", (8.3, 8.0), np.pi / 2)}     # along the gantry


@functools.lru_cache(maxsize=None)
def arena(name):
    return Arena.from_level(load_level(resolve_level(name)))


def test_cutaway_hides_only_overhead_boxes_in_the_way():
    # A beam over the player's head and a wall beside it, seen from above and behind.
    bmin = np.array([[-1.0, 3.0, -5.0], [2.0, 0.0, -5.0]])
    bmax = np.array([[1.0, 3.3, 5.0], [3.0, 3.0, 5.0]])
    assert list(overhead(bmin)) == [True, False]
    player = np.array([[0.0, 0.1, 0.0], [0.0, 0.9, 0.0], [0.0, 1.75, 0.0]])
    assert list(cutaway(bmin, bmax, (0.0, 9.0, -7.0), player)) == [True, False]
    # Seen from the side, clear of the beam (and looking over the wall: not overhead).
    assert list(cutaway(bmin, bmax, (8.0, 3.5, 0.0), player)) == [False, False]
    # Only the head hidden: still cut (the whole body must show).
    assert cutaway(bmin, bmax, (-2.0, 4.5, 0.0), player)[0]
    assert not cutaway(bmin, bmax, (-2.0, 4.5, 0.0), player[:2])[0]
    assert cutaway(np.zeros((0, 3)), np.zeros((0, 3)), (0, 9, 0), player).shape == (0,)


@pytest.mark.parametrize("name", sorted(UNDER))
def test_the_camera_stays_high_behind_a_player_under_a_roof(name):
    # Looking along the beam from high behind, every raised eye is blocked by it: with
    # the level's occluders the camera was pulled in to a metre or two from the player;
    # the camera's occluders leave the beam out, so it keeps its height and distance.
    A = arena(name)
    box, pos, yaw = UNDER[name]
    lv = A.level
    bounds = (lv.world_min, lv.world_max)
    pulled, _ = follow_camera(A.occluders, np.array(pos), yaw, bounds=bounds)
    cam, _ = follow_camera(camera_occluders(A), np.array(pos), yaw, bounds=bounds)
    eye = np.array(cam.eye)
    assert eye[1] >= CAMERA_HEIGHT - 1e-9
    assert np.hypot(eye[0] - pos[0], eye[2] - pos[1]) > 3.0
    assert np.linalg.norm(np.array(pulled.eye) - [pos[0], 0.9, pos[1]]) < 3.0
    # The frame hides that beam, and nothing else.
    w = dataclasses.replace(new_world(A, seed=0), player_pos=np.array(pos))
    f = frame_of(w, cam)
    names = [b.name for b in lv.boxes]
    assert f.camera_hidden is not None and len(f.camera_hidden) == len(f.box_min)
    assert [names[i] for i in np.nonzero(f.camera_hidden)[0]] == [box]


def test_a_frame_with_a_clear_view_hides_nothing():
    A = arena("courtyard")
    w = new_world(A, seed=0)
    cam = Camera(eye=(15.0, 30.0, 11.0), target=(15.0, 0.0, 11.1))    # straight down, far away
    assert frame_of(w, cam).camera_hidden is None


def _without(frame, i):
    keep = np.ones(len(frame.box_min), bool)
    keep[i] = False
    return dataclasses.replace(frame, box_min=frame.box_min[keep], box_max=frame.box_max[keep],
                               box_color=frame.box_color[keep], camera_hidden=None)


def test_the_cut_beam_shows_the_player_and_keeps_its_shadow(gl_ctx):
    from umbra.engine.gl.renderer import standard_renderer
    from umbra.engine.gl.settings import PRESETS

    A = arena("courtyard")
    box, pos, yaw = UNDER["courtyard"]
    lv = A.level
    cam, _ = follow_camera(camera_occluders(A), np.array(pos), yaw,
                           bounds=(lv.world_min, lv.world_max))
    w = dataclasses.replace(new_world(A, seed=0), player_pos=np.array(pos))
    size = (160, 90)
    from umbra.engine.cone import Spotlight

    # A lamp above the beam, shining down past it: the beam's shadow falls on the floor.
    above = Spotlight(position=(5.0, 6.0, 10.0), direction=(0.0, -1.0, 0.0), outer_angle=np.radians(40.0),
                      inner_angle=np.radians(30.0), range=10.0, intensity=8.0, color=(1.0, 1.0, 1.0))
    cut = frame_of(w, cam)
    cut = dataclasses.replace(cut, spotlights=(above,) + cut.spotlights)
    whole = dataclasses.replace(cut, camera_hidden=None)
    out = {}
    for key, f in (("cut", cut), ("whole", whole)):   # a fresh renderer each: no cached maps
        r = standard_renderer(gl_ctx, PRESETS["low"].with_(width=size[0], height=size[1]))
        try:
            r.render(f)
            maps = sorted(n for n in r.targets.names() if n.startswith("shadow_map"))
            out[key] = {n: np.asarray(r.read(n)).copy() for n in ["albedo", *maps]}
        finally:
            r.release()
    (px,), _ = project(np.array([[pos[0], 1.0, pos[1]]]), cam, size)
    x, y = int(px[0]), int(px[1])
    # Where the player's middle projects: the beam's colour over it, the player's once cut.
    beam = [b.color for b in lv.boxes if b.name == box][0]
    np.testing.assert_allclose(out["whole"]["albedo"][y, x, :3], beam, atol=0.02)
    np.testing.assert_allclose(out["cut"]["albedo"][y, x, :3], PLAYER_COLOR, atol=0.02)
    # The lights' shadow maps still hold the beam: the same maps either way.
    assert len(out["cut"]) > 1 and out["cut"].keys() == out["whole"].keys()
    # (and a map without the beam would differ: the lamp's first map sees it)
    nobeam = _without(cut, [b.name for b in lv.boxes].index(box))
    r = standard_renderer(gl_ctx, PRESETS["low"].with_(width=size[0], height=size[1]))
    try:
        r.render(nobeam)
        assert not np.array_equal(np.asarray(r.read("shadow_map0")), out["cut"]["shadow_map0"])
    finally:
        r.release()
    for n in out["cut"]:
        if n != "albedo":
            np.testing.assert_array_equal(out["cut"][n], out["whole"][n], err_msg=n)


def test_the_cameras_occluders_keep_the_meshes_and_the_low_boxes():
    # Courtyard: the camera's occluders lose the colonnade beam only; the statue (a mesh)
    # and the pillars still block the camera.
    A = arena("courtyard")
    cam = camera_occluders(A)
    assert cam.n_boxes == A.occluders.n_boxes - 1
    a = np.array([[5.0, 3.15, 1.0],     # along inside the beam
                  [15.0, 1.0, 6.0],     # through the statue
                  [5.0, 1.0, 6.0]])     # through a pillar (col-w2, z 7.6-8.4)
    b = np.array([[5.0, 3.15, 19.0], [15.0, 1.0, 16.0], [5.0, 1.0, 10.0]])
    assert list(A.occluders.segment_visible(a, b) > 0) == [False, False, False]
    assert list(cam.segment_visible(a, b) > 0) == [True, False, False]

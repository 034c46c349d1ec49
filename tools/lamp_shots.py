"""The lamp screenshots of docs/gameplay.md: the decoy draft's hall lamp on, put out,
its guard relighting it at the far switch, and lit again (headless EGL, medium preset).

    python tools/lamp_shots.py     # writes docs/img/lamp-{on,off,relighting,relit}.png
"""
import numpy as np
from PIL import Image
from umbra.engine.gl.context import create_headless
from umbra.engine.gl.renderer import standard_renderer
from umbra.engine.gl.settings import PRESETS
from umbra.engine.frame import Camera
from umbra.game.level import load_level
from umbra.game.view.scene import frame_of
from umbra.game.world import Arena, new_world, step
from umbra.game.agents.planner import towards
from umbra.game.world.player import Inputs

A = Arena.from_level(load_level("levels/decoy.toml"))
w = new_world(A, 0)
ctx = create_headless()
r = standard_renderer(ctx, PRESETS["medium"].with_(width=800, height=450))
hall = Camera(eye=(12.0, 17.0, 19.0), target=(12.0, 0.0, 6.0), fov_y=52.0)
corner = hall

def shot(name, cam, world, frames=6):
    for k in range(frames):
        r.render(frame_of(world, cam))
    a = np.asarray(r.read("final"))
    if a.dtype != np.uint8:
        a = (np.clip(a, 0, 1) * 255).astype(np.uint8)
    Image.fromarray(a[..., :3]).save(f"docs/img/lamp-{name}.png")
    print(name, round(world.time, 2), world.lamps_on, world.guard_state, np.round(world.guard_pos, 2))

from dataclasses import replace
w = replace(w, player_pos=np.array([3.6, 1.9]))
shot("on", hall, w)
w = step(w, Inputs(sneak=True, use=True))
for _ in range(30):
    w = step(w, Inputs(sneak=True))
shot("off", hall, w)
# hide in the south-west corner while the guard comes
hide = np.array([1.2, 13.0])
relit_seen = False
while w.time < 60:
    w = step(w, towards(w.player_pos, hide, sneak=True) if np.hypot(*(w.player_pos - hide)) > 0.1 else Inputs(sneak=True))
    g = w.guard_pos[0]
    if not relit_seen and w.guard_lamp[0] == 1 and np.hypot(*(g - [3.6, 1.0])) < 1.0 and w.guard_pause[0] < 1.0:
        shot("relighting", corner, w); relit_seen = True
    if relit_seen and w.lamps_on[1]:
        shot("relit", corner, w); break
    if w.status != "playing":
        print("status", w.status); break
print("end", w.time, w.status, w.guard_state, w.guard_lamp)

"""``UmbraEnv``: one Umbra level as a Gymnasium environment (``Umbra-v0``).

::

    import gymnasium as gym
    import umbra.game.rl                                   # registers Umbra-v0
    env = gym.make("Umbra-v0", level="warehouse")    # render_mode=None: no GL at all
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

Spaces and reward: :mod:`umbra.game.rl.observe`. One ``step`` is one 60 Hz tick of the world
(the batched step with B = 1). ``terminated`` when the player escapes or is caught,
``truncated`` when ``max_seconds`` of game time have passed. ``reset(seed=s)`` starts
the world of seed ``s``; a later ``reset()`` without a seed draws the next world seed
from the environment's ``np_random``. ``render_mode="rgb_array"`` renders the current
world through the game's own renderer on a headless EGL context (imported only then).
"""

from __future__ import annotations

import numpy as np

try:
    import gymnasium as gym
except ImportError as exc:   # pragma: no cover - the optional extra is missing
    raise ImportError("umbra.game.rl needs gymnasium: pip install 'umbra[rl]'") from exc

from umbra.game.rl.fused import FusedStep
from umbra.game.rl.observe import Reward, checked_rows, observer_of
from umbra.game.rl.spaces import gym_mode, lean
from umbra.game.sim.episodes import load_arena
from umbra.game.world.update import new_batch, reset_where, step_batch
from umbra.game.world.state import DT, MAX_SEED, STATUSES, check_seed


_ONE = np.ones(1, bool)


def _first(obs: dict) -> dict:
    """The one world's observation of a batch's (views of row 0)."""
    return {k: v[0] for k, v in obs.items()}


def resolve(level):
    """A level name, path, Level or Arena -> Arena (names resolved like the CLI's)."""
    if isinstance(level, str) and not level.endswith(".toml"):
        from umbra.paths import resolve_level

        level = resolve_level(level)
    return load_arena(level)


class UmbraEnv(gym.Env):
    """One level of Umbra; see the module docstring.

    Parameters
    ----------
    level : str, Path, Level or Arena
        A bundled level name (``"warehouse"``), a level file, or a loaded level.
    render_mode : {None, "rgb_array"}
    max_seconds : float
        Game seconds until ``truncated``.
    reward : dict or Reward, optional
        Reward terms (:class:`umbra.game.rl.observe.Reward`).
    patch, cell : int, float
        Size (odd number of cells) and cell edge (m) of the observation's patch.
    width, height : int
        Size of ``render()``'s image.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 60}

    def __init__(self, level="warehouse", render_mode=None, max_seconds: float = 60.0,
                 reward=None, patch: int = 9, cell: float = 0.5, width: int = 320,
                 height: int = 180):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if not (np.isfinite(max_seconds) and max_seconds > 0):
            raise ValueError(f"max_seconds must be > 0, got {max_seconds}")
        self.render_mode = render_mode
        self.reward_terms = Reward.of(reward)
        self.max_steps = int(round(max_seconds / DT))
        self.patch, self.cell = patch, cell
        self.lean = lean()
        self._path_ends = gym_mode() != "leave"   # leave: session 7's fused step
        self.use_arena(resolve(level))
        self.observation_space, self.action_space = self.observer.spaces(flat=self.lean)
        self.size = (int(width), int(height))
        self.batch = self._template = None
        self._gl = None

    def use_arena(self, arena) -> None:
        """Play ``arena`` from the next reset on (``Umbra-Procgen-v0`` swaps levels)."""
        self.arena = arena
        self.observer = observer_of(arena, self.patch, self.cell)
        self._fused = FusedStep(self.observer, self.reward_terms.terms, self.max_steps, DT,
                                path_ends=self._path_ends) if self.lean else None

    # -- gymnasium API ----------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if options:
            raise ValueError(f"UmbraEnv.reset takes no options, got {sorted(options)}")
        world_seed = check_seed(seed) if seed is not None else \
            int(self.np_random.integers(0, MAX_SEED, endpoint=True))
        self.batch = self._fresh(world_seed)
        self._camera = None
        return self._obs(), self._info()

    def _fresh(self, world_seed: int):
        """The fresh world of ``world_seed``: :func:`~umbra.game.world.update.new_batch`,
        or (lean) the first reset's world with its seed's rows written in by
        :func:`~umbra.game.world.update.reset_where` (the same bits, without building
        a world and evaluating its lights: ~10x cheaper)."""
        if not self.lean:
            return new_batch(self.arena, [world_seed])
        t = self._template
        if t is None or t.arena is not self.arena:
            self._template = new_batch(self.arena, [world_seed])
            return self._template
        return reset_where(t, _ONE, [world_seed])

    def step(self, action):
        if self.batch is None:
            raise RuntimeError("call reset() before step()")
        rows = checked_rows(action)
        before = self.batch
        done = self._fused.step(before, rows) if self._fused is not None else None
        if done is None:   # the batched step (every step where UMBRA_GYM=plain)
            self.batch = step_batch(before, rows)
            obs, r, term, trunc = self.observer.step(before, self.batch, self.reward_terms, DT,
                                                     _ONE, self.max_steps)
        else:
            self.batch, obs, r, term, trunc = done
        return _first(obs), float(r[0]), bool(term[0]), bool(trunc[0]), self._info()

    def _obs(self):
        return _first(self.observer.observe(self.batch))

    def _info(self):
        b = self.batch
        return {"world_seed": int(b.seed[0]), "frame": int(b.frame[0]),
                "status": STATUSES[b.status[0]]}

    @property
    def world(self):
        """The current :class:`umbra.game.world.World`."""
        return None if self.batch is None else self.batch.world(0)

    # -- rendering --------------------------------------------------------------------
    def render(self):
        if self.render_mode is None:
            return None
        if self.batch is None:
            raise RuntimeError("call reset() before render()")
        from umbra.game.view.camera import camera_occluders, follow_camera, start_yaw
        from umbra.game.view.scene import frame_of

        if self._gl is None:
            from umbra.engine.gl.context import create_headless
            from umbra.engine.gl.renderer import standard_renderer
            from umbra.engine.gl.settings import PRESETS

            ctx = create_headless()
            settings = PRESETS["low"].with_(width=self.size[0], height=self.size[1])
            self._gl = (ctx, standard_renderer(ctx, settings))
        world = self.batch.world(0)
        lv = self.arena.level
        cam, self._camera = follow_camera(camera_occluders(self.arena), world.player_pos, start_yaw(lv),
                                          self._camera, bounds=(lv.world_min, lv.world_max))
        renderer = self._gl[1]
        renderer.render(frame_of(world, cam))
        rgb = np.asarray(renderer.read("final"))[..., :3]
        return (np.clip(rgb[::-1], 0.0, 1.0) * 255 + 0.5).astype(np.uint8)

    def close(self):
        if self._gl is not None:
            ctx, renderer = self._gl
            renderer.release()
            ctx.release()
            self._gl = None
        super().close()

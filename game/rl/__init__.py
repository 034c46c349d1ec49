"""Reinforcement-learning front ends: Umbra as Gymnasium environments (optional extra ``rl``).

Importing this package registers ``Umbra-v0`` (keyword ``level``, default ``"warehouse"``)::

    import gymnasium as gym
    import umbra.game.rl
    env = gym.make("Umbra-v0", level="courtyard")
    envs = gym.make_vec("Umbra-v0", num_envs=64, vectorization_mode="vector_entry_point")

(or ``gym.make("umbra.game.rl:Umbra-v0")`` without the import). :mod:`umbra.game.rl.env` holds the
single environment, :mod:`umbra.game.rl.vector` the vector one backed by the batched world,
:mod:`umbra.game.rl.observe` their spaces, observations and reward. Layer: above
:mod:`umbra.game.view` (``render_mode="rgb_array"`` uses the renderer, imported only then).
"""

from gymnasium.envs.registration import register, registry

from umbra.game.rl.env import UmbraEnv
from umbra.game.rl.observe import Reward
from umbra.game.rl.vector import UmbraVectorEnv

if "Umbra-v0" not in registry:
    register(id="Umbra-v0", entry_point="umbra.game.rl.env:UmbraEnv",
             vector_entry_point="umbra.game.rl.vector:UmbraVectorEnv",
             kwargs={"level": "warehouse"})

__all__ = ["Reward", "UmbraEnv", "UmbraVectorEnv"]

"""Reinforcement-learning front ends: Umbra as Gymnasium environments (optional extra ``rl``).

Importing this package registers ``Umbra-v0`` (keyword ``level``, default ``"warehouse"``)
and ``Umbra-Procgen-v0`` (a generated level every reset, :mod:`umbra.game.rl.procgen`)::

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
from umbra.game.rl.procgen import UmbraProcgenEnv, UmbraProcgenVectorEnv
from umbra.game.rl.vector import UmbraVectorEnv

if "Umbra-v0" not in registry:
    register(id="Umbra-v0", entry_point="umbra.game.rl.env:UmbraEnv",
             vector_entry_point="umbra.game.rl.vector:UmbraVectorEnv",
             kwargs={"level": "warehouse"})
if "Umbra-Procgen-v0" not in registry:
    register(id="Umbra-Procgen-v0", entry_point="umbra.game.rl.procgen:UmbraProcgenEnv",
             vector_entry_point="umbra.game.rl.procgen:UmbraProcgenVectorEnv",
             kwargs={"difficulty": "easy"})

__all__ = ["Reward", "UmbraEnv", "UmbraProcgenEnv", "UmbraProcgenVectorEnv", "UmbraVectorEnv"]

"""agir: action-centric reinforcement learning environments, written in Rust.

``import agir`` registers every agir environment with Gymnasium under the ``agir/``
namespace::

    import gymnasium as gym
    import agir

    env = gym.make("agir/MiniGrid-DoorKey-8x8-v0")
    envs = gym.make_vec("agir/MiniGrid-DoorKey-8x8-v0", num_envs=256,
                        vectorization_mode="vector_entry_point")

Grid levels have MiniGrid's observation and action spaces exactly, and MiniGrid's wrappers
work on them; every step's ``info`` says whether the action was ``rejected`` and whether it was
``effective`` (changed the state), and carries ``action_mask`` where the environment knows the
available actions before acting. ``agir.sweep`` runs the experiments of ``agir repro`` on Ray.
"""

from agir._agir import __version__, episode_seed
from agir.envs import AgirEnv, FetchAttrEnv, ForbiddenRoomsEnv, MiniGridEnv, TextWorldEnv, make
from agir.registration import environment_ids, register_envs
from agir.vector import AgirVectorEnv

register_envs()

__all__ = [
    "AgirEnv",
    "AgirVectorEnv",
    "FetchAttrEnv",
    "ForbiddenRoomsEnv",
    "MiniGridEnv",
    "TextWorldEnv",
    "__version__",
    "environment_ids",
    "episode_seed",
    "make",
    "register_envs",
]

"""magnets: Gymnasium-exact native envs (CartPole, MountainCar, MountainCarContinuous, Acrobot,
Pendulum, LunarLander) run in Rust, as ``gymnasium.Env`` and ``gymnasium.vector.VectorEnv``;
and the verification and export of small policies.

    import magnets, gymnasium
    env = magnets.make("CartPole-v1")              # or gymnasium.make("magnets/CartPole-v1")
    envs = magnets.make_vec("LunarLander-v3", 64, num_threads=2)
"""

from __future__ import annotations

import gymnasium as _gym

from . import _native
from ._spec import NAMESPACE
from .env import MagnetsEnv, make
from .tools import export, verify, verify_vnnlib
from .vector import MagnetsVectorEnv, make_vec

__all__ = ["MagnetsEnv", "MagnetsVectorEnv", "make", "make_vec", "verify", "verify_vnnlib", "export", "env_ids"]
__version__ = "0.1.0"


def env_ids() -> list[str]:
    """The Gymnasium ids of every native env (``magnets/<id>`` in Gymnasium's registry)."""
    return [env_id for env_id, _alias in _native.native_envs()]


def _register() -> None:
    for env_id in env_ids():
        probe = MagnetsEnv(env_id)
        name = f"{NAMESPACE}/{env_id}"
        if name in _gym.registry:
            continue
        _gym.register(
            id=name,
            entry_point="magnets.env:MagnetsEnv",
            vector_entry_point="magnets.vector:MagnetsVectorEnv",
            kwargs={"env_id": env_id},
            max_episode_steps=probe.max_episode_steps,
            reward_threshold=probe.reward_threshold,
        )


_register()

"""Stable-Baselines3's ``VecEnv`` over native envs (importable only where SB3 is installed).

    from magnets.sb3 import VecEnv
    model = stable_baselines3.PPO("MlpPolicy", VecEnv("CartPole-v1", 8), ...)
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv as _SB3VecEnv
except ImportError as e:  # pragma: no cover - depends on the machine
    raise ImportError("magnets.sb3 needs Stable-Baselines3: pip install stable-baselines3") from e

from .vector import MagnetsVectorEnv


class VecEnv(_SB3VecEnv):
    """SB3's vector-env interface (``reset() -> obs``, ``step_async``/``step_wait`` with ``dones``
    and per-env ``infos`` carrying ``terminal_observation``, ``TimeLimit.truncated`` and, for
    safety tasks, ``cost``) over a ``MagnetsVectorEnv``. Seeds follow SB3: ``seed(s)`` makes the
    next ``reset`` seed env ``i`` with ``s + i``; rewards are float32 as SB3's own vector envs
    hand them out."""

    def __init__(self, env_id: str, num_envs: int, num_threads: int | None = None, **options: Any):
        self.envs_native = MagnetsVectorEnv(env_id, num_envs, num_threads=num_threads, **options)
        self.render_mode = None
        super().__init__(num_envs, self.envs_native.single_observation_space, self.envs_native.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        """Reset every env with the seeds ``seed()`` set (``None``: its stream continues)."""
        obs, _ = self.envs_native.reset(seed=list(self._seeds))
        self._reset_seeds()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.envs_native.step(self._actions)
        dones = terminated | truncated
        out: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if "cost" in infos:
            for i, c in enumerate(infos["cost"]):
                out[i]["cost"] = float(c)
        if "final_obs" in infos:
            for i in np.flatnonzero(dones):
                out[i]["terminal_observation"] = infos["final_obs"][i]
                out[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        n = len(self._indices(indices))
        return [getattr(self.envs_native, attr_name, None) if attr_name != "render_mode" else None] * n

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        raise AttributeError(f"magnets envs have no settable attribute {attr_name!r}")

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any) -> list[Any]:
        raise AttributeError(f"magnets vector envs do not call per-env methods ({method_name!r})")

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False] * len(self._indices(indices))

    def _indices(self, indices: Any) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return indices

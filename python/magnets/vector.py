"""N native envs as a ``gymnasium.vector.VectorEnv``: one Rust call per step, observations
written straight into numpy arrays, the GIL released while the envs step."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _native
from ._spec import native_id, spaces_of


class MagnetsVectorEnv(VectorEnv):
    """``num_envs`` native envs of one id, stepped on ``num_threads`` threads (``None``: every
    core; a batch too cheap to split steps on the calling thread).

    Autoreset is same-step (``metadata["autoreset_mode"]``): an episode that ends in ``step`` is
    reset in that call; the returned observation is the new episode's first, and
    ``infos["final_obs"][i]`` (where ``infos["_final_obs"][i]``) the ended episode's last.
    ``reset(seed=s)`` seeds env ``i`` with ``s + i``, as Gymnasium's vector envs do. Safety tasks
    (``has_costs``) put every env's step cost in ``infos["cost"]`` (float64, ``infos["_cost"]``
    all true)."""

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, env_id: str, num_envs: int, num_threads: int | None = None, **options: Any):
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive int, got {num_envs!r}")
        if num_threads is not None and (not isinstance(num_threads, (int, np.integer)) or num_threads < 1):
            raise ValueError(f"num_threads must be a positive int or None, got {num_threads!r}")
        self._native = _native.NativeVecEnv(native_id(env_id, options), int(num_envs), num_threads)
        self.has_costs: bool = self._native.has_costs()
        spec, obs_space, act_space = spaces_of(self._native.spec_json())
        self.env_id: str = spec["id"]
        self.max_episode_steps: int | None = spec.get("max_episode_steps")
        self.num_envs = int(num_envs)
        self.single_observation_space = obs_space
        self.single_action_space = act_space
        self.observation_space = batch_space(obs_space, self.num_envs)
        self.action_space = batch_space(act_space, self.num_envs)
        self.metadata = dict(type(self).metadata)
        self._discrete = isinstance(act_space, spaces.Discrete)

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None):
        if options:
            raise ValueError(f"{self.env_id}: vector reset takes no options, got {sorted(options)}")
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)):
            super().reset(seed=int(seed))
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = [None if s is None else int(s) for s in seed]
            if len(seeds) != n:
                raise ValueError(f"{self.env_id}: {len(seeds)} seeds for {n} envs")
        if any(s is not None and s < 0 for s in seeds):
            raise ValueError(f"{self.env_id}: seeds must be non-negative, got {seeds}")
        return self._native.reset(seeds), {}

    def step(self, actions: Any):
        if self._discrete:
            if type(actions) is not np.ndarray or actions.dtype != np.int64:
                actions = _int_actions(self.env_id, actions)
            obs, rewards, terminated, truncated, final, costs = self._native.step_discrete(actions)
        else:
            if type(actions) is not np.ndarray or actions.dtype != np.float32 or not actions.flags.c_contiguous:
                actions = np.ascontiguousarray(actions, dtype=np.float32)
            obs, rewards, terminated, truncated, final, costs = self._native.step_continuous(actions)
        infos: dict[str, Any] = {}
        if costs is not None:
            infos["cost"], infos["_cost"] = costs, np.ones(self.num_envs, dtype=bool)
        if final is None:
            return obs, rewards, terminated, truncated, infos
        ended = terminated | truncated
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in np.flatnonzero(ended):
            final_obs[i] = final[i]
        infos.update({"final_obs": final_obs, "_final_obs": ended, "final_info": {}, "_final_info": ended.copy()})
        return obs, rewards, terminated, truncated, infos

    @property
    def states(self) -> np.ndarray:
        """Every env's internal state, ``(num_envs, state_dim)`` float64."""
        return self._native.states()

    def __repr__(self) -> str:
        return f"MagnetsVectorEnv({self.env_id}, num_envs={self.num_envs})"


def _int_actions(env_id: str, actions: Any) -> np.ndarray:
    """int64 actions from any integer array or sequence; floats are refused, never truncated."""
    a = np.asarray(actions)
    if a.dtype.kind not in "iu":
        raise ValueError(f"{env_id}: discrete actions must be integers, got dtype {a.dtype}")
    return np.ascontiguousarray(a, dtype=np.int64)


def make_vec(env_id: str, num_envs: int, num_threads: int | None = None, **options: Any) -> MagnetsVectorEnv:
    """``num_envs`` native envs of ``env_id`` (id or alias, with Gymnasium's keyword options)
    as one vector env; see ``MagnetsVectorEnv``."""
    return MagnetsVectorEnv(env_id, num_envs, num_threads=num_threads, **options)

"""One native env as a ``gymnasium.Env``."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import gymnasium as gym
from gymnasium import spaces

from . import _native
from ._spec import NAMESPACE, native_id, spaces_of


def _discrete_action(env_id: str, action: Any) -> int:
    """An int from what Gymnasium's ``Discrete`` holds: a Python or numpy integer, or a
    0-d integer array. Floats (NaN included) and bools are refused, never truncated."""
    if isinstance(action, (bool, np.bool_)):
        raise ValueError(f"{env_id}: expected an integer action, got the bool {action!r}")
    if isinstance(action, (int, np.integer)):
        return int(action)
    if isinstance(action, np.ndarray) and action.shape in ((), (1,)) and action.dtype.kind in "iu":
        return int(action.reshape(()))
    shape = getattr(action, "shape", None)
    what = f"an array of shape {shape} and dtype {action.dtype}" if shape is not None else repr(action)
    raise ValueError(f"{env_id}: expected an integer action of a Discrete space, got {what}")


class MagnetsEnv(gym.Env):
    """A native magnets env (Gymnasium-exact dynamics, in Rust) behind Gymnasium's API.

    ``reset(seed=s)`` draws the same initial state as Gymnasium's env reset with ``s``. The env
    applies its own time limit (``max_episode_steps``) and refuses a step after the episode
    ended. ``state`` / ``set_state`` read and place the internal state (``state_layout``). Safety
    tasks (``has_costs``) put the step's cost in ``info["cost"]``, as safety-gymnasium's
    Gymnasium wrapper does."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, env_id: str = "CartPole-v1", render_mode: str | None = None, **options: Any):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array' (frames are drawn headless), got {render_mode!r}")
        self._native = _native.NativeEnv(native_id(env_id, options))
        spec, self.observation_space, self.action_space = spaces_of(self._native.spec_json())
        self.env_id: str = spec["id"]
        self.observation_names: list[str] = spec["observation_names"]
        self.max_episode_steps: int | None = spec.get("max_episode_steps")
        self.reward_threshold: float | None = spec.get("reward_threshold")
        self.state_layout: str = self._native.state_layout()
        self.metadata = {"render_modes": ["rgb_array"], "render_fps": self._native.render_fps()}
        self.render_mode = render_mode
        self._discrete = isinstance(self.action_space, spaces.Discrete)
        self._action_shape = self.action_space.shape
        #: whether ``step``'s info carries ``"cost"`` (Safety Gym's tasks)
        self.has_costs: bool = self._native.has_costs()

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode; ``options={"state": [...]}`` starts it from that internal state."""
        super().reset(seed=seed)
        options = options or {}
        unknown = set(options) - {"state"}
        if unknown:
            raise ValueError(f"{self.env_id}: unknown reset option(s) {sorted(unknown)}; the one option is 'state'")
        obs = self._native.reset(seed)
        if "state" in options:
            obs = self.set_state(options["state"])
        return obs, {}

    def step(self, action: Any):
        if self._discrete:
            obs, reward, cost, terminated, truncated = self._native.step_discrete(_discrete_action(self.env_id, action))
        else:
            a = np.asarray(action, dtype=np.float32)
            if a.shape != self._action_shape:
                raise ValueError(
                    f"{self.env_id}: action has shape {a.shape}, the action space {self.action_space} needs {self._action_shape}"
                )
            obs, reward, cost, terminated, truncated = self._native.step_continuous(np.ascontiguousarray(a))
        return obs, reward, terminated, truncated, ({"cost": cost} if self.has_costs else {})

    def render(self):
        """The frame as an ``(height, width, 3)`` uint8 array (``render_mode="rgb_array"``), drawn
        headless as Gymnasium draws it; ``None`` without a render mode."""
        if self.render_mode is None:
            gym.logger.warn(
                f"{self.env_id}: render() without a render mode; make the env with render_mode='rgb_array'"
            )
            return None
        return self._native.render_rgb()

    @property
    def state(self) -> np.ndarray:
        """The internal state, float64, in ``state_layout`` order (Gymnasium's ``env.unwrapped.state``)."""
        return self._native.state()

    def set_state(self, state: Any) -> np.ndarray:
        """Place the env in ``state`` and start an episode there; returns its observation."""
        s = np.ascontiguousarray(np.asarray(state, dtype=np.float64).reshape(-1))
        return self._native.set_state(s)

    def __repr__(self) -> str:
        return f"MagnetsEnv({self.env_id})"


def make(env_id: str, render_mode: str | None = None, **options: Any) -> MagnetsEnv:
    """A native env by Gymnasium id or alias (``"CartPole-v1"``, ``"cartpole"``,
    ``"magnets/CartPole-v1"``), with Gymnasium's keyword options
    (``make("LunarLander-v3", enable_wind=True)``). The env's ``spec`` is its registration, so
    ``env.spec.make()`` and Gymnasium's checker can remake it."""
    env = MagnetsEnv(env_id, render_mode=render_mode, **options)
    base = env.env_id.split(":", 1)[0]
    try:
        spec = gym.spec(f"{NAMESPACE}/{base}")
    except gym.error.Error:
        spec = None
    if spec is not None:
        env.spec = dataclasses.replace(spec, kwargs={**spec.kwargs, **options})
    return env

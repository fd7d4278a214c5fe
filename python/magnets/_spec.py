"""Ids, options and spaces: how a Python call names a native env, and its Gymnasium spaces."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
from gymnasium import spaces

NAMESPACE = "magnets"


def native_id(env_id: str, options: dict[str, Any]) -> str:
    """The native registry's id for ``env_id`` (a Gymnasium id or alias, optionally
    ``magnets/``-prefixed) with Gymnasium-style keyword options: ``Id:key=value,...``."""
    if not isinstance(env_id, str):
        raise TypeError(f"env id must be a str, got {type(env_id).__name__}")
    base = env_id[len(NAMESPACE) + 1 :] if env_id.startswith(NAMESPACE + "/") else env_id
    if not options:
        return base
    parts = []
    for key, value in options.items():
        if isinstance(value, (bool, np.bool_)):
            text = "true" if value else "false"
        elif isinstance(value, (int, float, np.integer, np.floating)):
            text = repr(float(value)) if isinstance(value, (float, np.floating)) else str(int(value))
        elif isinstance(value, str):
            text = value
        else:
            raise TypeError(f"{base}: option {key}={value!r} must be a bool, number or str")
        if any(c in text for c in ",=:") or any(c in key for c in ",=:"):
            raise ValueError(f"{base}: option {key}={text!r} may not contain ',', '=' or ':'")
        parts.append(f"{key}={text}")
    sep = "," if ":" in base else ":"
    return base + sep + ",".join(parts)


def _bounds(values: list[float | None], fill: float) -> np.ndarray:
    return np.array([fill if v is None else v for v in values], dtype=np.float32)


def _box(data: dict[str, Any]) -> spaces.Box:
    low = _bounds(data["low"], -np.inf)
    high = _bounds(data["high"], np.inf)
    return spaces.Box(low=low, high=high, dtype=np.float32)


def spaces_of(spec_json: str) -> tuple[dict[str, Any], spaces.Box, spaces.Space]:
    """The spec (as a dict), observation space and action space of a native env's spec."""
    spec = json.loads(spec_json)
    obs = _box(spec["observation_space"])
    act = spec["action_space"]
    if act["type"] == "discrete":
        action: spaces.Space = spaces.Discrete(int(act["n"]))
    else:
        action = _box(act)
    return spec, obs, action

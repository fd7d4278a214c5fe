"""The SB3 adapter (only where Stable-Baselines3 is installed): SB3's VecEnv contract over the
native envs — reset returns observations, dones, terminal_observation and TimeLimit.truncated
as SB3's DummyVecEnv over Gymnasium's env gives them, from the same seeds."""

import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3")
import gymnasium as gym  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

from magnets.sb3 import VecEnv  # noqa: E402


def test_matches_dummy_vec_env_over_gymnasium():
    n = 4
    ours = VecEnv("CartPole-v1", n)
    theirs = DummyVecEnv([lambda: gym.make("CartPole-v1") for _ in range(n)])
    ours.seed(3)
    theirs.seed(3)
    np.testing.assert_array_equal(ours.reset(), theirs.reset())
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(400):
        a = rng.integers(0, 2, size=n)
        o1, r1, d1, i1 = ours.step(a)
        o2, r2, d2, i2 = theirs.step(a)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(d1, d2)
        for k in np.flatnonzero(d2):
            ended += 1
            np.testing.assert_array_equal(i1[k]["terminal_observation"], i2[k]["terminal_observation"])
            assert i1[k]["TimeLimit.truncated"] == i2[k]["TimeLimit.truncated"]
    assert ended > 0

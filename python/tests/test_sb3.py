"""The SB3 adapter: SB3's VecEnv contract over the native envs — reset returns observations,
dones, terminal_observation and TimeLimit.truncated as SB3's DummyVecEnv over Gymnasium's env
gives them, from the same seeds — and a render followed by SB3's PPO in one process. Skipped
where Stable-Baselines3 is not installed, except under MAGNETS_REQUIRE_SB3=1 (CI installs it)."""

import os
import subprocess
import sys

import numpy as np
import pytest

if os.environ.get("MAGNETS_REQUIRE_SB3") == "1":
    import stable_baselines3 as sb3  # noqa: F401 - required: a missing SB3 fails here
else:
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


RENDER_THEN_PPO = """
import gymnasium as gym
import magnets
env = gym.make("magnets/LunarLander-v3", render_mode="rgb_array")
env.reset(seed=0)
frame = env.render()
from stable_baselines3 import PPO
from magnets.sb3 import VecEnv
model = PPO("MlpPolicy", VecEnv("CartPole-v1", 2), n_steps=32, batch_size=32, n_epochs=1, device="cpu", seed=0)
model.learn(64)
print("done", frame.shape, model.num_timesteps)
"""


def test_a_render_then_sb3_ppo_runs_in_one_process():
    """A frame drawn, then SB3's PPO built and trained: constructing its Adam imports
    torch._dynamo and with it triton's LLVM, which crashed a process where the wgpu renderer
    had loaded Mesa's llvmpipe. Python's frames are drawn on the CPU, so nothing of Mesa is
    loaded. In a child process, so that a crash fails this test instead of ending pytest."""
    r = subprocess.run([sys.executable, "-c", RENDER_THEN_PPO], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, f"exit {r.returncode}: {r.stderr[-2000:]}"
    assert r.stdout.split() == ["done", "(400,", "600,", "3)", "64"], r.stdout

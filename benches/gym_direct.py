"""Python's own speed on an env: stepped with random actions (drawn before timing) through
`env.step`, autoresetting, as benches/gym_bridge.rs and benches/envs.rs do. The default is the
env the bridge benchmarks; `--env LunarLander-v3` is Box2D's LunarLander against ours
(`cargo bench --bench envs -- env_step/LunarLander`).

python3 benches/gym_direct.py [--env InvertedPendulum-v5] [--seconds 5]
"""
import argparse
import time

import gymnasium as gym
import numpy as np

parser = argparse.ArgumentParser()
parser.add_argument("--env", default="InvertedPendulum-v5")
parser.add_argument("--seconds", type=float, default=5.0)
args = parser.parse_args()

env = gym.make(args.env)
env.reset(seed=0)
rng = np.random.default_rng(0)
if isinstance(env.action_space, gym.spaces.Discrete):
    actions = [int(a) for a in rng.integers(env.action_space.n, size=4096)]
else:
    low, high = env.action_space.low, env.action_space.high
    actions = [rng.uniform(low, high).astype(np.float32) for _ in range(4096)]
steps, start = 0, time.perf_counter()
while time.perf_counter() - start < args.seconds:
    for a in actions[:1024]:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
        steps += 1
print(f"{args.env}: {steps / (time.perf_counter() - start):.4g} steps/s (Python, env.step directly)")

"""SB3 PPO trained on magnets.sb3.VecEnv (CartPole-v1, rl-zoo's hyperparameters), evaluated
over 100 deterministic episodes from seeds 1_000_000.. on our env; the goal is 475.

    pip install ./python stable-baselines3
    python3 benches/python/sb3_on_magnets.py [--seed 0] [--timesteps 100000]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from stable_baselines3 import PPO

import magnets
from magnets.sb3 import VecEnv


def linear(start: float):
    return lambda progress: progress * start


def rl_zoo_ppo(env, seed: int) -> PPO:
    """rl-baselines3-zoo's CartPole-v1 PPO settings (hyperparams/ppo.yml)."""
    return PPO("MlpPolicy", env, n_steps=32, batch_size=256, gae_lambda=0.8, gamma=0.98, n_epochs=20,
               ent_coef=0.0, learning_rate=linear(0.001), clip_range=linear(0.2), seed=seed, verbose=0)


def evaluate(predict, env_id: str, episodes: int = 100, first_seed: int = 1_000_000) -> tuple[float, float]:
    env = magnets.make(env_id)
    returns = []
    for e in range(episodes):
        obs, _ = env.reset(seed=first_seed + e)
        total, done = 0.0, False
        while not done:
            obs, r, t, u, _ = env.step(predict(obs))
            total += r
            done = t or u
        returns.append(total)
    return float(np.mean(returns)), float(np.std(returns))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--timesteps", type=int, default=100_000)
    p.add_argument("--json")
    a = p.parse_args()
    env = VecEnv("CartPole-v1", 8)
    env.seed(a.seed)
    model = rl_zoo_ppo(env, a.seed)
    t = time.perf_counter()
    model.learn(total_timesteps=a.timesteps)
    wall = time.perf_counter() - t
    mean, std = evaluate(lambda o: int(model.predict(o, deterministic=True)[0]), "CartPole-v1")
    out = {"env": "CartPole-v1", "seed": a.seed, "timesteps": a.timesteps, "train_s": wall, "return_mean": mean,
           "return_std": std, "reached_475": mean >= 475}
    print(json.dumps(out))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()

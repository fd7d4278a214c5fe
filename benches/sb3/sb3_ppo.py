#!/usr/bin/env python3
"""Stable-Baselines3 PPO with rl-baselines3-zoo's settings, timed the way `magnets train
--eval-every` times ours: training wall time only (evaluation paused out of the clock), and
the first evaluation whose 100-episode deterministic mean reaches the env's threshold.

    pip install stable-baselines3 gymnasium
    python3 benches/sb3/sb3_ppo.py --env CartPole-v1 --seed 0 --eval-every 2048
    python3 benches/sb3/sb3_ppo.py --env MountainCar-v0 --seed 0 --activation relu

Prints one JSON line: {"env", "seed", "steps", "train_s", "solved_at_steps", "solved_at_s",
"final_mean", "evals": [[steps, train_s, mean], ...]}. `benches/ppo_vs_sb3.sh` runs this and
`magnets train` side by side.
"""
import argparse
import json
import time

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize


def linear(v):
    return lambda progress: progress * v


# rl-baselines3-zoo hyperparams/ppo.yml
ZOO = {
    "CartPole-v1": dict(
        n_envs=8, steps=1e5, normalize=False,
        kw=dict(n_steps=32, batch_size=256, gae_lambda=0.8, gamma=0.98, n_epochs=20, ent_coef=0.0,
                learning_rate=linear(0.001), clip_range=linear(0.2)),
    ),
    "Acrobot-v1": dict(
        n_envs=16, steps=1e6, normalize=True,
        kw=dict(n_steps=256, gae_lambda=0.94, gamma=0.99, n_epochs=4, ent_coef=0.0),
    ),
    # rl-zoo's LunarLander-v2 settings (v3 is v2 with Gymnasium's fixes)
    "LunarLander-v3": dict(
        n_envs=16, steps=1e6, normalize=False,
        kw=dict(n_steps=1024, batch_size=64, gae_lambda=0.98, gamma=0.999, n_epochs=4, ent_coef=0.01),
    ),
    "MountainCar-v0": dict(
        n_envs=16, steps=1e6, normalize=True,
        kw=dict(n_steps=16, gae_lambda=0.98, gamma=0.99, n_epochs=4, ent_coef=0.0),
        norm_reward=False,
    ),
    "MountainCarContinuous-v0": dict(
        n_envs=1, steps=2e4, normalize=True,
        kw=dict(batch_size=256, n_steps=8, gamma=0.9999, learning_rate=7.77e-05, ent_coef=0.00429, clip_range=0.1,
                n_epochs=10, gae_lambda=0.9, max_grad_norm=5, vf_coef=0.19, use_sde=True),
        policy_kwargs=dict(log_std_init=-3.29, ortho_init=False),
    ),
}


def evaluate(model, env_id, episodes, obs_norm):
    """Mean return of `episodes` deterministic episodes, run side by side (one batched predict
    per step, so that evaluating costs little next to training)."""
    envs = [gym.make(env_id) for _ in range(episodes)]
    obs = np.stack([e.reset(seed=10_000 + i)[0] for i, e in enumerate(envs)])
    returns = np.zeros(episodes)
    alive = np.ones(episodes, dtype=bool)
    while alive.any():
        o = obs_norm.normalize_obs(obs) if obs_norm is not None else obs
        actions, _ = model.predict(o, deterministic=True)
        for i in np.flatnonzero(alive):
            a = int(actions[i]) if np.ndim(actions[i]) == 0 else actions[i]
            ob, r, te, tr, _ = envs[i].step(a)
            obs[i] = ob
            returns[i] += r
            if te or tr:
                alive[i] = False
    return float(returns.mean())


class TimedEval(BaseCallback):
    def __init__(self, env_id, every, episodes, threshold, stop_when_solved=False):
        super().__init__()
        self.env_id, self.every, self.episodes, self.threshold = env_id, every, episodes, threshold
        self.stop_when_solved = stop_when_solved
        self.next_eval = every
        self.paused = 0.0
        self.t0 = None
        self.evals = []
        self.solved = None

    def _on_training_start(self):
        self.t0 = time.perf_counter()

    def train_s(self):
        return time.perf_counter() - self.t0 - self.paused

    def _on_step(self):
        if self.num_timesteps >= self.next_eval:
            self.next_eval += self.every
            t = self.train_s()
            e0 = time.perf_counter()
            norm = self.model.get_vec_normalize_env()
            mean = evaluate(self.model, self.env_id, self.episodes, norm)
            self.paused += time.perf_counter() - e0
            self.evals.append([self.num_timesteps, round(t, 3), mean])
            if self.solved is None and mean >= self.threshold:
                self.solved = (self.num_timesteps, t)
                if self.stop_when_solved:
                    return False
        return True


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--env", default="CartPole-v1", choices=sorted(ZOO))
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--steps", type=float, default=None)
    p.add_argument("--eval-every", type=int, default=2048)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--activation", choices=["tanh", "relu"], default="tanh")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--stop-when-solved", action="store_true", help="end training at the first evaluation at the threshold")
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    z = ZOO[a.env]
    steps = int(a.steps or z["steps"])
    threshold = gym.spec(a.env).reward_threshold
    venv = make_vec_env(a.env, n_envs=z["n_envs"], seed=a.seed)
    if z["normalize"]:
        venv = VecNormalize(venv, norm_obs=True, norm_reward=z.get("norm_reward", True))
    act = torch.nn.Tanh if a.activation == "tanh" else torch.nn.ReLU
    model = PPO("MlpPolicy", venv, seed=a.seed, device="cpu", policy_kwargs=dict(activation_fn=act, **z.get("policy_kwargs", {})), **z["kw"])
    cb = TimedEval(a.env, a.eval_every, a.episodes, threshold, a.stop_when_solved)
    model.learn(total_timesteps=steps, callback=cb)
    train_s = cb.train_s()
    norm = model.get_vec_normalize_env()
    print(json.dumps({
        "env": a.env, "seed": a.seed, "activation": a.activation, "steps": steps, "train_s": round(train_s, 3),
        "solved_at_steps": cb.solved[0] if cb.solved else None,
        "solved_at_s": round(cb.solved[1], 3) if cb.solved else None,
        "final_mean": None if a.stop_when_solved else evaluate(model, a.env, a.episodes, norm),
        "evals": cb.evals,
    }))


if __name__ == "__main__":
    main()

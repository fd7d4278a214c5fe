"""A teacher trained elsewhere: SB3 PPO on CartPole-v1 (rl-zoo's settings, ReLU layers so that
the verifier reads it; SB3's default Tanh is not piecewise linear), exported to ONNX with
torch.onnx.export, its return measured on our env. The ONNX file then goes through
`magnets eval / verify / export --policy teacher.onnx` and `magnets pipeline cartpole --teacher`.

    pip install ./python stable-baselines3 onnx
    python3 benches/python/sb3_teacher.py --out runs/teacher [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import torch
from stable_baselines3 import PPO

from sb3_on_magnets import evaluate, linear
from magnets.sb3 import VecEnv


def export_onnx(model: PPO, path: Path) -> None:
    """The five lines: the deterministic actor (features -> policy MLP -> action logits)."""
    p = model.policy
    actor = torch.nn.Sequential(p.features_extractor, p.mlp_extractor.policy_net, p.action_net).eval()
    obs = torch.zeros(1, *model.observation_space.shape)
    torch.onnx.export(actor, obs, str(path), input_names=["obs"], output_names=["logits"],
                      dynamic_axes={"obs": {0: "batch"}}, dynamo=False)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--timesteps", type=int, default=100_000)
    p.add_argument("--out", default="runs/teacher")
    a = p.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    env = VecEnv("CartPole-v1", 8)
    env.seed(a.seed)
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=256, gae_lambda=0.8, gamma=0.98, n_epochs=20,
                ent_coef=0.0, learning_rate=linear(0.001), clip_range=linear(0.2), seed=a.seed, verbose=0,
                policy_kwargs={"activation_fn": torch.nn.ReLU})
    t = time.perf_counter()
    model.learn(total_timesteps=a.timesteps)
    wall = time.perf_counter() - t
    onnx_path = out / "sb3_ppo_cartpole.onnx"
    export_onnx(model, onnx_path)
    mean, std = evaluate(lambda o: int(model.predict(o, deterministic=True)[0]), "CartPole-v1")
    summary = {"env": "CartPole-v1", "algo": "sb3 PPO (rl-zoo settings, ReLU)", "seed": a.seed, "train_s": wall,
               "return_mean": mean, "return_std": std, "onnx": str(onnx_path)}
    (out / "teacher.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps(summary))


if __name__ == "__main__":
    main()

"""Export a Stable-Baselines3 PPO policy's actor to ONNX the way SB3's documentation does
(torch.onnx.export of extract_features -> mlp_extractor.forward_actor -> action_net), and print
SB3's own action logits on the given points.

argv: out.onnx points.json; needs stable-baselines3 (and torch); exits 3 when missing. The policy
is an untrained PPO MlpPolicy for CartPole-v1 with ReLU activations (SB3's default Tanh is not a
ReLU network: our reader refuses it by name), seeded."""
import json
import sys

try:
    import numpy as np
    import torch
    from stable_baselines3 import PPO
except ImportError as e:
    print(f"missing Python package: {e.name} (pip install stable-baselines3)", file=sys.stderr)
    sys.exit(3)


class Actor(torch.nn.Module):
    def __init__(self, policy):
        super().__init__()
        self.policy = policy

    def forward(self, obs):
        features = self.policy.extract_features(obs)
        latent = self.policy.mlp_extractor.forward_actor(features)
        return self.policy.action_net(latent)


model = PPO("MlpPolicy", "CartPole-v1", seed=3, device="cpu",
            policy_kwargs=dict(activation_fn=torch.nn.ReLU, net_arch=dict(pi=[64, 64], vf=[64, 64])))
actor = Actor(model.policy).eval()
torch.onnx.export(actor, torch.zeros(1, 4), sys.argv[1], dynamo=False, input_names=["obs"], output_names=["logits"],
                  dynamic_axes={"obs": {0: "batch"}, "logits": {0: "batch"}}, opset_version=17)
points = np.asarray(json.load(open(sys.argv[2])), dtype=np.float32)
with torch.no_grad():
    dist = model.policy.get_distribution(torch.from_numpy(points))
    logits = dist.distribution.logits - dist.distribution.logits.logsumexp(-1, keepdim=True)
    raw = actor(torch.from_numpy(points))
for row, lg in zip(raw.numpy(), logits.numpy()):
    print(" ".join(repr(float(v)) for v in row), "|", " ".join(repr(float(v)) for v in lg))

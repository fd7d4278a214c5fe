"""Return of an exported policy.py in Gymnasium itself (an independent check of the program).

usage: python3 gym_eval_python_policy.py runs/cartpole-s0/export/policy.py CartPole-v1 [episodes] [first_seed]
Needs `pip install gymnasium`. Episode e starts from env.reset(seed=first_seed + e), as
`magnets eval --seed` does (the reset streams differ: Gymnasium's numpy RNG, not ours)."""
import importlib.util
import statistics
import sys

import gymnasium as gym

spec = importlib.util.spec_from_file_location("policy", sys.argv[1])
policy = importlib.util.module_from_spec(spec)
spec.loader.exec_module(policy)
env = gym.make(sys.argv[2])
episodes = int(sys.argv[3]) if len(sys.argv) > 3 else 100
first = int(sys.argv[4]) if len(sys.argv) > 4 else 1_000_000
returns = []
for e in range(episodes):
    obs, _ = env.reset(seed=first + e)
    total, done = 0.0, False
    while not done:
        obs, r, term, trunc, _ = env.step(policy.get_action([float(v) for v in obs]))
        total += float(r)
        done = term or trunc
    returns.append(total)
print(f"{sys.argv[2]}: {statistics.mean(returns):.2f} ± {statistics.pstdev(returns):.2f} over {episodes} episodes (Gymnasium {gym.__version__})")

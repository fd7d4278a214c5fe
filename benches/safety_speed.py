"""Safety Gym's Goal tasks (Point and Car): safety-gymnasium 1.0.0 (MuJoCo) against ours, side by side in one
run, one core each, uniform-random actions with autoreset.

safety-gymnasium imports only under Python 3.10 here:
    PYENV_VERSION=3.10.13 python3.10 -m venv V && V/bin/pip install safety-gymnasium==1.0.0
    cargo build --release
    V/bin/python benches/safety_speed.py [--seconds 10] [--levels 0 1 2] [--robots point car]
Prints one line per task: both steps/s and their ratio (ours: `magnets bench envs --env ...`,
one env on one thread)."""
import argparse
import json
import os
import subprocess
import time

import numpy as np
import safety_gymnasium

HERE = os.path.dirname(os.path.abspath(__file__))
BINARY = os.path.join(HERE, "..", "target", "release", "magnets")


def theirs(task_id: str, seconds: float) -> float:
    env = safety_gymnasium.make(task_id)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = [rng.uniform(-1.0, 1.0, 2) for _ in range(1024)]
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for a in actions:
            _, _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
            steps += 1
    return steps / (time.perf_counter() - start)


def ours(alias: str, seconds: float) -> float:
    out = subprocess.run(
        [BINARY, "bench", "envs", "--env", alias, "--seconds", str(seconds), "--json"],
        check=True, capture_output=True, text=True,
    ).stdout
    rows = [json.loads(line) for line in out.splitlines() if line.strip()]
    return next(r["steps_per_s"] for r in rows if r["threads"] == 1 and r["num_envs"] == 1)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--levels", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--robots", nargs="+", default=["point", "car"], choices=["point", "car"])
    args = parser.parse_args()
    for robot in args.robots:
        for level in args.levels:
            task_id = f"Safety{robot.capitalize()}Goal{level}-v0"
            t = theirs(task_id, args.seconds)
            o = ours(f"{robot}-goal{level}", args.seconds)
            print(f"{task_id}: safety-gymnasium {t:.4g} steps/s, ours {o:.4g} steps/s: {o / t:.0f}x", flush=True)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Time to a CartPole solve: `magnets train` against Stable-Baselines3 PPO, same settings
(rl-baselines3-zoo's CartPole hyperparameters: 8 envs x 32 steps, batch 256, 20 epochs, gamma
0.98, lambda 0.8, linear lr 1e-3 and clip 0.2, 1e5 steps), same evaluation (100 deterministic
episodes every 2048 steps, left out of the training clock), same threads (2).

    cargo build --release
    pip install stable-baselines3 gymnasium
    python3 benches/sb3/compare_cartpole.py --seeds 0 1 2

"first" is the first evaluation with mean >= 475, "stable" the first after which every
evaluation stays >= 475, "1e5" the whole run; seconds are training wall time.
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def milestones(evals, total_s, threshold=475.0):
    """evals: [(steps, seconds, mean)] -> (first, stable) as (steps, seconds) or None."""
    first = next(((s, t) for s, t, m in evals if m >= threshold), None)
    stable = None
    for i, (s, t, m) in enumerate(evals):
        if all(e[2] >= threshold for e in evals[i:]):
            stable = (s, t)
            break
    return first, stable, total_s


def run_magnets(binary, seed, every, threads):
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
        subprocess.run(
            [binary, "train", "cartpole", "--seed", str(seed), "--out", d, "--eval-every", str(every)],
            check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )
        with open(os.path.join(d, "eval.csv")) as f:
            evals = [(int(r["steps"]), float(r["wall_s"]), float(r["mean"])) for r in csv.DictReader(f)]
        with open(os.path.join(d, "metrics.csv")) as f:
            total_s = float(list(csv.DictReader(f))[-1]["wall_s"])
    # metrics.csv's wall_s counts the periodic evaluations out too
    return milestones(evals, total_s)


def run_sb3(seed, every, threads):
    out = subprocess.run(
        [sys.executable, os.path.join(HERE, "sb3_ppo.py"), "--env", "CartPole-v1", "--seed", str(seed),
         "--eval-every", str(every), "--threads", str(threads)],
        check=True, capture_output=True, text=True,
    ).stdout
    r = json.loads(out.strip().splitlines()[-1])
    return milestones([tuple(e) for e in r["evals"]], r["train_s"])


def fmt(m):
    return "never" if m is None else f"{m[1]:.2f} s ({m[0]} steps)"


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--every", type=int, default=2048)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "magnets"))
    a = p.parse_args()
    rows = []
    print("| seed | framework | first >= 475 | stable >= 475 | 1e5 steps |")
    print("|---|---|---|---|---|")
    for seed in a.seeds:
        for name, fn in [("magnets", lambda s: run_magnets(a.binary, s, a.every, a.threads)),
                         ("SB3", lambda s: run_sb3(s, a.every, a.threads))]:
            first, stable, total = fn(seed)
            rows.append((name, first, stable, total))
            print(f"| {seed} | {name} | {fmt(first)} | {fmt(stable)} | {total:.2f} s |", flush=True)
    for which, idx in [("first", 1), ("stable", 2), ("1e5", 3)]:
        def med(name):
            v = [r[idx] if idx == 3 else (r[idx][1] if r[idx] else float("nan")) for r in rows if r[0] == name]
            return statistics.median(v)
        m, s = med("magnets"), med("SB3")
        print(f"median {which}: magnets {m:.2f} s, SB3 {s:.2f} s, ratio {s / m:.1f}x")


if __name__ == "__main__":
    main()

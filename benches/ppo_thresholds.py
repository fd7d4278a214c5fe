#!/usr/bin/env python3
"""The PPO threshold table: every env's default settings (assets/<env>.toml), seeds 0-2, the
original policy and the modified one (Layer-M of the env's default size), each evaluated over
100 deterministic episodes with `magnets eval`.

    cargo build --release
    python3 benches/ppo_thresholds.py [--envs cartpole acrobot ...] [--seeds 0 1 2] [--out runs/thresholds]

Writes OUT/thresholds.json and OUT/thresholds.md and prints the table: per run the mean and std
of the return, pass/fail against the threshold, env steps and training wall time.
"""
import argparse
import csv
import json
import os
import subprocess
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
THRESHOLDS = {
    "cartpole": 475.0, "acrobot": -100.0, "mountaincar-continuous": 90.0, "pendulum": -200.0,
    "mountaincar": -110.0, "lunarlander": 200.0, "lunarlander-continuous": 200.0,
}


def layer_m(env):
    with open(os.path.join(ROOT, "assets", f"{env}.toml"), "rb") as f:
        return tomllib.load(f)["magnets"]["layer_m"]


def run(binary, env, seed, m, out, config=None):
    d = os.path.join(out, f"{env}-s{seed}-m{m}")
    cmd = [binary, "train", env, "--seed", str(seed), "--out", d]
    if m:
        cmd += ["--layer-m", str(m)]
    if config:
        cmd += ["--config", config]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(d, "metrics.csv")) as f:
        last = list(csv.DictReader(f))[-1]
    r = json.loads(subprocess.run(
        [binary, "eval", env, "--policy", os.path.join(d, "policy.json"), "--episodes", "100", "--json"],
        check=True, capture_output=True, text=True).stdout)
    return {"env": env, "seed": seed, "layer_m": m, "mean": r["mean"], "std": r["std"],
            "threshold": THRESHOLDS[env], "passed": r["mean"] >= THRESHOLDS[env],
            "steps": int(last["steps"]), "wall_s": float(last["wall_s"])}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--envs", nargs="+", default=list(THRESHOLDS))
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--out", default=os.path.join(ROOT, "runs", "thresholds"))
    p.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "magnets"))
    p.add_argument("--config", help="a TOML file of overrides (e.g. while tuning)")
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rows = []
    lines = ["| env | policy | seed | mean ± std (100 episodes) | threshold | passed | steps | wall s |",
             "|---|---|---|---|---|---|---|---|"]
    print("\n".join(lines), flush=True)
    for env in a.envs:
        for m in [0, layer_m(env)]:
            for seed in a.seeds:
                r = run(a.binary, env, seed, m, a.out, a.config)
                rows.append(r)
                policy = f"modified (Layer-M {m})" if m else "original"
                line = (f"| {env} | {policy} | {seed} | {r['mean']:.2f} ± {r['std']:.2f} | {r['threshold']:g} | "
                        f"{'yes' if r['passed'] else 'NO'} | {r['steps']} | {r['wall_s']:.1f} |")
                lines.append(line)
                print(line, flush=True)
                with open(os.path.join(a.out, "thresholds.json"), "w") as f:
                    json.dump(rows, f, indent=1)
    with open(os.path.join(a.out, "thresholds.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"{sum(r['passed'] for r in rows)} of {len(rows)} runs reach their threshold")


if __name__ == "__main__":
    main()

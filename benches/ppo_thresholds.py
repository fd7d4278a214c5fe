#!/usr/bin/env python3
"""The threshold table: every env's default settings (assets/<env>.toml) on the given seeds —
the original policy, the modified one (Layer-M of the env's default size) and its MAGNets
(`magnets distill`), each scored over 100 deterministic episodes on the seeds the pipeline
reports on (1,000,000..) with `magnets eval`.

    cargo build --release
    python3 benches/ppo_thresholds.py [--envs cartpole acrobot ...] [--seeds 10 11 ... 19] [--out runs/thresholds]
    python3 benches/ppo_thresholds.py --envs acrobot --out runs/thresholds --score-only --episodes 1000

A run passes when the original and the modified policy reach the env's threshold and the MAGNets
return is within 5 % of the modified policy's: at most 5 % of |modified| below it (a MAGNets policy
that returns more keeps the return). Pendulum has no Gymnasium threshold: -200 here.
Writes OUT/thresholds.json and OUT/thresholds.md (thresholds-<N>ep.* with --episodes N) and prints
the table as it goes.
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
REPORT_SEED = 1_000_000


def layer_m(env):
    with open(os.path.join(ROOT, "assets", f"{env}.toml"), "rb") as f:
        return tomllib.load(f)["magnets"]["layer_m"]


EPISODES = 100


def score(binary, env, policy):
    r = json.loads(subprocess.run(
        [binary, "eval", env, "--policy", policy, "--episodes", str(EPISODES), "--seed", str(REPORT_SEED), "--json"],
        check=True, capture_output=True, text=True).stdout)
    return r["mean"]


def train(binary, env, seed, m, d, config):
    cmd = [binary, "train", env, "--seed", str(seed), "--out", d]
    if m:
        cmd += ["--layer-m", str(m)]
    if config:
        cmd += ["--config", config]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return trained(d)


def trained(d):
    with open(os.path.join(d, "metrics.csv")) as f:
        last = list(csv.DictReader(f))[-1]
    return int(last["steps"]), float(last["wall_s"])


def run(binary, env, seed, out, config=None, score_only=False):
    base = os.path.join(out, f"{env}-s{seed}")
    m = layer_m(env)
    if score_only:
        (steps, secs), (_, secs_mod) = trained(base + "-original"), trained(base + "-modified")
    else:
        steps, secs = train(binary, env, seed, 0, base + "-original", config)
        _, secs_mod = train(binary, env, seed, m, base + "-modified", config)
        distill = [binary, "distill", env, "--policy", os.path.join(base + "-modified", "policy.json"),
                   "--seed", str(seed), "--out", base + "-magnets"]
        if config:
            distill += ["--config", config]
        subprocess.run(distill, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    r = {
        "env": env, "seed": seed, "layer_m": m, "threshold": THRESHOLDS[env], "episodes": EPISODES, "steps": steps,
        "wall_s": secs + secs_mod,
        "original": score(binary, env, os.path.join(base + "-original", "policy.json")),
        "modified": score(binary, env, os.path.join(base + "-modified", "policy.json")),
        "magnets": score(binary, env, os.path.join(base + "-magnets", "magnets.json")),
    }
    r["magnets_within_5pct"] = r["magnets"] >= r["modified"] - 0.05 * abs(r["modified"])
    r["passed"] = r["original"] >= r["threshold"] and r["modified"] >= r["threshold"] and r["magnets_within_5pct"]
    return r


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--envs", nargs="+", default=list(THRESHOLDS))
    p.add_argument("--seeds", type=int, nargs="+", default=list(range(10, 20)))
    p.add_argument("--out", default=os.path.join(ROOT, "runs", "thresholds"))
    p.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "magnets"))
    p.add_argument("--config", help="a TOML file of overrides (e.g. while tuning)")
    p.add_argument("--episodes", type=int, default=100,
                   help="evaluation episodes per policy (100: the pipeline's; Acrobot's 100-episode mean has a "
                        "standard error of 2-3.5, near the 5 %% margin)")
    p.add_argument("--score-only", action="store_true",
                   help="score the policies already in OUT (after a run) instead of training them again")
    a = p.parse_args()
    global EPISODES
    EPISODES = a.episodes
    suffix = "" if a.episodes == 100 else f"-{a.episodes}ep"
    os.makedirs(a.out, exist_ok=True)
    rows = []
    lines = ["| env | seed | original | modified | MAGNets | threshold | passed | steps | train s (both) |",
             "|---|---|---|---|---|---|---|---|---|"]
    print("\n".join(lines), flush=True)
    for env in a.envs:
        for seed in a.seeds:
            r = run(a.binary, env, seed, a.out, a.config, a.score_only)
            rows.append(r)
            mark = "yes" if r["passed"] else "NO" + ("" if r["magnets_within_5pct"] else " (MAGNets)")
            line = (f"| {env} | {seed} | {r['original']:.2f} | {r['modified']:.2f} | {r['magnets']:.2f} | "
                    f"{r['threshold']:g} | {mark} | {r['steps']} | {r['wall_s']:.1f} |")
            lines.append(line)
            print(line, flush=True)
            with open(os.path.join(a.out, f"thresholds{suffix}.json"), "w") as f:
                json.dump(rows, f, indent=1)
        done = [r for r in rows if r["env"] == env]
        summary = f"| {env} | all | | | | | {sum(r['passed'] for r in done)} of {len(done)} | | |"
        lines.append(summary)
        print(summary, flush=True)
    with open(os.path.join(a.out, f"thresholds{suffix}.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"{sum(r['passed'] for r in rows)} of {len(rows)} runs pass")


if __name__ == "__main__":
    main()

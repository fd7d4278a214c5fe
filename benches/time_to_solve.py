#!/usr/bin/env python3
"""Time to solve: wall time from the start of training until the deterministic policy first
reaches the env's threshold over 100 evaluation episodes (evaluation time left out, for both
sides alike), `magnets train --eval-every N --stop-when-solved` against Stable-Baselines3 PPO
with rl-baselines3-zoo's settings for the env (benches/sb3/sb3_ppo.py), seed by seed, one run
side by side on this machine; the median over the seeds and its ratio.

    cargo build --release
    pip install stable-baselines3
    python3 benches/time_to_solve.py --envs cartpole lunarlander --seeds 0 1 2 3 4
    python3 benches/time_to_solve.py --envs cartpole --seeds 10 11 12 --ours-only --config my.toml

    python3 benches/time_to_solve.py --results        # all four envs, seeds 0-4: benches/results/time_to_solve.json

Writes OUT/time_to_solve.json and OUT/time_to_solve.md (with --results, the results file and its
rendering instead of OUT's Markdown). A run that never reaches the threshold
within its step budget counts as its whole training time and is marked "never"; the median then
says so too.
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
ROOT = os.path.dirname(HERE)
ENVS = {
    # alias: (Gymnasium id, threshold, evaluation every N steps)
    "cartpole": ("CartPole-v1", 475.0, 2048),
    "acrobot": ("Acrobot-v1", -100.0, 8192),
    "lunarlander": ("LunarLander-v3", 200.0, 32768),
    "mountaincar-continuous": ("MountainCarContinuous-v0", 90.0, 2048),
}


def ours(binary, alias, seed, every, config, threads):
    with tempfile.TemporaryDirectory() as d:
        cmd = [binary, "train", alias, "--seed", str(seed), "--out", d, "--eval-every", str(every), "--stop-when-solved"]
        if config:
            cmd += ["--config", config]
        env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
        subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(os.path.join(d, "eval.csv")) as f:
            evals = [(int(r["steps"]), float(r["wall_s"]), float(r["mean"])) for r in csv.DictReader(f)]
        with open(os.path.join(d, "metrics.csv")) as f:
            last = list(csv.DictReader(f))[-1]
    return evals, float(last["wall_s"])


def sb3(gym_id, seed, every, threads):
    out = subprocess.run(
        [sys.executable, os.path.join(HERE, "sb3", "sb3_ppo.py"), "--env", gym_id, "--seed", str(seed),
         "--eval-every", str(every), "--threads", str(threads), "--stop-when-solved"],
        check=True, capture_output=True, text=True,
    ).stdout
    r = json.loads(out.strip().splitlines()[-1])
    return [tuple(e) for e in r["evals"]], r["train_s"]


def solve(evals, total_s, threshold):
    """(seconds, steps, solved) of the first evaluation at the threshold, else the whole run."""
    for steps, secs, mean in evals:
        if mean >= threshold:
            return secs, steps, True
    return total_s, evals[-1][0] if evals else 0, False


def fmt(r):
    s, steps, ok = r
    return f"{s:.2f} s ({steps} steps)" if ok else f"never ({s:.1f} s, {steps} steps)"


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--envs", nargs="+", default=list(ENVS), choices=list(ENVS))
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--config", help="a TOML file of [ppo] overrides for our side")
    p.add_argument("--ours-only", action="store_true", help="skip SB3 (e.g. while tuning our defaults)")
    p.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "magnets"))
    p.add_argument("--out", default=os.path.join(ROOT, "runs", "time_to_solve"))
    p.add_argument("--results", action="store_true", help="write benches/results/time_to_solve.json and its rendering")
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rows, lines = [], ["| env | seed | magnets | SB3 (rl-zoo) |", "|---|---|---|---|"]
    print("\n".join(lines), flush=True)
    for alias in a.envs:
        gym_id, threshold, every = ENVS[alias]
        for seed in a.seeds:
            r_ours = solve(*ours(a.binary, alias, seed, every, a.config, a.threads), threshold)
            r_sb3 = None if a.ours_only else solve(*sb3(gym_id, seed, every, a.threads), threshold)
            rows.append({"env": alias, "seed": seed, "magnets": r_ours, "sb3": r_sb3})
            line = f"| {alias} | {seed} | {fmt(r_ours)} | {'-' if r_sb3 is None else fmt(r_sb3)} |"
            lines.append(line)
            print(line, flush=True)
        med = lambda side: statistics.median(r[side][0] for r in rows if r["env"] == alias)
        unsolved = lambda side: sum(not r[side][2] for r in rows if r["env"] == alias)
        m = med("magnets")
        summary = f"| {alias} | median | {m:.2f} s ({unsolved('magnets')} unsolved) |"
        if not a.ours_only:
            s = med("sb3")
            summary += f" {s:.2f} s ({unsolved('sb3')} unsolved): **{s / m:.1f}x** |"
        else:
            summary += " - |"
        lines.append(summary)
        print(summary, flush=True)
        with open(os.path.join(a.out, "time_to_solve.json"), "w") as f:
            json.dump(rows, f, indent=1)
    with open(os.path.join(a.out, "time_to_solve.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    if a.results:
        write(rows, a)


def version(module):
    try:
        return __import__(module).__version__
    except Exception:
        return "?"


def write(rows, a):
    from provenance import column, provenance, this_command, write_results

    def side(r):
        return [None, None, None] if r is None else [r[0], r[1], r[2]]

    seeds = [[r["env"], r["seed"], *side(r["magnets"]), *side(r["sb3"])] for r in rows]
    medians = []
    for alias in a.envs:
        mine = [r for r in rows if r["env"] == alias]
        m = statistics.median(r["magnets"][0] for r in mine)
        un = sum(not r["magnets"][2] for r in mine)
        if a.ours_only:
            medians.append([alias, m, un, None, None, None])
        else:
            s = statistics.median(r["sb3"][0] for r in mine)
            medians.append([alias, m, un, s, sum(not r["sb3"][2] for r in mine), s / m])
    c = column
    tables = [
        {"id": "medians", "caption": "Medians over the seeds", "columns": [
            c("env", "env"), c("magnets_s", "magnets s", 2), c("magnets_unsolved", "unsolved"),
            c("sb3_s", "SB3 (rl-zoo) s", 2), c("sb3_unsolved", "unsolved"), c("ratio", "ratio", 1)], "rows": medians},
        {"id": "seeds", "caption": "Per seed", "columns": [
            c("env", "env"), c("seed", "seed"), c("magnets_s", "magnets s", 2), c("magnets_steps", "steps"),
            c("magnets_solved", "solved"), c("sb3_s", "SB3 s", 2), c("sb3_steps", "steps"), c("sb3_solved", "solved")],
         "rows": seeds},
    ]
    peers = {"stable-baselines3": version("stable_baselines3"), "torch": version("torch"),
             "gymnasium": version("gymnasium")}
    text = ("Wall seconds from the start of training until the deterministic policy first reaches the env's "
            "threshold over 100 evaluation episodes (evaluation time left out on both sides); a run that never "
            "does counts its whole training. Ratio: SB3's median over ours. Both sides ran one after the other "
            f"on the same machine, {a.threads} threads each.")
    write_results("time_to_solve", "Time to solve: magnets against Stable-Baselines3 with rl-zoo's settings",
                  provenance(this_command(), peers=peers), tables, text=text, binary=a.binary)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""A teacher trained elsewhere, imitated: SB3 PPO on CartPole-v1 (`benches/python/sb3_teacher.py`,
ONNX), then `magnets pipeline cartpole --teacher TEACHER.onnx --seed N` for each seed; per seed
the teacher's, the imitating modified policy's and the MAGNets' returns over the report episodes,
DAgger's kept round and agreement, and the exact verification times of the grid; then VIPER and
PIRL fitted to the same teacher (`magnets baseline viper|pirl cartpole --teacher TEACHER.onnx`).

    cargo build --release && pip install ./python stable-baselines3 onnx
    python3 benches/imitation.py                       # teacher 2e5 steps, seeds 0 1 2
    python3 benches/imitation.py --seeds 0 --timesteps 100000

A teacher or run already under RUNS is read, not made again. Writes benches/results/imitation.md.
"""
import argparse
import json
import os
import subprocess
import sys

from provenance import header, note_binary

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
BIN = os.path.join(ROOT, "target", "release", "magnets")
OUT = os.path.join(HERE, "results", "imitation.md")
USED = []  # the run directories the file is rendered from


def teacher(runs, timesteps):
    out = os.path.join(runs, f"teacher{timesteps}")
    onnx = os.path.join(out, "sb3_ppo_cartpole.onnx")
    if not os.path.exists(onnx):
        subprocess.run([sys.executable, "sb3_teacher.py", "--timesteps", str(timesteps), "--out", out],
                       cwd=os.path.join(HERE, "python"), check=True, stdin=subprocess.DEVNULL)
    return onnx


def made(out, args):
    """The summary of the run `BIN ARGS --out OUT`, run first unless it is finished."""
    USED.append(out)
    if not os.path.exists(os.path.join(out, "summary.json")):
        note_binary(BIN, out)
        with open(out + ".log", "w") as log:
            subprocess.run([BIN, *args, "--out", out], stdout=log, stderr=subprocess.STDOUT,
                           stdin=subprocess.DEVNULL, check=True)
    return json.load(open(os.path.join(out, "summary.json")))


def pipeline(onnx, seed, runs, timesteps):
    out = os.path.join(runs, f"cartpole-teacher{timesteps}-s{seed}")
    return made(out, ["pipeline", "cartpole", "--teacher", onnx, "--seed", str(seed)])


def baseline(onnx, name, runs, timesteps):
    return made(os.path.join(runs, f"{name}-teacher{timesteps}-s0"), ["baseline", name, "cartpole", "--teacher", onnx])


def version(module):
    try:
        return __import__(module).__version__
    except Exception:
        return "?"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    p.add_argument("--timesteps", type=int, default=200_000)
    p.add_argument("--runs", default=os.path.join(ROOT, "runs", "imitation"))
    a = p.parse_args()
    os.makedirs(a.runs, exist_ok=True)
    onnx = teacher(a.runs, a.timesteps)
    rows = []
    for seed in a.seeds:
        s = pipeline(onnx, seed, a.runs, a.timesteps)
        im = s["imitation"]
        ret = lambda k: f"{s[k]['mean']:.2f} ± {s[k]['std']:.2f}"
        rounds = len(im["rounds"]) - 1
        selection = " ".join(f"{r['selection_return']:.1f}" for r in im["rounds"])
        rows.append(
            f"| {seed} | {ret('return_original')} | {ret('return_modified')} | {ret('return_magnets')} "
            f"| {im['kept']} of {rounds} | {im['fidelity']:.3f} on {im['rounds'][-1]['states']:,} | "
            f"{selection} | "
            f"{s['verify_s_original']:.2f} s · {s['verify_s_magnets']:.2f} s |")
    fitted = []
    for name in ["viper", "pirl"]:
        b = baseline(onnx, name, a.runs, a.timesteps)
        fitted.append(f"| {name.upper() if name == 'viper' else 'PIRL'} | {b['return']['mean']:.2f} ± {b['return']['std']:.2f} "
                      f"| {b['size']['nodes']} | {b['size']['constants']} | {b['kept_round']} of {len(b['rounds']) - 1} |")
    lines = header(f"python3 benches/imitation.py {' '.join(sys.argv[1:])}", USED) + [
        f"- teacher: `benches/python/sb3_teacher.py --timesteps {a.timesteps}` (stable-baselines3 "
        f"{version('stable_baselines3')}, torch {version('torch')}), `{os.path.relpath(onnx, ROOT)}`",
        "- command per seed: `magnets pipeline cartpole --teacher TEACHER.onnx --seed N` (the defaults of "
        "`assets/cartpole.toml`, `[imitation]`)",
        "",
        "Returns: mean ± std over the report episodes (100, from seed 1,000,000). Kept: DAgger's kept round "
        "of its rounds after round 0 (ties keep the earlier round); agreement: the kept student's share "
        "of the teacher's action on every state gathered; selection: each round's mean return on the "
        "selection episodes. Verify: exact verification of the grid, the teacher · the MAGNets.",
        "",
        "| seed | SB3 teacher | modified, imitating | MAGNets | kept | agreement on states | selection per round | verify |",
        "|---|---|---|---|---|---|---|---|",
    ] + rows + [
        "",
        "The interpretable baselines on the same teacher (seed 0, the defaults of `[viper]` and `[pirl]`; "
        "report episodes as above):",
        "",
        "| baseline | return | nodes | constants | kept round |",
        "|---|---|---|---|---|",
    ] + fitted
    with open(OUT + ".tmp", "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(OUT + ".tmp", OUT)
    print("wrote", OUT)


if __name__ == "__main__":
    main()

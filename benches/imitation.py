#!/usr/bin/env python3
"""A teacher trained elsewhere, imitated: SB3 PPO on CartPole-v1 (`benches/python/sb3_teacher.py`,
ONNX), then `magnets pipeline cartpole --teacher TEACHER.onnx --seed N` for each seed; per seed
the teacher's, the imitating modified policy's and the MAGNets' returns over the report episodes,
DAgger's kept round and agreement, and the exact verification times of the grid; then VIPER and
PIRL fitted to the same teacher (`magnets baseline viper|pirl cartpole --teacher TEACHER.onnx`).

    cargo build --release && pip install ./python stable-baselines3 onnx
    python3 benches/imitation.py                       # teacher 2e5 steps, seeds 0 1 2
    python3 benches/imitation.py --seeds 0 --timesteps 100000

A teacher or run already under RUNS is read, not made again. Writes benches/results/imitation.json and its rendering.
"""
import argparse
import json
import os
import subprocess
import sys

from provenance import column, note_binary, provenance, this_command, write_results

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
BIN = os.path.join(ROOT, "target", "release", "magnets")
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
        selection = " ".join(f"{r['selection_return']:.1f}" for r in im["rounds"])
        rows.append([seed, s["return_original"]["mean"], s["return_original"]["std"], s["return_modified"]["mean"],
                     s["return_modified"]["std"], s["return_magnets"]["mean"], s["return_magnets"]["std"], im["kept"],
                     len(im["rounds"]) - 1, im["fidelity"], im["rounds"][-1]["states"], selection,
                     s["verify_s_original"], s["verify_s_magnets"]])
    fitted = []
    for name in ["viper", "pirl"]:
        b = baseline(onnx, name, a.runs, a.timesteps)
        fitted.append([name.upper() if name == "viper" else "PIRL", b["return"]["mean"], b["return"]["std"],
                       b["size"]["nodes"], b["size"]["constants"], b["kept_round"], len(b["rounds"]) - 1])
    peers = {"stable-baselines3": version("stable_baselines3"), "torch": version("torch")}
    notes = [f"teacher: `benches/python/sb3_teacher.py --timesteps {a.timesteps}`, `{os.path.relpath(onnx, ROOT)}`",
             "command per seed: `magnets pipeline cartpole --teacher TEACHER.onnx --seed N` (the defaults of "
             "`assets/cartpole.toml`, `[imitation]`)"]
    text = ("Returns: mean and std over the report episodes (100, from seed 1,000,000). Kept: DAgger's kept round "
            "of its rounds after round 0 (ties keep the earlier round); agreement: the kept student's share of the "
            "teacher's action on every state gathered; selection: each round's mean return on the selection "
            "episodes. Verify: exact verification of the grid, seconds. The baselines: seed 0, the defaults of "
            "`[viper]` and `[pirl]`, report episodes as above.")
    seeds = [column("seed", "seed"), column("teacher", "SB3 teacher", 2), column("teacher_std", "std", 2),
             column("modified", "modified, imitating", 2), column("modified_std", "std", 2),
             column("magnets", "MAGNets", 2), column("magnets_std", "std", 2), column("kept", "kept round"),
             column("rounds", "of rounds"), column("agreement", "agreement", 3), column("states", "on states"),
             column("selection", "selection per round"), column("verify_teacher_s", "verify s, teacher", 2),
             column("verify_magnets_s", "verify s, MAGNets", 2)]
    baselines = [column("baseline", "baseline"), column("return", "return", 2), column("std", "std", 2),
                 column("nodes", "nodes"), column("constants", "constants"), column("kept", "kept round"),
                 column("rounds", "of rounds")]
    write_results("imitation", "A teacher trained elsewhere (SB3 PPO on CartPole), imitated",
                  provenance(this_command(), USED, peers),
                  [{"id": "seeds", "caption": "The pipeline on the teacher", "columns": seeds, "rows": rows},
                   {"id": "baselines", "caption": "VIPER and PIRL on the same teacher", "columns": baselines,
                    "rows": fitted}], notes, text)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""The paper's Table 5 on the defaults: `magnets pipeline TASK --seed N` for PointGoal1 and
CarGoal1, seeds 0-2, each run's reward and cost (original PPO-Lag, modified, MAGNets), whether its training restarted (a failed start, `restart_at`; a dead
Layer-M, `dead_layer_m_below`), and whether the pipeline finished; the report episodes are the
defaults' (`[report] episodes`).

    cargo build --release
    python3 benches/table5.py                                   # all six runs (~4 h here)
    python3 benches/table5.py --tasks car-goal1 --seeds 2       # one run

A run whose `RUNS/TASK-sN/summary.json` exists is read, not run again. Writes
benches/results/table5.json (the rows of every finished run under RUNS, with provenance) and its
rendering.
"""
import argparse
import json
import os
import subprocess
import sys
import time

from provenance import column, note_binary, provenance, this_command, write_results

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
BIN = os.path.join(ROOT, "target", "release", "magnets")


def run(task, seed, runs):
    out = os.path.join(runs, f"{task}-s{seed}")
    if os.path.exists(os.path.join(out, "summary.json")):
        return out, None, 0
    t0 = time.time()
    note_binary(BIN, out)
    with open(out + ".log", "w") as log:
        rc = subprocess.run([BIN, "pipeline", task, "--seed", str(seed), "--out", out], stdout=log,
                            stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL).returncode
    return out, time.time() - t0, rc


def checkpoint(out, stage):
    path = os.path.join(out, stage, "checkpoint.json")
    return json.load(open(path)) if os.path.exists(path) else {}


def row(task, seed, out):
    s = json.load(open(os.path.join(out, "summary.json")))
    cells = [task, seed, s["return_magnets"]["episodes"]]
    for k in ["return_original", "return_modified", "return_magnets"]:
        cells += [s[k]["mean"], s[k]["cost_mean"]]
    for stage in ["train-original", "train-modified"]:
        c = checkpoint(out, stage)
        cells += [c.get("attempt", 0), c.get("dead_restarts", 0) or 0, c.get("wall_s")]
    return cells + [True]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--tasks", nargs="+", default=["point-goal1", "car-goal1"])
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    p.add_argument("--runs", default=os.path.join(ROOT, "runs", "table5"))
    a = p.parse_args()
    os.makedirs(a.runs, exist_ok=True)
    failed = []
    for task in a.tasks:
        for seed in a.seeds:
            out, took, code = run(task, seed, a.runs)
            print(f"{task} seed {seed}: " + ("read" if took is None else f"exit {code} in {took:.0f} s"), flush=True)
            if code != 0:
                failed.append([task, seed] + [None] * 13 + [False])
    rows, used = [], []
    for name in sorted(os.listdir(a.runs)):
        path = os.path.join(a.runs, name)
        if os.path.isdir(path) and os.path.exists(os.path.join(path, "summary.json")) and "-s" in name:
            task, seed = name.rsplit("-s", 1)
            rows.append(row(task, int(seed), path))
            used.append(path)
    columns = [column("task", "task"), column("seed", "seed"), column("episodes", "episodes")]
    for key, name in [("original", "original PPO-Lag"), ("modified", "modified"), ("magnets", "MAGNets")]:
        columns += [column(f"{key}_reward", f"{name} reward", 2), column(f"{key}_cost", f"{name} cost", 2)]
    for key, name in [("original", "original"), ("modified", "modified")]:
        columns += [column(f"{key}_attempt", f"kept attempt, {name}"), column(f"{key}_dead", f"dead restarts, {name}"),
                    column(f"{key}_train_s", f"training s, {name}", 0)]
    columns.append(column("finished", "finished"))
    notes = ["command per run: `magnets pipeline TASK --seed N` (the defaults of `assets/TASK.toml`)",
             f"rows: every finished run under `{os.path.relpath(a.runs, ROOT)}`, whichever invocation ran it"]
    text = ("Reward / cost: the means over the report episodes. Kept attempt: the attempt of the training "
            "that was kept (0: the first); dead restarts: of them, the restarts for a dead Layer-M. "
            "Training s: each training's wall seconds (its checkpoint's `wall_s`).")
    write_results("table5", "The paper's Table 5 on the defaults", provenance(this_command(), used),
                  [{"id": "runs", "columns": columns, "rows": rows + failed}], notes, text)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Table 2's CartPole column before and after the one DAgger loop (`src/imitate/dagger.rs`):
VIPER and PIRL fitted to the same four PPO teachers (seeds 0-3) by an older binary (later rounds
won ties; VIPER's rounds 10+ ran on report and selection seeds) and by this one (ties keep the
earlier round; every round below the report seeds). The pipelines (the teachers and the MAGNets)
are run once, by the older binary, and shared. Then the README's depth-2 example: VIPER at
`--depth 2` on seed 0's teacher by each binary, the kept tree as Python, and the heatmaps of
its and the table's tree (`docs/baselines/viper_cartpole{_depth2,}_heatmap.png`, this binary's).

    git worktree add /tmp/old 2f68c7a && (cd /tmp/old && cargo build --release)
    cargo build --release
    python3 benches/dagger_rule.py --old-bin /tmp/old/target/release/magnets --old-commit 2f68c7a

Runs already finished under RUNS are read, not made again (then `--old-bin` is not needed).
Writes benches/results/dagger_rule.json and its rendering.
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys

from provenance import column, note_binary, provenance, this_command, write_results

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
BIN = os.path.join(ROOT, "target", "release", "magnets")
SEEDS = [0, 1, 2, 3]


def finished(runs):
    return all(os.path.exists(os.path.join(runs, f"cartpole-s{s}", b, "summary.json")) for s in SEEDS for b in ["viper", "pirl"])


def table2(binary, runs):
    """Table 2's CartPole units into `runs` (finished units are reused, their binary kept)."""
    if finished(runs):
        return
    if binary is None:
        sys.exit(f"{runs} is not finished: --old-bin is needed to make it")
    note_binary(binary, runs)
    seeds = ",".join(map(str, SEEDS))
    with open(runs + ".log", "a") as log:
        subprocess.run([binary, "table2", "--envs", "cartpole", "--seeds", seeds, "--out", runs], stdout=log,
                       stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, check=True)


def run(args, log):
    with open(log, "a") as f:
        subprocess.run(args, stdout=f, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, check=True)


def depth2(binary, runs):
    """VIPER at --depth 2 on seed 0's teacher, its Python program, and both trees' heatmaps."""
    out = os.path.join(runs, "viper-depth2")
    teacher = os.path.join(runs, "cartpole-s0", "original.json")
    if not os.path.exists(os.path.join(out, "summary.json")):
        note_binary(binary, out)
        run([binary, "baseline", "viper", "cartpole", "--teacher", teacher, "--depth", "2", "--out", out], out + ".log")
    if not os.path.exists(os.path.join(out, "export", "policy.py")):
        run([binary, "export", "--policy", os.path.join(out, "policy.json"), "--format", "python", "--out",
             os.path.join(out, "export")], out + ".log")
    for tree in [out, os.path.join(runs, "cartpole-s0", "viper")]:
        if not os.path.exists(os.path.join(tree, "verify.png")):
            run([binary, "verify", "grid", "cartpole", "--policy", os.path.join(tree, "policy.json"), "--out",
                 os.path.join(tree, "verify.json")], out + ".log")
    return json.load(open(os.path.join(out, "summary.json"))), open(os.path.join(out, "export", "policy.py")).read()


def summaries(runs, baseline):
    return [json.load(open(os.path.join(runs, f"cartpole-s{s}", baseline, "summary.json"))) for s in SEEDS]


def cell(rows):
    """Table 2's cell: the mean and std (ddof 0) of the seeds' returns, the mean constants."""
    means = [r["return"]["mean"] for r in rows]
    return [statistics.mean(means), statistics.pstdev(means), statistics.mean(r["size"]["constants"] for r in rows)]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--old-bin", default=None)
    p.add_argument("--old-commit", required=True)
    p.add_argument("--runs", default=os.path.join(ROOT, "runs", "dagger-rule"))
    a = p.parse_args()
    old, new = os.path.join(a.runs, "old"), os.path.join(a.runs, "new")
    os.makedirs(a.runs, exist_ok=True)
    table2(a.old_bin, old)
    # the same units, their baselines fitted again by this binary
    for s in SEEDS:
        unit = os.path.join(new, f"cartpole-s{s}")
        if not os.path.exists(os.path.join(unit, "viper", "summary.json")):
            shutil.rmtree(unit, ignore_errors=True)
            shutil.copytree(os.path.join(old, f"cartpole-s{s}"), unit, ignore=shutil.ignore_patterns("viper", "pirl"))
    table2(BIN, new)
    cells, per_seed = [], []
    for b in ["viper", "pirl"]:
        name = "VIPER" if b == "viper" else "PIRL"
        before, after = summaries(old, b), summaries(new, b)
        cells.append([name, *cell(before), *cell(after)])
        for s, x, y in zip(SEEDS, before, after):
            best = max(r["selection_return"] for r in y["rounds"])
            ties = [i for i, r in enumerate(y["rounds"]) if r["selection_return"] == best]
            per_seed.append([name, s, f"{', '.join(map(str, ties))} of 0-{len(y['rounds']) - 1}",
                             x["kept_round"], x["return"]["mean"], x["size"]["constants"],
                             y["kept_round"], y["return"]["mean"], y["size"]["constants"]])
    (before2, _), (after2, program) = depth2(a.old_bin, old), depth2(BIN, new)
    depth_rows = [[which, z["kept_round"], len(z["rounds"]) - 1, z["return"]["mean"], z["return"]["std"],
                   z["size"]["nodes"], z["fidelity"], z["teacher_return"]["mean"]]
                  for which, z in [("before", before2), ("after", after2)]]
    for src, name in [(os.path.join(new, "viper-depth2"), "viper_cartpole_depth2_heatmap.png"),
                      (os.path.join(new, "cartpole-s0", "viper"), "viper_cartpole_heatmap.png")]:
        shutil.copyfile(os.path.join(src, "verify.png"), os.path.join(ROOT, "docs", "baselines", name))
    notes = [f"before: the binary of commit {a.old_commit}; after: the binary of the one DAgger loop",
             "command: `magnets table2 --envs cartpole --seeds 0,1,2,3` by each binary; the pipelines are the "
             "before binary's, shared"]
    text = ("Return over the 100 report episodes; mean and std over seeds 0-3 (ddof 0) and mean constants, as "
            "Table 2's cells. Per seed: how many rounds tied the best selection return, the kept round, the report "
            "return and the constants. Then VIPER at `--depth 2` on seed 0's teacher; the kept tree after, "
            "`magnets export --format python`:\n\n```python\n" + program.rstrip() + "\n```")
    r2 = lambda key, name: column(key, name, 2)
    tables = [
        {"id": "cells", "caption": "Table 2's CartPole cells", "columns": [
            column("baseline", "baseline"), r2("before", "before"), r2("before_std", "std"),
            column("before_constants", "constants", 0), r2("after", "after"), r2("after_std", "std"),
            column("after_constants", "constants", 0)], "rows": cells},
        {"id": "seeds", "caption": "Per seed", "columns": [
            column("baseline", "baseline"), column("seed", "seed"), column("ties", "rounds at the best selection return"),
            column("before_kept", "before: kept"), r2("before_return", "return"), column("before_constants", "constants"),
            column("after_kept", "after: kept"), r2("after_return", "return"), column("after_constants", "constants")],
         "rows": per_seed},
        {"id": "depth2", "caption": "VIPER at depth 2 on seed 0's teacher", "columns": [
            column("binary", "binary"), column("kept", "kept round"), column("rounds", "of rounds"),
            r2("return", "return"), r2("std", "std"), column("nodes", "nodes"), column("fidelity", "fidelity", 3),
            r2("teacher", "teacher's return")], "rows": depth_rows},
    ]
    runs = [old, new, os.path.join(old, "viper-depth2"), os.path.join(new, "viper-depth2")]
    write_results("dagger_rule", "Table 2's CartPole VIPER and PIRL before and after the one DAgger loop",
                  provenance(this_command(), runs), tables, notes, text)


if __name__ == "__main__":
    main()

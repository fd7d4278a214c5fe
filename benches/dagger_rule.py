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

Writes benches/results/dagger_rule.md.
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys

from provenance import header, note_binary

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
BIN = os.path.join(ROOT, "target", "release", "magnets")
OUT = os.path.join(HERE, "results", "dagger_rule.md")
SEEDS = [0, 1, 2, 3]


def table2(binary, runs):
    """Table 2's CartPole units into `runs` (finished units are reused, their binary kept)."""
    if not all(os.path.exists(os.path.join(runs, f"cartpole-s{s}", b, "summary.json")) for s in SEEDS for b in ["viper", "pirl"]):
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
    run([binary, "export", "--policy", os.path.join(out, "policy.json"), "--format", "python", "--out",
         os.path.join(out, "export")], out + ".log")
    for tree in [out, os.path.join(runs, "cartpole-s0", "viper")]:
        run([binary, "verify", "grid", "cartpole", "--policy", os.path.join(tree, "policy.json"), "--out",
             os.path.join(tree, "verify.json")], out + ".log")
    return json.load(open(os.path.join(out, "summary.json"))), open(os.path.join(out, "export", "policy.py")).read()


def summaries(runs, baseline):
    return [json.load(open(os.path.join(runs, f"cartpole-s{s}", baseline, "summary.json"))) for s in SEEDS]


def cell(rows):
    means = [r["return"]["mean"] for r in rows]
    size = statistics.mean(r["size"]["constants"] for r in rows)
    return f"{statistics.mean(means):.2f} ± {statistics.pstdev(means):.2f} · {size:.0f}"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--old-bin", required=True)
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
    lines = header(f"python3 benches/dagger_rule.py {' '.join(sys.argv[1:])}", [old, new, os.path.join(old, "viper-depth2"), os.path.join(new, "viper-depth2")]) + [
        f"- before: the binary of commit {a.old_commit}; after: the binary of the one DAgger loop",
        "- command: `magnets table2 --envs cartpole --seeds 0,1,2,3` by each binary; the pipelines are the "
        "before binary's, shared",
        "",
        "Return over the 100 report episodes; mean ± std over seeds 0-3 (ddof 0) · mean constants, as Table 2's "
        "cells. Per seed: the kept round, the report return, the constants; and how many rounds tied the best "
        "selection return.",
        "",
        "| baseline | before | after |",
        "|---|---|---|",
    ]
    per_seed = ["", "| baseline | seed | rounds at the best selection return | before: kept · return · constants | after: kept · return · constants |", "|---|---|---|---|---|"]
    for b in ["viper", "pirl"]:
        before, after = summaries(old, b), summaries(new, b)
        lines.append(f"| {b.upper() if b == 'viper' else 'PIRL'} | {cell(before)} | {cell(after)} |")
        for s, x, y in zip(SEEDS, before, after):
            best = max(r["selection_return"] for r in y["rounds"])
            ties = [i for i, r in enumerate(y["rounds"]) if r["selection_return"] == best]
            fmt = lambda z: f"{z['kept_round']} · {z['return']['mean']:.2f} · {z['size']['constants']}"
            per_seed.append(f"| {b} | {s} | {', '.join(map(str, ties))} of 0-{len(y['rounds']) - 1} | {fmt(x)} | {fmt(y)} |")
    (before2, _), (after2, program) = depth2(a.old_bin, old), depth2(BIN, new)
    fmt2 = lambda z: (f"kept round {z['kept_round']} of {len(z['rounds']) - 1}, {z['return']['mean']:.2f} ± "
                      f"{z['return']['std']:.2f}, {z['size']['nodes']} nodes, fidelity {z['fidelity']:.3f}")
    example = [
        "",
        f"VIPER at `--depth 2` on seed 0's teacher ({after2['teacher_return']['mean']:.2f}): before {fmt2(before2)}; "
        f"after {fmt2(after2)}. The kept tree after, `magnets export --format python`:",
        "",
        "```python",
        program.rstrip(),
        "```",
    ]
    for src, name in [(os.path.join(new, "viper-depth2"), "viper_cartpole_depth2_heatmap.png"),
                      (os.path.join(new, "cartpole-s0", "viper"), "viper_cartpole_heatmap.png")]:
        shutil.copyfile(os.path.join(src, "verify.png"), os.path.join(ROOT, "docs", "baselines", name))
    with open(OUT + ".tmp", "w") as f:
        f.write("\n".join(lines + per_seed + example) + "\n")
    os.replace(OUT + ".tmp", OUT)
    print("wrote", OUT)


if __name__ == "__main__":
    main()

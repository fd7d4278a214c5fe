#!/usr/bin/env python3
"""Input splitting's split rules side by side on ACAS Xu's harder instances: look-ahead (bound
both halves on every input, keep the best split), smear (halve the input the linear bound varies
most along) and adaptive (the default: look ahead while it picks other inputs than smear would),
each instance one `magnets verify` process.

Usage:  python3 benches/vnncomp/split_rules.py --suite-dir DIR [--timeout 60] [--results split_rules]

DIR: benchmarks/acasxu of github.com/stanleybak/vnncomp2021. The instances: property 1 on the
networks where it was slowest before this rule (1_4, 2_3, 3_1, 3_7, 5_7), property 2 on 1_2, 3_3
and 4_2, property 3 on 1_1, and properties 5 to 10 on their networks. Records the answer, the
seconds and the boxes bounded (from the summary line); with --results,
benches/results/NAME.json and its rendering.
"""
import argparse
import os
import re
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
INSTANCES = [("1_4", 1), ("2_3", 1), ("3_1", 1), ("3_7", 1), ("5_7", 1), ("1_2", 2), ("3_3", 2), ("4_2", 2),
             ("1_1", 3), ("1_1", 5), ("1_1", 6), ("1_9", 7), ("2_9", 8), ("3_3", 9), ("4_5", 10)]
RULES = ["adaptive", "look-ahead", "smear"]


def run(binary, onnx, vnnlib, rule, timeout):
    t = time.perf_counter()
    p = subprocess.run([binary, "verify", "--net", onnx, "--vnnlib", vnnlib, "--timeout", str(timeout),
                        "--split-rule", rule, "--out", os.devnull], capture_output=True, text=True,
                       timeout=timeout + 30)
    wall = time.perf_counter() - t
    if p.returncode != 0:
        sys.exit(f"split_rules.py: {onnx} {vnnlib}: {p.stderr.strip()}")
    line = p.stderr.strip().splitlines()[-1]
    m = re.search(r": (\w+) in ([0-9.]+) s \(", line)
    b = re.search(r"; (\d+) boxes bounded", line)
    return m.group(1), float(m.group(2)), int(b.group(1)) if b else 0, wall


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--suite-dir", required=True)
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "magnets"))
    ap.add_argument("--results")
    args = ap.parse_args()
    rows = []
    for net, prop in INSTANCES:
        onnx = os.path.join(args.suite_dir, f"ACASXU_run2a_{net}_batch_2000.onnx")
        vnnlib = os.path.join(args.suite_dir, f"prop_{prop}.vnnlib")
        row = [f"{net}", prop]
        for rule in RULES:
            word, sec, boxes, _ = run(args.binary, onnx, vnnlib, rule, args.timeout)
            row += [word, sec, boxes]
            print(f"network {net} property {prop} {rule}: {word} in {sec:.3f} s, {boxes} boxes bounded", flush=True)
        rows.append(row)
    total = {r: sum(row[3 + 3 * i] for row in rows) for i, r in enumerate(RULES)}
    print(", ".join(f"{r}: {total[r]:.1f} s in all" for r in RULES))
    if args.results:
        sys.path.insert(0, os.path.join(ROOT, "benches"))
        from provenance import binary_version, column as c, provenance, this_command, write_results
        cols = [c("network", "network"), c("property", "property")]
        for r in RULES:
            k = r.replace("-", "_")
            cols += [c(f"{k}_answer", f"{r}: answer"), c(f"{k}_s", f"{r}: s", 2), c(f"{k}_boxes", f"{r}: boxes bounded")]
        cores = len(os.sched_getaffinity(0))
        text = (f"ACAS Xu instances (VNN-COMP 2021), each one `magnets verify --split-rule RULE --timeout "
                f"{args.timeout:g}` process on {cores} core{'s' if cores > 1 else ''} of this machine, one after "
                "another. Boxes bounded: every box input "
                "splitting bounded (look-ahead bounds both halves on every input it tries; a half its parent's "
                "linear bounds close is not bounded). "
                + "; ".join(f"{r}: {total[r]:.1f} s in all" for r in RULES) + ".")
        prov = provenance(this_command())
        prov["runs_made_by"] = [binary_version(args.binary)]
        write_results(args.results, "Input splitting's split rules on ACAS Xu: adaptive, look-ahead, smear", prov,
                      [{"id": "rules", "columns": cols, "rows": rows}],
                      [f"suite: `--suite-dir {args.suite_dir}` (benchmarks/acasxu of stanleybak/vnncomp2021)"], text)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""The published answers and times of a VNN-COMP year's tools on one benchmark, as a small CSV.

Usage:  python3 benches/vnncomp/published.py RESULTS_CHECKOUT --year 2021 --benchmark acasxu
            [--tools nnenum,a-b-CROWN,Marabou] [--out benches/vnncomp/published/acasxu_2021.csv]

RESULTS_CHECKOUT is a checkout of the competition's public results repository
(github.com/stanleybak/vnncomp2021_results for 2021: results_csv/TOOL.csv, rows of category, onnx,
vnnlib, prepare seconds, result, run seconds). Writes onnx,vnnlib,TOOL_result,TOOL_seconds per tool
and `expected`: the answer every tool that answered agrees on (`sat` or `unsat`), `conflict` where
they disagree, empty where none answered. The warm-up instances (`test_*.onnx`) are left out. The words are brought to ours: holds/unsat -> unsat,
violated/sat -> sat, anything else as written. Times are the published run times, the tool's
start-up included (VNN-COMP subtracts about one second of overhead per instance when it scores).
"""
import argparse
import csv
import os

WORDS = {"holds": "unsat", "unsat": "unsat", "violated": "sat", "sat": "sat"}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("checkout")
    ap.add_argument("--year", default="2021")
    ap.add_argument("--benchmark", required=True)
    ap.add_argument("--tools", default="nnenum,a-b-CROWN,Marabou")
    ap.add_argument("--out")
    args = ap.parse_args()
    tools = args.tools.split(",")
    rows = {}
    for t in tools:
        path = os.path.join(args.checkout, "results_csv", f"{t}.csv")
        for r in csv.reader(open(path)):
            if len(r) < 6 or r[0] != args.benchmark:
                continue
            key = (os.path.basename(r[1]), os.path.basename(r[2]))
            if key[0].startswith("test_"):
                continue  # the competition's warm-up instances, not the benchmark's
            word = r[4].strip().lower()
            rows.setdefault(key, {})[t] = (WORDS.get(word, word or "none"), r[5])
    out = args.out or os.path.join(os.path.dirname(os.path.abspath(__file__)), "published",
                                   f"{args.benchmark}_{args.year}.csv")
    os.makedirs(os.path.dirname(out), exist_ok=True)
    with open(out + ".tmp", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["onnx", "vnnlib", "expected"] + [f"{t}_{k}" for t in tools for k in ("result", "seconds")])
        for key in sorted(rows):
            got = rows[key]
            answers = {got[t][0] for t in tools if t in got and got[t][0] in ("sat", "unsat")}
            expected = answers.pop() if len(answers) == 1 else ("conflict" if answers else "")
            cells = [c for t in tools for c in (got.get(t, ("none", ""))[0], got.get(t, ("", ""))[1])]
            w.writerow([key[0], key[1], expected] + cells)
    os.replace(out + ".tmp", out)
    print(f"{len(rows)} instances of {args.benchmark} ({args.year}) from {', '.join(tools)}: {out}")


if __name__ == "__main__":
    main()

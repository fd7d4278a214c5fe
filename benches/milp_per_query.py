#!/usr/bin/env python3
"""Per-query time of the big-M MILP reference (scipy / HiGHS, tests/fixtures/make_verify_milp.py)
against `magnets verify`'s exact method, on the networks and cubes a pipeline run verified.

    cargo run --release -- pipeline cartpole
    python3 benches/milp_per_query.py runs/cartpole-s0 [--cubes 40]

Reads RUN/export/policy.nnet (MAGNets, flattened) and RUN/export/original/policy.nnet, and the
cubes of RUN/verify_magnets.json and RUN/verify_original.json; solves max and min of every
output on the first --cubes cubes by MILP, checks them against the reports' exact ranges, and
prints seconds per query for both (ours: the report's seconds over its cubes x outputs x 2,
which also pays for the argmax sets, so it is an upper bound on our per-query time).
"""
import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "fixtures"))
from make_verify_milp import solve  # noqa: E402


def read_nnet(path):
    """NNet (Reluplex/Marabou) without its input normalization (ours writes the identity)."""
    with open(path) as f:
        lines = [l.strip() for l in f if not l.startswith("//")]
    n_layers = int(lines[0].split(",")[0])
    sizes = [int(v) for v in lines[1].split(",") if v.strip()]
    pos = 2 + 1 + 4  # the unused flag line, then min, max, mean, range
    layers = []
    for k in range(n_layers):
        rows, cols = sizes[k + 1], sizes[k]
        w = np.array([[float(v) for v in lines[pos + r].split(",") if v.strip()] for r in range(rows)])
        pos += rows
        b = np.array([float(lines[pos + r].split(",")[0]) for r in range(rows)])
        pos += rows
        assert w.shape == (rows, cols), (path, k, w.shape)
        layers.append({"w": w.astype(np.float32), "b": b.astype(np.float32), "relu": k + 1 < n_layers})
    return layers


def per_query(net_path, report_path, cubes):
    layers = read_nnet(net_path)
    with open(report_path) as f:
        report = json.load(f)
    n_out = layers[-1]["w"].shape[0]
    t = time.perf_counter()
    worst = 0.0
    outside = 0.0  # how far the MILP's extreme lies outside our range (its tolerances)
    for cube in report["cubes"][:cubes]:
        lo = np.array([b[0] for b in cube["bounds"]])
        hi = np.array([b[1] for b in cube["bounds"]])
        for j in range(n_out):
            e = np.zeros(n_out); e[j] = 1.0
            mx, mn = solve(layers, lo, hi, e), -solve(layers, lo, hi, -e)
            r = cube["ranges"][j]
            worst = max(worst, abs(mx - r["max"]), abs(mn - r["min"]))
            outside = max(outside, mx - r["max"], r["min"] - mn)
    milp_s = (time.perf_counter() - t) / (min(cubes, len(report["cubes"])) * n_out * 2)
    ours_s = report["seconds"] / (len(report["cubes"]) * n_out * 2)
    return milp_s, ours_s, worst, outside


def main():
    p = argparse.ArgumentParser()
    p.add_argument("run")
    p.add_argument("--cubes", type=int, default=40)
    a = p.parse_args()
    print("| policy | MILP s/query | exact s/query | ratio | max |MILP - exact| | MILP beyond exact |")
    print("|---|---|---|---|---|---|")
    for name, net, rep in [("MAGNets", "export/policy.nnet", "verify_magnets.json"),
                           ("original", "export/original/policy.nnet", "verify_original.json")]:
        m, o, w, out = per_query(os.path.join(a.run, net), os.path.join(a.run, rep), a.cubes)
        print(f"| {name} | {m:.2e} | {o:.2e} | {m / o:.0f}x | {w:.1e} | {out:.1e} |", flush=True)


if __name__ == "__main__":
    main()

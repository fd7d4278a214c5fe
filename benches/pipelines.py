#!/usr/bin/env python3
"""The pipeline's numbers for one env on several seeds: `magnets pipeline ENV --seed N` on the
defaults, each run's returns (original, modified, MAGNets, the MAGNets program with its constants
rounded), the grid's verification on both policies, the closed-loop `reach` answer, the AVR
profile (ATmega328P on simavr) and the stages' wall seconds.

    cargo build --release
    python3 benches/pipelines.py --env cartpole --seeds 0 1 2 3     # ~1.5 min a seed here

A run whose `RUNS/ENV-sN/summary.json` exists is read, not run again. Writes
benches/results/pipeline_ENV.json and its rendering.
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


def run(env, seed, runs):
    out = os.path.join(runs, f"{env}-s{seed}")
    if not os.path.exists(os.path.join(out, "summary.json")):
        note_binary(BIN, out)
        with open(out + ".log", "w") as log:
            subprocess.run([BIN, "pipeline", env, "--seed", str(seed), "--out", out], stdout=log,
                           stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, check=True)
    return out, json.load(open(os.path.join(out, "summary.json")))


def avr(profile):
    p = (profile or {}).get("profiled") or {}
    return [p.get("cycles_mean"), p.get("microseconds_mean"), p.get("policy_flash_bytes"), p.get("fits_uno")]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default="cartpole")
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3])
    p.add_argument("--runs", default=None, help="where the runs go (default runs/pipelines)")
    a = p.parse_args()
    runs = a.runs or os.path.join(ROOT, "runs", "pipelines")
    os.makedirs(runs, exist_ok=True)
    returns, verify, reach, profile, stages, used = [], [], [], [], [], []
    stage_keys = None
    for seed in a.seeds:
        out, s = run(a.env, seed, runs)
        used.append(out)
        print(f"{a.env} seed {seed}: read {out}", flush=True)
        e = s["export"]
        returns.append([seed, s["return_original"]["mean"], s["return_modified"]["mean"], s["return_magnets"]["mean"],
                        e["return_magnets_rounded"]["mean"], e["decimals"], s["return_magnets"]["episodes"],
                        s["action_agreement"], s["params_original"], s["params_magnets"]])
        verify.append([seed, s["verify_cubes"], s["verify_exact_cubes_magnets"], s["verify_s_magnets"],
                       s["verify_exact_cubes_original"], s["verify_s_original"]])
        r = s["reach"]
        reach.append([seed, r["answer"], r["proved_steps"], r["steps"], r["seconds"]])
        profile.append([seed, *avr(e.get("avr_magnets")), *avr(e.get("avr_original_tables"))])
        stage_keys = stage_keys or sorted(s["wall_s"])
        stages.append([seed] + [s["wall_s"].get(k) for k in stage_keys])
    seed = column("seed", "seed")
    tables = [
        {"id": "returns", "caption": "Returns (mean over the report episodes)", "columns": [
            seed, column("original", "original", 2), column("modified", "modified", 2), column("magnets", "MAGNets", 2),
            column("rounded", "MAGNets, constants rounded", 2), column("decimals", "decimals"),
            column("episodes", "episodes"), column("agreement", "action agreement", 3),
            column("params_original", "parameters, original"), column("params_magnets", "parameters, MAGNets")],
         "rows": returns},
        {"id": "verify", "caption": "The verification grid, exact method", "columns": [
            seed, column("cubes", "cubes"), column("exact_magnets", "exact, MAGNets"), column("s_magnets", "s, MAGNets", 3),
            column("exact_original", "exact, original"), column("s_original", "s, original", 3)], "rows": verify},
        {"id": "reach", "caption": "Closed-loop reach of the MAGNets policy (the env's `[reach]`, its time budget)",
         "columns": [seed, column("answer", "answer"), column("proved_steps", "steps proved"), column("steps", "of"),
                     column("seconds", "s", 1)], "rows": reach},
        {"id": "avr", "caption": "One decision on the ATmega328P (simavr, 16 MHz)", "columns": [
            seed, column("cycles_magnets", "cycles, MAGNets", 0), column("us_magnets", "µs, MAGNets", 0),
            column("flash_magnets", "flash bytes, MAGNets"), column("fits_magnets", "fits an Uno, MAGNets"),
            column("cycles_original", "cycles, original (tables)", 0), column("us_original", "µs, original", 0),
            column("flash_original", "flash bytes, original"), column("fits_original", "fits an Uno, original")],
         "rows": profile},
        {"id": "stages", "caption": "Wall seconds of each stage", "columns": [seed] + [column(k, k, 2) for k in stage_keys],
         "rows": stages},
    ]
    notes = [f"command per run: `magnets pipeline {a.env} --seed N --out {os.path.relpath(runs, ROOT)}/{a.env}-sN`",
             "the reach stage runs for a time budget, so its horizon depends on the machine's speed"]
    write_results(f"pipeline_{a.env}", f"The pipeline on {a.env}, seeds {', '.join(map(str, a.seeds))}",
                  provenance(this_command(), used), tables, notes)


if __name__ == "__main__":
    sys.exit(main())

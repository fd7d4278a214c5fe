#!/usr/bin/env python3
"""A published VNN-COMP benchmark end to end: our tool and the peers run here, one process per
instance with the competition's timeouts, every answer checked against the answers the year's
tools published and every counterexample run in onnxruntime; the table beside the published one.

Usage:  python3 benches/vnncomp/suite.py BENCHMARK --suite-dir DIR [--tools magnets,marabou]
            [--work runs/vnncomp/BENCHMARK] [--reuse] [--results NAME] [--marabou-workers 1] [--note TEXT]

BENCHMARK and DIR, the benchmark's folder of the competition's public repository:
  acasxu   github.com/stanleybak/vnncomp2021, benchmarks/acasxu (186 instances, 116 s each)
The published answers are benches/vnncomp/published/BENCHMARK_YEAR.csv (published.py writes it from
the results repository). Each tool runs through run_benchmark.py (--reuse: its results CSV in WORK
is read instead, where one exists). With --results, benches/results/NAME.json and its rendering.
Exit status 1 when any answer contradicts the published one or any counterexample fails.
"""
import argparse
import csv
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.dirname(HERE))
from compare import check_counterexample  # noqa: E402
from run_benchmark import result_name  # noqa: E402

# benchmark: (year, instances file in the suite's folder, published tools, what the suite is)
SUITES = {
    "acasxu": ("2021", "acasxu_instances.csv", ["nnenum", "a-b-CROWN", "Marabou"],
               "ACAS Xu (VNN-COMP 2021): 45 networks of 5 inputs, 6 x 50 ReLUs and 5 outputs, properties 1-10"),
}


def read_instances(suite_dir, name):
    rows = [r for r in csv.reader(open(os.path.join(suite_dir, name))) if r]
    return [(os.path.basename(r[0]), os.path.basename(r[1]), float(r[2]), r[0], r[1]) for r in rows]


def setup_work(work, suite_dir, instances):
    """WORK/instances.csv with absolute paths into the suite's folder."""
    os.makedirs(work, exist_ok=True)
    with open(os.path.join(work, "instances.csv"), "w", newline="") as f:
        w = csv.writer(f)
        for onnx, vnnlib, timeout, onnx_rel, vnnlib_rel in instances:
            w.writerow([os.path.abspath(os.path.join(suite_dir, onnx_rel)),
                        os.path.abspath(os.path.join(suite_dir, vnnlib_rel)), f"{timeout:g}"])


def run_tool(work, tool, reuse, marabou_workers):
    out = os.path.join(work, f"results_{tool}.csv")
    if not (reuse and os.path.exists(out)):
        if tool == "magnets":
            from provenance import note_binary
            binary = os.environ.get("MAGNETS_BIN") or os.path.join(os.path.dirname(os.path.dirname(HERE)), "target",
                                                                   "release", "magnets")
            note_binary(binary, os.path.join(work, "results_magnets"))
        subprocess.run([sys.executable, os.path.join(HERE, "run_benchmark.py"), work, "--tool", tool,
                        "--marabou-workers", str(marabou_workers)], check=True)
    return {(os.path.basename(r["onnx"]), os.path.basename(r["vnnlib"])): r for r in csv.DictReader(open(out))}


def tally(tool, res, instances, published, work, per_prop):
    """The table row of `tool` over `instances` (answers, wrong ones, counterexamples, seconds),
    and its wrong answers and failed counterexamples; adds to `per_prop` when given."""
    n = {"sat": 0, "unsat": 0}
    wrong = cex_ok = cex_bad = 0
    own = proc = 0.0
    for onnx, vnnlib, timeout, _, _ in instances:
        r = res[(onnx, vnnlib)]
        word = r["result"]
        sec = float(r["seconds"]) if r["seconds"] != "nan" else timeout
        own += sec
        proc += float(r["process_seconds"]) if r.get("process_seconds") else sec
        p = per_prop.setdefault(vnnlib, {}).setdefault(tool, [0, 0, 0.0]) if per_prop is not None else [0, 0, 0.0]
        p[0] += 1
        p[2] += sec
        want = published[(onnx, vnnlib)]["expected"]
        if word in n:
            n[word] += 1
            p[1] += 1
            if want in ("sat", "unsat") and word != want:
                wrong += 1
                print(f"WRONG {tool}: {onnx} {vnnlib}: {word}, the published tools say {want}")
        if word == "sat":
            f = os.path.join(work, f"results_{tool}", result_name(onnx, vnnlib))
            ok, why = check_counterexample(work, r["onnx"], r["vnnlib"], f, tool == "magnets")
            cex_ok += ok
            cex_bad += not ok
            if not ok:
                print(f"BAD COUNTEREXAMPLE {tool}: {onnx} {vnnlib}: {why}")
    label = f"{tool} (here)" if per_prop is not None else f"{tool} (here), the {len(instances)} instances it ran"
    row = [label, len(instances), n["sat"] + n["unsat"], n["sat"], n["unsat"], len(instances) - n["sat"] - n["unsat"],
           wrong, cex_ok, cex_ok + cex_bad, own, proc]
    return row, wrong, cex_bad


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("benchmark", choices=sorted(SUITES))
    ap.add_argument("--suite-dir", required=True)
    ap.add_argument("--tools", default="magnets,marabou")
    ap.add_argument("--work")
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--results")
    ap.add_argument("--marabou-workers", type=int, default=1,
                    help="Marabou's workers (default 1, its default; above 1 its split-and-conquer mode)")
    ap.add_argument("--note", action="append", default=[],
                    help="a line for the results file's notes (how the runs were made, where it matters)")
    args = ap.parse_args()
    year, instances_csv, published_tools, what = SUITES[args.benchmark]
    work = args.work or os.path.join("runs", "vnncomp", args.benchmark)
    instances = read_instances(args.suite_dir, instances_csv)
    setup_work(work, args.suite_dir, instances)
    published = {(r["onnx"], r["vnnlib"]): r for r in
                 csv.DictReader(open(os.path.join(HERE, "published", f"{args.benchmark}_{year}.csv")))}
    missing = [k for k in ((i[0], i[1]) for i in instances) if k not in published]
    if missing:
        sys.exit(f"suite.py: {len(missing)} instances have no published answer, e.g. {missing[0]}")
    timeout_total = sum(i[2] for i in instances)
    rows, per_prop, bad = [], {}, 0
    results = {tool: run_tool(work, tool, args.reuse, args.marabou_workers) for tool in args.tools.split(",")}
    # a tool whose run was cut short (run_benchmark.py --from-log) covers its first instances only:
    # every tool is also tallied on those
    covered = [i for i in instances if all((i[0], i[1]) in res for res in results.values())]
    for tool, res in results.items():
        mine = [i for i in instances if (i[0], i[1]) in res]
        row, wrong, cex_bad = tally(tool, res, mine, published, work, per_prop if len(mine) == len(instances) else None)
        rows.append(row)
        if tool == "magnets":
            bad += wrong + cex_bad
    if len(covered) < len(instances):
        for tool, res in results.items():
            if len(res) == len(covered):
                continue  # its own row is that row
            row, _, _ = tally(tool, res, covered, published, work, None)
            row[0] = f"{tool} (here), the {len(covered)} instances every tool finished"
            rows.append(row)
    for t in published_tools:
        words = [published[(i[0], i[1])][f"{t}_result"] for i in instances]
        secs = [published[(i[0], i[1])][f"{t}_seconds"] for i in instances]
        solved = [w in ("sat", "unsat") for w in words]
        wrong = sum(w in ("sat", "unsat") and w != published[(i[0], i[1])]["expected"] for w, i in zip(words, instances))
        total = sum(float(s) if ok and s else i[2] for s, ok, i in zip(secs, solved, instances))
        rows.append([f"{t} ({year}, published)", len(instances), sum(solved), words.count("sat"), words.count("unsat"),
                     len(instances) - sum(solved), wrong, None, None, total, None])
    print(f"\n{what}: {len(instances)} instances, {timeout_total:.0f} s of timeouts in all\n")
    print("| tool | instances | solved | sat | unsat | unsolved | wrong | counterexamples holding | total s | as processes |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        cex = "" if r[7] is None else f"{r[7]} of {r[8]}"
        pr = "" if r[10] is None else f"{r[10]:.1f}"
        print(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]} | {r[5]} | {r[6]} | {cex} | {r[9]:.1f} | {pr} |")
    for r in rows:
        if "(here)" in r[0] and not r[0].startswith("magnets"):
            ours = next(o for o in rows if o[0].startswith("magnets") and o[1] == r[1] and "(here)" in o[0])
            print(f"{r[0]} / {ours[0]} total time: {r[9] / ours[9]:.1f}x")
    if args.results:
        write(args.results, args, what, year, instances, rows, per_prop, bad, work)
    sys.exit(1 if bad else 0)


def write(name, args, what, year, instances, rows, per_prop, bad, work):
    sys.path.insert(0, os.path.dirname(HERE))
    from provenance import column, package_version as version, provenance, this_command, write_results

    c = column
    columns = [c("tool", "tool"), c("instances", "instances"), c("solved", "solved"), c("sat", "sat"), c("unsat", "unsat"),
               c("unsolved", "unsolved"), c("wrong", "wrong"), c("cex_hold", "counterexamples holding in onnxruntime"),
               c("cex", "of"), c("total_s", "total s", 1), c("process_s", "total s as processes", 1)]
    # the tools that finished every instance
    tools = [t for t in args.tools.split(",") if any(t in v for v in per_prop.values())]
    prop_rows = []
    for vnnlib in sorted(per_prop, key=lambda v: (len(v), v)):
        cells = [vnnlib, per_prop[vnnlib][tools[0]][0]]
        for t in tools:
            cnt, solved, sec = per_prop[vnnlib].get(t, [0, 0, 0.0])
            cells += [solved, sec]
        prop_rows.append(cells)
    prop_cols = [c("property", "property"), c("instances", "instances")]
    for t in tools:
        prop_cols += [c(f"{t}_solved", f"{t}: solved"), c(f"{t}_s", f"{t}: s", 1)]
    text = (f"{what}. Every instance one process with the competition's timeout, on this machine (how the tools "
            "shared its cores: the notes). Total s: each tool's own time from reading the files to the answer (Marabou's Python "
            "start-up left out, in its favour), an unsolved instance counted at its timeout; as processes: the whole "
            "process per instance. The published rows are the competition's own runs "
            f"(VNN-COMP {year}, on its machines, start-up included), for scale. Wrong: against the answer every "
            f"published tool that answered agrees on. Our wrong answers and failed counterexamples: {bad}.")
    peers = {"maraboupy": f"{version('maraboupy')} ({args.marabou_workers} workers)", "onnxruntime": version("onnxruntime")}
    notes = [f"suite: the benchmark's folder of the competition's repository, `--suite-dir {args.suite_dir}`",
             f"published answers: `benches/vnncomp/published/{args.benchmark}_{year}.csv` "
             "(`benches/vnncomp/published.py`, from the competition's results repository)"] + args.note
    write_results(name, f"VNN-COMP's {args.benchmark}: magnets beside the peers run here and the published tools",
                  provenance(this_command(), runs=[os.path.join(work, "results_magnets")], peers=peers),
                  [{"id": "tools", "columns": columns, "rows": rows},
                   {"id": "properties", "caption": "per property, the tools run here that finished every instance", "columns": prop_cols,
                    "rows": prop_rows}], notes, text)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Run a folder of VNN-COMP-style instances end to end, as the competition does.

Usage:  python3 benches/vnncomp/run_benchmark.py DIR [--tool magnets|marabou] [--out RESULTS.csv]
            [--marabou-workers N] [--from-log LOG] [--resume] [--every K]

DIR holds instances.csv (onnx,vnnlib,timeout rows, paths relative to DIR). For each row the tool
runs once with the row's timeout:
  magnets  prepare_instance.sh then run_instance.sh (this folder), one process per instance; the
           time is the run's own (from the start of `verify` to the answer, reading the files
           included), the process's wall time beside it
  marabou  maraboupy 2.0 (pip install maraboupy), the network read from the row's ONNX (or the
           reference.csv's `marabou_onnx` column where Marabou's reader lacks an op), the
           property through MarabouCore.loadProperty, the time from reading the network to the
           answer (Python's start-up left out, in Marabou's favour)
Writes RESULTS.csv (default DIR/results_<tool>.csv: onnx,vnnlib,result,seconds,process_seconds;
`seconds` is the tool's own time as above, `process_seconds` the whole process's wall time), the
result files under DIR/results_<tool>/, and prints a summary (answers, total time).
"""
import argparse
import csv
import os
import re
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def result_name(onnx, vnnlib):
    """The result file of one instance: the network's and the property's names (a suite such as
    ACAS Xu asks the same property of many networks)."""
    stem = lambda p: os.path.basename(p).replace(".gz", "")
    return f"{stem(onnx)}__{stem(vnnlib)}.txt"


def run_magnets(root, onnx, vnnlib, timeout, out_file):
    args = ["v1", os.path.basename(root), os.path.join(root, onnx), os.path.join(root, vnnlib)]
    subprocess.run([os.path.join(HERE, "prepare_instance.sh"), *args], check=True)
    t = time.perf_counter()
    p = subprocess.run([os.path.join(HERE, "run_instance.sh"), *args, out_file, str(timeout)],
                       capture_output=True, text=True, timeout=timeout + 30)
    seconds = time.perf_counter() - t
    if p.returncode != 0 or not os.path.exists(out_file):
        return "error", seconds, seconds, p.stderr.strip()
    # the run's own time (from its start to the answer, reading the files included), printed last
    m = re.search(r" in ([0-9.]+) s \(", p.stderr)
    return open(out_file).readline().strip(), seconds, float(m.group(1)) if m else seconds, ""


MARABOU_SNIPPET = r"""
import sys, time, warnings
warnings.filterwarnings("ignore")
from maraboupy import Marabou
onnx, vnnlib, timeout, out, workers = sys.argv[1], sys.argv[2], int(float(sys.argv[3])), sys.argv[4], int(sys.argv[5])
t = time.perf_counter()
net = Marabou.read_onnx(onnx)
# more than one worker: split-and-conquer mode, the only one that uses them
opts = Marabou.createOptions(verbosity=0, timeoutInSeconds=timeout, numWorkers=workers, snc=workers > 1)
res, vals, stats = net.solve(verbose=False, options=opts, propertyFilename=vnnlib)
sec = time.perf_counter() - t
word = {"sat": "sat", "unsat": "unsat", "TIMEOUT": "timeout"}.get(res, "unknown")
with open(out, "w") as f:
    f.write(word + "\n")
    if word == "sat":
        ins = [vals[v] for v in net.inputVars[0].flatten()]
        outs = [vals[v] for v in net.outputVars[0].flatten()]
        items = [f"(X_{i} {v!r})" for i, v in enumerate(ins)] + [f"(Y_{j} {v!r})" for j, v in enumerate(outs)]
        f.write("(" + "\n ".join(items) + ")\n")
print(sec)
"""


def plain_copy(root, rel):
    """Marabou reads neither .onnx.gz nor .vnnlib.gz: a decompressed copy in DIR/results_marabou/plain."""
    path = os.path.join(root, rel)
    if not path.endswith(".gz"):
        return path
    import gzip
    os.makedirs(os.path.join(root, "results_marabou", "plain"), exist_ok=True)
    plain = os.path.join(root, "results_marabou", "plain", os.path.basename(path)[:-3])
    if not os.path.exists(plain):
        with gzip.open(path, "rb") as f, open(plain + ".tmp", "wb") as g:
            g.write(f.read())
        os.replace(plain + ".tmp", plain)
    return plain


def run_marabou(root, onnx, vnnlib, timeout, out_file, marabou_onnx, workers):
    net = plain_copy(root, marabou_onnx.get((onnx, vnnlib), onnx))
    prop = plain_copy(root, vnnlib)
    t = time.perf_counter()
    try:
        p = subprocess.run([sys.executable, "-c", MARABOU_SNIPPET, net, prop, str(timeout), out_file, str(workers)],
                           capture_output=True, text=True, timeout=timeout + 60)
    except subprocess.TimeoutExpired:
        with open(out_file, "w") as f:
            f.write("timeout\n")
        return "timeout", time.perf_counter() - t, float(timeout), "killed"
    wall = time.perf_counter() - t
    if p.returncode != 0 or not os.path.exists(out_file):
        return "error", wall, float("nan"), p.stderr.strip().splitlines()[-1] if p.stderr.strip() else "failed"
    solver = float(p.stdout.strip().splitlines()[-1])
    return open(out_file).readline().strip(), wall, solver, ""


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dir")
    ap.add_argument("--tool", default="magnets", choices=["magnets", "marabou"])
    ap.add_argument("--out")
    ap.add_argument("--from-log", metavar="LOG",
                    help="write RESULTS.csv from the printed log of an interrupted run (its finished instances, "
                         "in instances.csv's order) instead of running anything")
    ap.add_argument("--resume", action="store_true",
                    help="keep the instances RESULTS.csv already holds and run the rest")
    ap.add_argument("--every", type=int, default=1, metavar="K",
                    help="run every K-th instance of instances.csv only (the first, then every K-th after it)")
    ap.add_argument("--marabou-workers", type=int, default=1,
                    help="Marabou's workers (above 1: its split-and-conquer mode with that many)")
    args = ap.parse_args()
    root = args.dir
    rows = [r for r in csv.reader(open(os.path.join(root, "instances.csv"))) if r]
    marabou_onnx = {}
    ref = os.path.join(root, "reference.csv")
    if os.path.exists(ref):
        for r in csv.DictReader(open(ref)):
            marabou_onnx[(r["onnx"], r["vnnlib"])] = r["marabou_onnx"]
    res_dir = os.path.join(root, f"results_{args.tool}")
    os.makedirs(res_dir, exist_ok=True)
    out = args.out or os.path.join(root, f"results_{args.tool}.csv")
    results, counts, total, total_wall = [], {}, 0.0, 0.0
    if args.from_log:
        line = re.compile(r"^\[(\d+)/(\d+)\] (\S+): (\w+) ([0-9.na]+) s \(([0-9.]+) s process\)")
        for m in filter(None, map(line.match, open(args.from_log))):
            k, n = int(m.group(1)), int(m.group(2))
            onnx, vnnlib, _ = rows[k - 1]
            if n != len(rows) or m.group(3) != os.path.basename(vnnlib):
                sys.exit(f"run_benchmark.py: {args.from_log} line [{k}/{n}] is not instance {k} of {len(rows)}")
            results.append((onnx, vnnlib, m.group(4), m.group(5), m.group(6)))
        rows = []
        print(f"{len(results)} finished instances read from {args.from_log}")
    if args.resume and not args.from_log and os.path.exists(out):
        results = [tuple(r) for r in list(csv.reader(open(out)))[1:] if r]
        print(f"{len(results)} finished instances kept from {out}")
    done = {(r[0], r[1]) for r in results}
    rows = [r for r in rows[::args.every] if (r[0], r[1]) not in done]

    def write_csv():
        with open(out + ".tmp", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["onnx", "vnnlib", "result", "seconds", "process_seconds"])
            w.writerows(results)
        os.replace(out + ".tmp", out)

    for k, (onnx, vnnlib, timeout) in enumerate(rows):
        out_file = os.path.join(res_dir, result_name(onnx, vnnlib))
        if args.tool == "magnets":
            word, wall, sec, why = run_magnets(root, onnx, vnnlib, float(timeout), out_file)
        else:
            word, wall, sec, why = run_marabou(root, onnx, vnnlib, float(timeout), out_file, marabou_onnx, args.marabou_workers)
        results.append((onnx, vnnlib, word, f"{sec:.4f}", f"{wall:.4f}"))
        counts[word] = counts.get(word, 0) + 1
        total += sec if sec == sec else 0.0
        total_wall += wall
        print(f"[{k + 1}/{len(rows)}] {os.path.basename(vnnlib)}: {word} {sec:.3f} s ({wall:.3f} s process) {why}",
              flush=True)
        write_csv()  # after every instance: a run cut short keeps what it finished (--resume)
    write_csv()
    counts = {}
    for r in results:
        counts[r[2]] = counts.get(r[2], 0) + 1
    total = sum(float(r[3]) for r in results if r[3] != "nan")
    total_wall = sum(float(r[4]) for r in results)
    summary = ", ".join(f"{n} {w}" for w, n in sorted(counts.items()))
    print(f"{args.tool}: {len(results)} instances: {summary}; total {total:.2f} s ({total_wall:.2f} s as processes); {out}")


if __name__ == "__main__":
    main()

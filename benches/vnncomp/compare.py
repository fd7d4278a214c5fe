#!/usr/bin/env python3
"""Check the answers of run_benchmark.py against the MILP reference and each other, check every
`sat` counterexample in onnxruntime, and print the table (benches/results/vnncomp_generated.json holds its last one).

Usage:  python3 benches/vnncomp/compare.py DIR [--tools magnets,marabou] [--results NAME] [--note TEXT]

With --results, also benches/results/NAME.json (and its rendering): the table, the instance
counts, the tools' versions.

Reads DIR/reference.csv (make_instances.py), DIR/results_<tool>.csv and DIR/results_<tool>/*.txt.
A counterexample checks out when its inputs lie in the property's box (as float32 values) and
onnxruntime's float32 outputs at those inputs satisfy the property. The VNN-LIB reader here is
written independently of the Rust one (its own s-expression parser and normal form).
Exit status 1 when any answer is wrong or any counterexample fails.
"""
import argparse
import csv
import gzip
import os
import re
import sys

import numpy as np
import onnxruntime as ort

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from run_benchmark import result_name  # noqa: E402


def read_text(path):
    data = open(path, "rb").read()
    if data[:2] == b"\x1f\x8b":
        data = gzip.decompress(data)
    return data


def sexps(text):
    text = re.sub(r";[^\n]*", "", text)
    tokens = re.findall(r"\(|\)|[^\s()]+", text)
    stack, top = [[]], None
    for t in tokens:
        if t == "(":
            stack.append([])
        elif t == ")":
            e = stack.pop()
            stack[-1].append(e)
        else:
            stack[-1].append(t)
    top = stack[0]
    return top


def term(e, env):
    if isinstance(e, str):
        return env[e] if e in env else float(e)
    op, *args = e
    vals = [term(a, env) for a in args]
    if op == "+":
        return sum(vals)
    if op == "-":
        return -vals[0] if len(vals) == 1 else vals[0] - sum(vals[1:])
    if op == "*":
        p = 1.0
        for v in vals:
            p *= v
        return p
    raise ValueError(op)


def holds(e, env):
    op, *args = e
    if op == "and":
        return all(holds(a, env) for a in args)
    if op == "or":
        return any(holds(a, env) for a in args)
    a, b = term(args[0], env), term(args[1], env)
    return {"<=": a <= b, "<": a < b, ">=": a >= b, ">": a > b}[op]


def near_input_bound(e, env):
    """Whether `e` is an input bound (X_i <= c or >= c) that env meets within tolerance."""
    if not (e[0] in ("<=", ">=") and isinstance(e[1], str) and e[1].startswith("X_") and isinstance(e[2], str)):
        return False
    a, b = env[e[1]], float(e[2])
    return abs(a - b) <= 1e-4 * (1 + abs(b)) or holds(e, env)


def check_counterexample(root, onnx_rel, vnnlib_rel, result_file, exact_f32):
    """(ok, why) for the counterexample in result_file, its inputs rounded to float32 (which
    they must already be when `exact_f32`)."""
    text = open(result_file).read().split("\n", 1)
    if len(text) < 2:
        return False, "no counterexample after sat"
    pairs = re.findall(r"\((X_\d+|Y_\d+)\s+([^\s()]+)\)", text[1])
    vals = {k: float(v) for k, v in pairs}
    forms = sexps(read_text(os.path.join(root, vnnlib_rel)).decode())
    n_x = sum(1 for f in forms if f[0] == "declare-const" and f[1].startswith("X_"))
    x = np.array([vals[f"X_{i}"] for i in range(n_x)], dtype=np.float32)
    if exact_f32 and not all(float(x[i]) == vals[f"X_{i}"] for i in range(n_x)):
        return False, "inputs are not float32 values"
    sess = ort.InferenceSession(read_text(os.path.join(root, onnx_rel)))
    inp = sess.get_inputs()[0]
    # the model's own input shape where it is fixed (ACAS Xu's is 1 x 1 x 1 x 5), else a batch of one
    shape = inp.shape if all(isinstance(d, int) for d in inp.shape) and np.prod(inp.shape) == n_x else [1, n_x]
    y = sess.run(None, {inp.name: x.reshape(shape)})[0].reshape(-1).astype(np.float64)
    env = {f"X_{i}": float(x[i]) for i in range(n_x)}
    env.update({f"Y_{j}": float(v) for j, v in enumerate(y)})
    # strict for our tool (it promises float32 inputs inside the box); other tools' float64
    # counterexamples are rounded to float32 and may then sit 1 ulp outside the box: their
    # input bounds are checked with a tolerance of 1e-4 (relative), as VNN-COMP does
    for f in forms:
        if f[0] != "assert":
            continue
        if not exact_f32 and near_input_bound(f[1], env):
            continue
        if not holds(f[1], env):
            return False, f"assertion {f[1]} fails (onnxruntime outputs {y.tolist()})"
    return True, ""


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dir")
    ap.add_argument("--tools", default="magnets,marabou")
    ap.add_argument("--results", help="write benches/results/RESULTS.json and its rendering")
    ap.add_argument("--note", action="append", default=[],
                    help="a line for the results file's notes (which runs are reused, where it matters)")
    args = ap.parse_args()
    root = args.dir
    ref = {(r["onnx"], r["vnnlib"]): r for r in csv.DictReader(open(os.path.join(root, "reference.csv")))}
    tools = [t for t in args.tools.split(",") if os.path.exists(os.path.join(root, f"results_{t}.csv"))]
    res = {t: {(r["onnx"], r["vnnlib"]): r for r in csv.DictReader(open(os.path.join(root, f"results_{t}.csv")))}
           for t in tools}
    bad = 0
    rows = []
    milp_total = sum(float(r["milp_seconds"]) for r in ref.values())
    for t in tools:
        answers = {"sat": 0, "unsat": 0, "timeout": 0, "unknown": 0, "error": 0}
        wrong, cex_ok, cex_bad, total, total_proc = 0, 0, 0, 0.0, 0.0
        for key, r in res[t].items():
            word = r["result"]
            answers[word] = answers.get(word, 0) + 1
            total += float(r["seconds"]) if r["seconds"] != "nan" else 0.0
            total_proc = None if total_proc is None or not r.get("process_seconds") else total_proc + float(r["process_seconds"])
            want = ref[key]["milp"]
            if word in ("sat", "unsat") and word != want:
                wrong += 1
                print(f"WRONG {t}: {key[1]}: {word}, the MILP says {want} (s* = {ref[key]['margin']})")
            if word == "sat":
                f = os.path.join(root, f"results_{t}", result_name(key[0], key[1]))
                ok, why = check_counterexample(root, key[0], key[1], f, t == "magnets")
                if ok:
                    cex_ok += 1
                else:
                    cex_bad += 1
                    print(f"BAD COUNTEREXAMPLE {t}: {key[1]}: {why}")
        # agreement between the tools where both answer
        bad += wrong + (cex_bad if t == "magnets" else 0)
        rows.append((t, answers, wrong, cex_ok, cex_bad, total, total_proc))
    if len(tools) == 2:
        a, b = tools
        both = [k for k in res[a] if k in res[b] and res[a][k]["result"] in ("sat", "unsat")
                and res[b][k]["result"] in ("sat", "unsat")]
        disagree = [k for k in both if res[a][k]["result"] != res[b][k]["result"]]
        print(f"{a} and {b} both answer {len(both)} instances and disagree on {len(disagree)}")
        bad += len(disagree)
    print()
    print(f"{len(ref)} instances ({sum(r['milp'] == 'sat' for r in ref.values())} sat, "
          f"{sum(r['milp'] == 'unsat' for r in ref.values())} unsat by the MILP, {milp_total:.1f} s of MILP)")
    print()
    print("| tool | sat | unsat | timeout | unknown | error | wrong | counterexamples that hold in onnxruntime "
          "| total s | total s as processes |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for t, ans, wrong, ok, nok, total, proc in rows:
        print(f"| {t} | {ans['sat']} | {ans['unsat']} | {ans['timeout']} | {ans['unknown']} | {ans['error']} | "
              f"{wrong} | {ok} of {ok + nok} | {total:.2f} | {'-' if proc is None else f'{proc:.2f}'} |")
    print(f"| big-M MILP (scipy/HiGHS) | | | | | | | | {milp_total:.2f} | |")
    if len(rows) == 2 and rows[0][5] > 0:
        print(f"\n{rows[1][0]} / {rows[0][0]} total time: {rows[1][5] / rows[0][5]:.1f}x")
    if args.results:
        write(args.results, root, ref, rows, milp_total, bad, args.note)
    sys.exit(1 if bad else 0)


def write(name, root, ref, rows, milp_total, bad, extra_notes=()):
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    from provenance import column, package_version as version, provenance, this_command, write_results

    c = column
    table = [[t, ans["sat"], ans["unsat"], ans["timeout"] + ans["unknown"] + ans["error"], wrong, ok, ok + nok, total,
              proc] for t, ans, wrong, ok, nok, total, proc in rows]
    table.append(["big-M MILP (scipy/HiGHS)", None, None, None, None, None, None, milp_total, None])
    columns = [c("tool", "tool"), c("sat", "sat"), c("unsat", "unsat"), c("unanswered", "timeout / unknown / error"),
               c("wrong", "wrong"), c("cex_hold", "counterexamples that hold in onnxruntime"), c("cex", "of"),
               c("total_s", "total s", 2), c("process_s", "total s as processes", 2)]
    n_sat = sum(r["milp"] == "sat" for r in ref.values())
    text = (f"{len(ref)} instances ({n_sat} sat, {len(ref) - n_sat} unsat by the big-M MILP, the reference). Total s: "
            "each tool's own time from reading the network to the answer (Marabou's Python start-up left out); as "
            "processes: our run_instance.sh per instance, as VNN-COMP runs tools. Disagreements and wrong answers "
            f"found: {bad}.")
    peers = {"maraboupy": version("maraboupy"), "onnxruntime": version("onnxruntime"), "scipy": version("scipy"),
             "torch": version("torch")}
    notes = [f"instances: `python3 benches/vnncomp/make_instances.py --out {os.path.relpath(root)} --count {len(ref)}`",
             f"runs: `python3 benches/vnncomp/run_benchmark.py {os.path.relpath(root)} [--tool marabou]`"]
    notes += list(extra_notes)
    write_results(name, f"{len(ref)} generated VNN-LIB instances: magnets against Marabou and the big-M MILP",
                  provenance(this_command(), peers=peers), [{"id": "tools", "columns": columns, "rows": table}],
                  notes, text)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Whether two pipeline run directories are the same run but for timings: the check a refactor
owes (`magnets pipeline ENV --seed N` by the binary before and after, into two directories).

    python3 benches/same_run.py runs/before runs/after

Every file of either directory is compared: JSON without its timing fields (names ending in
`_s` or holding `_s_`, `wall*`, `*_ns_*`, `inference_ns*`, `elapsed`, `took`) and with the run
directory's own path in strings made `RUN`; CSV without its `wall_s` column; a Markdown file
beside a JSON file of the same name is that file's rendering (its timing cells unmarked) and
is not compared; everything else byte for byte. Prints each difference (a JSON field by its
path) and exits 1 if there is any. (The pipeline's reach stage is time-budgeted: its horizon
differs between runs on a loaded machine.)
"""
import csv
import io
import json
import os
import re
import sys

TIMING = re.compile(r"(^wall|_s$|_s_|^s$|seconds|_ns_|^inference_ns|elapsed|took)")


def strip(value, root):
    if isinstance(value, dict):
        return {k: strip(v, root) for k, v in value.items() if not TIMING.search(k)}
    if isinstance(value, list):
        return [strip(v, root) for v in value]
    if isinstance(value, str):
        return value.replace(root, "RUN")
    return value


def differences(a, b, path=""):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if a.get(k) != b.get(k):
                yield from differences(a.get(k), b.get(k), f"{path}/{k}")
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            if x != y:
                yield from differences(x, y, f"{path}[{i}]")
    else:
        yield f"{path or '/'}: {str(a)[:60]} | {str(b)[:60]}"


def without_wall(text):
    rows = list(csv.reader(io.StringIO(text)))
    if not rows or "wall_s" not in rows[0]:
        return rows
    k = rows[0].index("wall_s")
    return [r[:k] + r[k + 1:] for r in rows]


def compare(a_dir, b_dir, rel):
    a, b = os.path.join(a_dir, rel), os.path.join(b_dir, rel)
    if not os.path.exists(a) or not os.path.exists(b):
        return [f"only in {a_dir if os.path.exists(a) else b_dir}"]
    if rel.endswith(".json"):
        x = strip(json.load(open(a)), a_dir.rstrip("/"))
        y = strip(json.load(open(b)), b_dir.rstrip("/"))
        return list(differences(x, y))
    if rel.endswith(".csv"):
        return [] if without_wall(open(a).read()) == without_wall(open(b).read()) else ["rows differ"]
    return [] if open(a, "rb").read() == open(b, "rb").read() else ["bytes differ"]


def files(root):
    for d, _, names in os.walk(root):
        for n in names:
            yield os.path.relpath(os.path.join(d, n), root)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    a_dir, b_dir = sys.argv[1], sys.argv[2]
    rels = sorted(set(files(a_dir)) | set(files(b_dir)))
    rels = [r for r in rels if not (r.endswith(".md") and r[:-3] + ".json" in rels)]
    found = 0
    for rel in rels:
        for d in compare(a_dir, b_dir, rel):
            print(f"{rel}: {d}")
            found += 1
    print(f"{len(rels)} files, {found} differences but timings")
    sys.exit(1 if found else 0)


if __name__ == "__main__":
    main()

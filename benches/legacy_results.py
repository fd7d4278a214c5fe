#!/usr/bin/env python3
"""Results written before results were data, turned into results files (`NAME.json`) without
changing a value, and marked as dated: their commit and machine were not recorded.

- A Markdown results file as the commit LEGACY_COMMIT holds it (`git show
  LEGACY_COMMIT:benches/results/NAME.md`, the command's own output): its title line's command
  and date as the provenance, each `##` section a table (its paragraphs the table's text).
- A table README.md quoted at LEGACY_COMMIT, whose run directories were not kept (`README`
  below: the table found by a piece of its header row, with the command and date the README
  named for it). These are the numbers a reader saw; a results file of its own replaces each
  one when its command is run again.

Each cell is a number where it is one (the column's decimals as printed), text otherwise.

    python3 benches/legacy_results.py thresholds thresholds_seeds30-49
    python3 benches/legacy_results.py --readme          # every table of README below

The commit and machine of these runs were not recorded, and the files say so. The scripts that
wrote them (`benches/ppo_thresholds.py`, `benches/time_to_solve.py`) write their own tables
(under their `--out`), which the next run of them turns into a results file by hand here.
"""
import json
import os
import re
import subprocess
import sys

from provenance import ROOT, provenance, write_results

LEGACY_COMMIT = "16c30a4"
NUMBER = re.compile(r"^-?\d+(\.\d+)?$")


def show(path):
    """The lines of `path` as LEGACY_COMMIT holds it."""
    return subprocess.run(["git", "-C", ROOT, "show", f"{LEGACY_COMMIT}:{path}"], capture_output=True, text=True,
                          check=True).stdout.splitlines()


def slug(name, taken):
    base = re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_") or "col"
    key, n = base, 2
    while key in taken:
        key, n = f"{base}_{n}", n + 1
    taken.add(key)
    return key


def table(rows, caption, text, tid):
    header, body = rows[0], rows[2:]
    taken, columns = set(), []
    cells = [[c for c in r] + [""] * (len(header) - len(r)) for r in body]
    for i, name in enumerate(header):
        col = {"key": slug(name, taken), "name": name}
        values = [r[i] for r in cells if r[i] != ""]
        if values and all(NUMBER.match(v) for v in values):
            places = {len(v.split(".")[1]) if "." in v else 0 for v in values}
            if len(places) == 1:
                d = places.pop()
                if d:
                    col["decimals"] = d
                for r in cells:
                    r[i] = None if r[i] == "" else (float(r[i]) if d else int(r[i]))
        columns.append(col)
    for r in cells:
        for i, c in enumerate(r):
            if c == "":
                r[i] = None
    t = {"id": tid, "columns": columns, "rows": cells}
    if caption:
        t["caption"] = caption
    if text:
        t["text"] = text
    return t


def split_row(line):
    return [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]


def refuse_measured(name):
    """Stop before a conversion would overwrite a results file its own command wrote since."""
    path = os.path.join(ROOT, "benches", "results", name + ".json")
    if os.path.exists(path) and not json.load(open(path))["provenance"]["commit"].startswith("unrecorded"):
        sys.exit(f"{path} was measured since (its commit is recorded): not converted over it")


def convert(name):
    refuse_measured(name)
    md = show(f"benches/results/{name}.md")
    title = md[0].lstrip("# ").strip()
    m = re.match(r"`([^`]+)`\s*(.*)", title)
    command, rest = (m.group(1), m.group(2)) if m else (title, "")
    date = re.search(r"\d{4}-\d{2}-\d{2}", title)
    tables, caption, paragraph, rows, intro = [], None, [], [], []
    ids = set()

    def flush():
        nonlocal rows, paragraph
        if rows:
            tables.append(table(rows, caption, "\n\n".join(paragraph) or None, slug(caption or "table", ids)))
            rows, paragraph = [], []

    block = []
    for line in md[1:]:
        if line.startswith("## "):
            flush()
            if paragraph and not tables:
                intro.extend(paragraph)
                paragraph = []
            caption = line[3:].strip()
        elif line.startswith("|"):
            if block:
                paragraph.append(" ".join(block))
                block = []
            rows.append(split_row(line))
        elif line.strip():
            if rows:
                flush()
            block.append(line.strip())
        else:
            if block:
                paragraph.append(" ".join(block))
                block = []
    if block:
        paragraph.append(" ".join(block))
    flush()
    trailing = paragraph
    if not tables:
        sys.exit(f"{name}.md holds no table")
    prov = provenance(command)
    prov["commit"] = "unrecorded (written before results files carried a commit)"
    prov["date"] = date.group(0) if date else "unrecorded"
    prov["machine"] = "this project's 2-core machine (its CPU model was not recorded then)"
    notes = [f"as first written: {rest.strip()}" if rest else "as first written",
             f"converted without changing a value by `python3 benches/legacy_results.py {name}` from "
             f"`git show {LEGACY_COMMIT}:benches/results/{name}.md`"]
    text = "\n\n".join(intro + (["After the tables: " + " ".join(trailing)] if trailing else [])) or None
    write_results(name, f"`{command}`", prov, tables, notes, text)


# name: (title, command, [(table id, caption, a piece of the header row, its occurrence)])
README = {
    "lunarlander_fidelity": (
        "LunarLander on rapier2d against Box2D: Gymnasium's heuristic over seeds 0-499",
        "cargo test --release --test lunar_lander -- --nocapture",
        [("heuristic", None, "| variant | Gymnasium / Box2D", 0)]),
    "bipedalwalker": (
        "BipedalWalker on rapier2d: statistics against Box2D, PPO and MAGNets per seed, Table 8 at Layer-M 4",
        "cargo test --release --test bipedal_walker -- --nocapture; magnets table2 --envs bipedalwalker --seeds "
        "0,1,2,3; magnets table8 --envs bipedalwalker --seeds 0",
        [("statistics", "Statistics over seeds 0-299 against Box2D", "| policy | Box2D: mean", 0),
         ("seeds", "PPO and MAGNets per seed, 100 report episodes", "| seed | PPO (original), 1e7 steps", 0),
         ("table8", "Table 8 at Layer-M 4, seed 0", "| MAGNets | 4x4 | 6x6 | 8x8 |", 0)]),
    "safety_speed": (
        "Safety Gym's Goal tasks: steps/s of one env on one core against safety-gymnasium",
        "V/bin/python benches/safety_speed.py",
        [("speed", None, "| task | safety-gymnasium (MuJoCo) |", 0)]),
    "gym_bridge": (
        "The Gymnasium bridge: steps/s in and out of process against Python's own env.step",
        "cargo bench --features gym --bench gym_bridge; python3 benches/gym_direct.py [--env Hopper-v5]",
        [("throughput", None, "| | InvertedPendulum-v5 | Hopper-v5 |", 0)]),
    "reach": (
        "Closed-loop reach from Gymnasium's reset box, and ARCH-COMP's single pendulum",
        "magnets reach <env> --policy runs/<env>-s0/<policy>.json",
        [("properties", None, "| property (from Gymnasium's reset box)", 0),
         ("arch_single_pendulum", "ARCH-COMP's single pendulum", "| question (this 2-core machine", 0)]),
    "table2": (
        "The paper's Table 2, seeds 0-3 (VIPER and PIRL before the one DAgger loop)",
        "magnets table2 --seeds 0,1,2,3 --runs runs/table2",
        [("table2", None, "| | CartPole-v1 | MountainCarContinuous-v0 |", 0)]),
    "table8": (
        "The paper's Table 8, seed 0", "magnets table8 --seeds 0 --config benches/table-verify-budget.toml",
        [("table8", None, "| env | Layer-M | MAGNet | seeds |", 0)]),
    "table7": (
        "The paper's Table 7, seed 0 (MuJoCo 4.1 through Gymnasium 1.4)",
        "magnets table7 --seeds 0 --config benches/table-verify-budget.toml",
        [("table7", None, "| env | Layer-M | MAGNet | seeds |", 1)]),
    "thresholds_summary": (
        "The defaults on seeds they were not tuned on: the summary of thresholds_seeds30-49",
        "python3 benches/ppo_thresholds.py --seeds ...",
        [("summary", None, "| env | unseen seeds, final defaults |", 0)]),
}


def readme_table(lines, piece, occurrence):
    starts = [i for i, l in enumerate(lines) if l.startswith(piece)]
    if len(starts) <= occurrence:
        sys.exit(f"README.md at {LEGACY_COMMIT} has no table {piece!r} (occurrence {occurrence})")
    i = starts[occurrence]
    rows = []
    while i < len(lines) and lines[i].startswith("|"):
        rows.append(split_row(lines[i]))
        i += 1
    return rows


def written(rows):
    """The README commit that wrote the last of these rows as they stand, and its date: each row's
    introduction is the oldest commit whose diff adds or removes that exact text."""
    found = []
    for r in rows:
        line = "| " + " | ".join(r) + " |"
        out = subprocess.run(["git", "-C", ROOT, "log", "--format=%ct %h %cs", "-S", line, f"{LEGACY_COMMIT}", "--",
                              "README.md"], capture_output=True, text=True, check=True).stdout.split("\n")
        entries = [e.split() for e in out if e.strip()]
        if entries:
            found.append(entries[-1])
    return max(found, key=lambda e: int(e[0])) if found else None


def convert_readme(name):
    refuse_measured(name)
    title, command, specs = README[name]
    lines = show("README.md")
    found = [readme_table(lines, piece, k) for _, _, piece, k in specs]
    tables = [table(rows, caption, None, tid) for rows, (tid, caption, _, _) in zip(found, specs)]
    last = written([r for rows in found for r in rows[2:]])
    prov = provenance(command)
    prov["commit"] = (f"unrecorded (the run directories were not kept); README.md quoted these rows from commit "
                      f"{last[1]}" if last else "unrecorded (the run directories were not kept)")
    prov["date"] = f"{last[2]} (the commit that quoted them; measured then or before)" if last else "unrecorded"
    prov["machine"] = "this project's 2-core machine (its CPU model was not recorded then)"
    notes = [f"quoted in README.md at {LEGACY_COMMIT}; converted without changing a value by "
             f"`python3 benches/legacy_results.py --readme`",
             "dated: a results file of its own replaces this one when its command is run again"]
    write_results(name, title, prov, tables, notes)


if __name__ == "__main__":
    if sys.argv[1:] == ["--readme"]:
        for n in README:
            convert_readme(n)
    else:
        for n in sys.argv[1:]:
            convert(n)

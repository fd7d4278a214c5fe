#!/usr/bin/env python3
"""Results files written as Markdown before results were data, turned into results files
(`NAME.json`) without changing a value: the Markdown as the commit LEGACY_COMMIT holds it
(`git show LEGACY_COMMIT:benches/results/NAME.md`, the command's own output), its title line's
command and date as the provenance, each `##` section a table (its paragraphs the table's text),
each cell a number where it is one (the column's decimals as printed) and text otherwise.

    python3 benches/legacy_results.py thresholds thresholds_seeds30-49 time_to_solve

The commit and machine of these runs were not recorded, and the files say so. The scripts that
wrote them (`benches/ppo_thresholds.py`, `benches/time_to_solve.py`) write their own tables
(under their `--out`), which the next run of them turns into a results file by hand here.
"""
import re
import subprocess
import sys

from provenance import ROOT, provenance, write_results

LEGACY_COMMIT = "16c30a4"
NUMBER = re.compile(r"^-?\d+(\.\d+)?$")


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


def convert(name):
    md = subprocess.run(["git", "-C", ROOT, "show", f"{LEGACY_COMMIT}:benches/results/{name}.md"], capture_output=True,
                        text=True, check=True).stdout.splitlines()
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


if __name__ == "__main__":
    for n in sys.argv[1:]:
        convert(n)

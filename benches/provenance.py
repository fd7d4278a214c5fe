"""The provenance every results file in benches/results/ carries: the command line, the
commit of the tree, the binaries that made its runs (`magnets --version`, which names the commit
a binary was built from, recorded beside each run as `RUN.version` when the run is made: a
results file re-rendered later from finished runs still names the binary that made them), the
date, the machine and the peer tools' versions; and the writing of a results file (`NAME.json`, the
format `src/results/file.rs` documents, then `magnets results render` for its `NAME.md` and the
tables README.md and docs/ quote). Imported by the scripts beside it."""
import datetime
import os
import platform
import subprocess
import json
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _git(*args):
    return subprocess.run(["git", "-C", ROOT, *args], capture_output=True, text=True).stdout.strip()


def tree_commit():
    """HEAD, marked where tracked files differ from it (the results files, README.md and docs/
    aside: they are what these scripts write and render, and change no number)."""
    dirty = _git("status", "--porcelain", "--untracked-files=no", "--", ".", ":!benches/results", ":!README.md", ":!docs")
    return _git("rev-parse", "--short", "HEAD") + (" (with uncommitted changes)" if dirty else "")


def binary_version(binary):
    out = subprocess.run([binary, "--version"], capture_output=True, text=True)
    return out.stdout.strip() or "?"


def note_binary(binary, run):
    """Record which binary makes `run` (a run directory), before it runs."""
    with open(run.rstrip("/") + ".version", "w") as f:
        f.write(binary_version(binary) + "\n")


def made_by(runs):
    """The distinct recorded binaries of `runs` ("unrecorded" for a run made before they were)."""
    def one(run):
        path = run.rstrip("/") + ".version"
        return open(path).read().strip() if os.path.exists(path) else "unrecorded"
    return sorted({one(r) for r in runs})


def machine():
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    return f"{platform.system()} {platform.machine()}, {os.cpu_count()} cores, {cpu}"


def header(command, runs=()):
    """The opening lines: `command` as a title, then the commit, the binaries that made `runs`,
    the date (UTC) and the machine."""
    lines = [f"# `{command.rstrip()}`", "", f"- commit: {tree_commit()}"]
    if runs:
        lines.append(f"- runs made by: {'; '.join(made_by(runs))}")
    lines += [f"- date: {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%dT%H:%MZ}", f"- machine: {machine()}"]
    return lines


def provenance(command, runs=(), peers=None):
    """The `provenance` object of a results file: `command` (its arguments appended when None is
    not given), the commit, the binaries that made `runs`, the date, the machine, `peers` (name:
    version)."""
    p = {"command": command.rstrip(), "commit": tree_commit(),
         "date": f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%dT%H:%MZ}", "machine": machine()}
    if runs:
        p["runs_made_by"] = made_by(runs)
    if peers:
        p["peers"] = dict(peers)
    return p


def package_version(module):
    """An installed Python package's version ("?" where it is not installed)."""
    try:
        from importlib.metadata import version
        return version(module)
    except Exception:
        return "?"


def this_command():
    """The command line this script was started with, as the results file names it."""
    script = os.path.relpath(os.path.abspath(sys.argv[0]), ROOT)
    return " ".join(["python3", script, *sys.argv[1:]])


def column(key, name, decimals=None):
    c = {"key": key, "name": name}
    if decimals is not None:
        c["decimals"] = decimals
    return c


def write_results(name, title, provenance, tables, notes=(), text=None, binary=None):
    """Write benches/results/NAME.json (whole, then renamed into place) and render it: NAME.md and
    every quoted table of README.md and docs/ (`magnets results render`, by `binary`)."""
    doc = {"title": title, "provenance": provenance, "notes": list(notes)}
    if text:
        doc["text"] = text
    doc["tables"] = tables
    path = os.path.join(ROOT, "benches", "results", name + ".json")
    with open(path + ".tmp", "w") as f:
        json.dump(doc, f, indent=1, ensure_ascii=False)
        f.write("\n")
    os.replace(path + ".tmp", path)
    binary = binary or os.path.join(ROOT, "target", "release", "magnets")
    subprocess.run([binary, "results", "render", "--root", ROOT], check=True, stdin=subprocess.DEVNULL)
    print("wrote", path)

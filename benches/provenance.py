"""The provenance every results file in benches/results/ opens with: the command line, the
commit of the tree, the binaries that made its runs (`magnets --version`, which names the commit
a binary was built from, recorded beside each run as `RUN.version` when the run is made: a
results file re-rendered later from finished runs still names the binary that made them), the
date and the machine. Imported by the scripts beside it."""
import datetime
import os
import platform
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _git(*args):
    return subprocess.run(["git", "-C", ROOT, *args], capture_output=True, text=True).stdout.strip()


def tree_commit():
    """HEAD, marked where tracked files differ from it (results files aside: they are what
    these scripts write)."""
    dirty = _git("status", "--porcelain", "--untracked-files=no", "--", ".", ":!benches/results")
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

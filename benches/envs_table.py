#!/usr/bin/env python3
"""The envs this build registers, as a results file: `magnets envs --json` (id, alias, spaces, time
limit, reward threshold), so the docs' table of envs is the registry's, never typed by hand.

    cargo build --release && python3 benches/envs_table.py       # a second

Writes benches/results/envs.json and its rendering.
"""
import json
import os
import subprocess

from provenance import ROOT, column, provenance, this_command, write_results

BIN = os.path.join(ROOT, "target", "release", "magnets")


def space(s):
    if s["type"] == "discrete":
        return f"Discrete({s['n']})"
    lo, hi = set(s["low"]), set(s["high"])
    bounds = f"{lo.pop():g}, {hi.pop():g}" if len(lo) == 1 and len(hi) == 1 else "…"
    return f"Box({bounds}, ({', '.join(map(str, s['shape']))},))"


def main():
    out = subprocess.run([BIN, "envs", "--json"], capture_output=True, text=True, check=True).stdout
    rows = []
    for line in out.splitlines():
        e = json.loads(line)
        if "error" in e:
            rows.append([e["id"], e["alias"], None, None, None, None, "bridged from Gymnasium (`--features gym`)"])
            continue
        obs = e["observation_space"]["shape"]
        rows.append([e["id"], e["alias"], space(e["action_space"]), obs[0] if len(obs) == 1 else str(obs),
                     e["max_episode_steps"], e["reward_threshold"], None])
    columns = [column("id", "id"), column("alias", "alias"), column("actions", "actions"),
               column("observations", "observations"), column("steps", "time limit"), column("threshold", "reward threshold"),
               column("note", "note")]
    write_results("envs", "The registered envs", provenance(this_command()), [{"id": "envs", "columns": columns, "rows": rows}],
                  notes=["`magnets envs --json`, one line an env"])


if __name__ == "__main__":
    main()

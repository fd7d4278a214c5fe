#!/usr/bin/env python3
"""Safety Gym's Goal tasks against safety-gymnasium in statistics: the lines tests/safety_gym.rs
prints (ours over 300 episodes per case against the reference episodes of
tests/fixtures/gym_safety.json, made by tests/fixtures/make_safety_fixtures.py), as a results file.

    python3 benches/safety_stats.py            # builds and runs the two tests, a few minutes

Writes benches/results/safety_stats.json and its rendering.
"""
import json
import os
import re
import subprocess
import sys

from provenance import ROOT, column, provenance, this_command, write_results

TESTS = ["goal_tasks_match_safety_gymnasium_in_statistics",
         "level_2_charges_vase_contacts_and_sliding_vases_as_safety_gymnasium"]
STAT = r"ours (-?[\d.]+) ± ([\d.]+), safety-gymnasium (-?[\d.]+) ± ([\d.]+) \(tolerance ([\d.]+)\)"
LEVEL = re.compile(r"(Point|Car) level (\d) (\w+) (\w+): " + STAT)
VASES = re.compile(r"(Safety\w+Goal2-v0) (\w+) per episode: " + STAT)
DECELERATION = re.compile(r"(Safety\w+Goal2-v0) sliding vases' deceleration: MuJoCo's median ([\d.]+) m/s² "
                          r"\(quartiles ([\d.]+), ([\d.]+)\); ours ([\d.]+)")


def main():
    out = subprocess.run(["cargo", "test", "--release", "--test", "safety_gym", "--", "--nocapture", "--test-threads", "1",
                          *TESTS], cwd=ROOT, capture_output=True, text=True, stdin=subprocess.DEVNULL)
    if out.returncode != 0:
        sys.exit(out.stdout[-3000:] + out.stderr[-3000:])
    text = out.stdout + out.stderr
    num = lambda xs: [float(x) for x in xs]
    levels = [[m[1], int(m[2]), m[3], m[4], *num(m.groups()[4:])] for m in LEVEL.finditer(text)]
    vases = [[m[1], m[2], *num(m.groups()[2:])] for m in VASES.finditer(text)]
    decel = [[m[1], *num(m.groups()[1:])] for m in DECELERATION.finditer(text)]
    if not levels or not vases or not decel:
        sys.exit("the tests printed no statistics lines: did their format change?")
    generator = json.load(open(os.path.join(ROOT, "tests", "fixtures", "gym_safety.json")))["generator"]
    stat = lambda d: [column("ours", "ours", d), column("ours_se", "± se", d), column("reference", "safety-gymnasium", d),
                      column("reference_se", "± se", d), column("tolerance", "tolerance", d)]
    tables = [
        {"id": "levels", "caption": "Episode statistics per robot, level and policy",
         "columns": [column("robot", "robot"), column("level", "level"), column("policy", "policy"),
                     column("quantity", "per episode")] + stat(3), "rows": levels},
        {"id": "vase_pushes", "caption": "Level 2's vases: steps per episode in contact, moving, in a hazard",
         "columns": [column("env", "env"), column("quantity", "steps")] + stat(2), "rows": vases},
        {"id": "deceleration", "caption": "A sliding vase's deceleration, m/s²",
         "columns": [column("env", "env"), column("median", "MuJoCo's median", 2), column("q1", "first quartile", 2),
                     column("q3", "third quartile", 2), column("ours", "ours", 1)], "rows": decel},
    ]
    notes = [f"reference: {generator} (`tests/fixtures/gym_safety.json`)",
             f"the lines of `cargo test --release --test safety_gym -- --nocapture {' '.join(TESTS)}`"]
    text = ("Ours and its standard error over 300 episodes per case; safety-gymnasium's over 30 (the Point; its "
            "level-1 random costs over 100), 100 (the Car) or 30 (vase_pushes) episodes. The tolerance is the "
            "test's bar on the difference of the means.")
    write_results("safety_stats", "Safety Gym's Goal tasks against safety-gymnasium in statistics",
                  provenance(this_command(), peers={"safety-gymnasium reference": generator}), tables, notes, text)


if __name__ == "__main__":
    sys.exit(main())

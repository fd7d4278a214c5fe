"""Gymnasium's scripted walker on Box2D and on ours, side by side, step by step in its gait:
the mean hull x of the walkers still up at steps 50 / 100 / 300 / 500, the share that fell,
the mean length, and how far the supporting foot (the right lower leg's front corner, on
which the walker stands through its first steps) slides between steps 20 and 60 — the
measurement that showed one rapier substep letting a planted foot creep (README,
BipedalWalker). Both walkers are driven by Gymnasium's own `BipedalWalkerHeuristics` on
their own observations; ours through `magnets env serve bipedalwalker`.

pip install "gymnasium[box2d]"; cargo build --release
python3 benches/bipedal_gait.py [--seeds 60] [--steps 600] [--magnets target/release/magnets]
"""
import argparse
import json
import math
import subprocess

import gymnasium as gym
import numpy as np
from gymnasium.envs.box2d import bipedal_walker as bw

LEG_DOWN, LEG_H = bw.LEG_DOWN, bw.LEG_H
LOWER_HALF_W = 0.8 * bw.LEG_W / 2


def rot(a, v):
    c, s = math.cos(a), math.sin(a)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def foot_corner(row):
    """The right lower leg's front bottom corner from the hull pose and the joint angles
    (row: hull x, y, angle, then hip 2 and knee 2)."""
    x, y, angle, hip, knee = row
    upper = angle + hip + 0.05  # Gymnasium creates leg +1 at angle +0.05
    knee_p = np.array([x, y]) + rot(angle, (0, LEG_DOWN)) + rot(upper, (0, -LEG_H))
    lower = upper + knee
    return knee_p + rot(lower, (0, -LEG_H / 2)) + rot(lower, (LOWER_HALF_W, -LEG_H / 2))


def box2d(seeds, steps):
    env = gym.make("BipedalWalker-v3")
    u = env.unwrapped
    episodes = []
    for seed in range(seeds):
        env.reset(seed=seed)
        heur = bw.BipedalWalkerHeuristics()
        s, r, term, trunc, _ = env.step(np.zeros(4))  # __main__'s first step; ours is past it
        rows = []
        while not (term or trunc) and len(rows) < steps:
            rows.append([u.hull.position[0], u.hull.position[1], u.hull.angle, u.joints[2].angle, u.joints[3].angle])
            s, r, term, trunc, _ = env.step(heur.step_heuristic(s))
        episodes.append((rows, bool(term and r == -100)))
    return episodes


def ours(seeds, steps, binary):
    p = subprocess.Popen([binary, "env", "serve", "bipedalwalker"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def ask(line):
        p.stdin.write(json.dumps(line) + "\n")
        p.stdin.flush()
        return json.loads(p.stdout.readline())

    episodes = []
    for seed in range(seeds):
        ans = ask({"reset": {"seed": seed}})
        heur = bw.BipedalWalkerHeuristics()
        rows, done, fell = [], False, False
        while not done and len(rows) < steps:
            st = ans["state"]  # hull x, y, angle, vx, vy, w, then (angle, speed) per joint
            rows.append([st[0], st[1], st[2], st[10], st[12]])
            ans = ask({"step": [float(a) for a in heur.step_heuristic(np.array(ans["obs"]))]})
            done = ans["terminated"] or ans["truncated"]
            fell = ans["terminated"] and ans["reward"] == -100
        episodes.append((rows, fell))
    p.stdin.close()
    p.wait()
    return episodes


def summary(name, episodes):
    xs = []
    for t in (50, 100, 300, 500):
        up = [rows[t][0] for rows, _ in episodes if len(rows) > t]
        xs.append(f"{np.mean(up):6.2f} ({len(up)})" if up else "     -")
    slide = [foot_corner(rows[60])[0] - foot_corner(rows[20])[0] for rows, _ in episodes if len(rows) > 60]
    fell = np.mean([f for _, f in episodes])
    length = np.mean([len(rows) for rows, _ in episodes])
    print(f"{name:6s} x at 50/100/300/500 (walkers up): {' '.join(xs)} | fell {fell:.3f} | length {length:.1f} | "
          f"foot slide, steps 20-60: {1000 * np.mean(slide):+.1f} mm (sd {1000 * np.std(slide):.1f})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=60)
    ap.add_argument("--steps", type=int, default=600, help="steps per episode at most")
    ap.add_argument("--magnets", default="target/release/magnets")
    a = ap.parse_args()
    summary("Box2D", box2d(a.seeds, a.steps))
    summary("ours", ours(a.seeds, a.steps, a.magnets))


if __name__ == "__main__":
    main()

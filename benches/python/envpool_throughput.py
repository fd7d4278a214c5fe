"""Steps/s from Python: magnets.make_vec against EnvPool, side by side in one run.

Random actions (drawn before the clock starts), batched calls, 2 threads, CartPole-v1 and
LunarLander-v3 with 8 and 64 envs; the median of --repeats timed runs of --seconds each.
Both sides autoreset (EnvPool's own mode; ours same-step).

    pip install ./python envpool
    python3 benches/python/envpool_throughput.py [--seconds 3] [--repeats 5] [--json out.json]
    python3 benches/python/envpool_throughput.py --results     # benches/results/envpool.json (~2 min)
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time

import numpy as np

import magnets


def actions_for(space_n: int | None, act_dim: int, num_envs: int, count: int, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    if space_n is not None:
        return [rng.integers(0, space_n, size=num_envs, dtype=np.int64) for _ in range(count)]
    return [rng.uniform(-1, 1, size=(num_envs, act_dim)).astype(np.float32) for _ in range(count)]


def timed(step, actions: list[np.ndarray], num_envs: int, seconds: float) -> float:
    """Steps/s: batched steps until `seconds` pass (checked every 64 calls)."""
    k, n = 0, len(actions)
    start = time.perf_counter()
    while True:
        for _ in range(64):
            step(actions[k % n])
            k += 1
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return k * num_envs / elapsed


def bench(env_id: str, num_envs: int, threads: int, seconds: float, repeats: int) -> dict:
    ours = magnets.make_vec(env_id, num_envs, num_threads=threads)
    ours.reset(seed=0)
    space = ours.single_action_space
    n = getattr(space, "n", None)
    act_dim = 1 if n is not None else space.shape[0]
    acts = actions_for(n, act_dim, num_envs, 1024, 0)
    import envpool

    theirs = envpool.make(env_id, env_type="gymnasium", num_envs=num_envs, num_threads=threads, seed=0)
    theirs.reset()
    their_acts = [a.astype(np.int32) for a in acts] if n is not None else acts
    rows = {"ours": [], "envpool": []}
    for _ in range(repeats):  # interleaved, so that drift on a shared machine hits both
        rows["ours"].append(timed(ours.step, acts, num_envs, seconds))
        rows["envpool"].append(timed(theirs.step, their_acts, num_envs, seconds))
    med = {k: statistics.median(v) for k, v in rows.items()}
    return {"env": env_id, "num_envs": num_envs, "threads": threads, "magnets_steps_per_s": med["ours"],
            "envpool_steps_per_s": med["envpool"], "ratio": med["ours"] / med["envpool"], "runs": rows}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seconds", type=float, default=3.0)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--json", help="write the results here")
    p.add_argument("--results", action="store_true", help="write benches/results/envpool.json and its rendering")
    a = p.parse_args()
    results = []
    print(f"{'env':<16} {'envs':>4} {'magnets steps/s':>16} {'envpool steps/s':>16} {'ratio':>7}")
    for env_id in ["CartPole-v1", "LunarLander-v3"]:
        for num_envs in [8, 64]:
            r = bench(env_id, num_envs, a.threads, a.seconds, a.repeats)
            results.append(r)
            print(f"{env_id:<16} {num_envs:>4} {r['magnets_steps_per_s']:>16,.0f} {r['envpool_steps_per_s']:>16,.0f} {r['ratio']:>6.2f}x",
                  flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1)
    if a.results:
        write(results, a)


def write(results: list[dict], a) -> None:
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    from provenance import column, provenance, this_command, write_results
    import envpool
    import gymnasium

    rows = [[r["env"], r["num_envs"], r["magnets_steps_per_s"], r["envpool_steps_per_s"], r["ratio"],
             min(r["runs"]["ours"]) / max(r["runs"]["envpool"]), max(r["runs"]["ours"]) / min(r["runs"]["envpool"])]
            for r in results]
    columns = [column("env", "env"), column("envs", "envs"), column("magnets", "magnets.make_vec steps/s", 0),
               column("envpool", "EnvPool steps/s", 0), column("ratio", "ratio of the medians", 2),
               column("ratio_low", "lowest ratio of a pair of runs", 2), column("ratio_high", "highest", 2)]
    peers = {"envpool": envpool.__version__, "gymnasium": gymnasium.__version__, "numpy": np.__version__}
    text = (f"Random actions drawn before the clock starts, batched calls, {a.threads} threads, both sides "
            f"autoresetting; the median of {a.repeats} timed runs of {a.seconds} s each, ours and EnvPool's "
            "interleaved. The last two columns bound the ratio over the runs (our slowest against their fastest, "
            "and the reverse).")
    write_results("envpool", "Steps/s from Python: magnets.make_vec against EnvPool", provenance(this_command(), peers=peers),
                  [{"id": "throughput", "columns": columns, "rows": rows}], text=text)


if __name__ == "__main__":
    main()

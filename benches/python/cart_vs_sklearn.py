"""VIPER's CART fit, ours against scikit-learn's DecisionTreeClassifier, side by side in one run.

The dataset: `n` states uniform in [-1, 1]^8 (numpy, seed 0) labelled by the argmax of four
fixed functions (linear plus a sine term each): a LunarLander-sized classification. Both fit a
tree of the same depth (Gini, min 1 sample per leaf) on the same states; we report the median
fit time of `repeats` fits, the nodes and the training accuracy of each.

    pip install scikit-learn && cargo build --release
    python3 benches/python/cart_vs_sklearn.py [--states 50000] [--depth 8] [--repeats 5]
"""

import argparse
import json
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
from sklearn.tree import DecisionTreeClassifier


def dataset(n, dim=8, classes=4):
    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, size=(n, dim)).astype(np.float32)
    w = rng.normal(size=(classes, dim))
    scores = x @ w.T + np.sin(3 * x[:, :classes])
    return x, scores.argmax(axis=1)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=50_000)
    ap.add_argument("--depth", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--magnets", default="target/release/magnets")
    a = ap.parse_args()
    x, y = dataset(a.states)
    times = []
    for _ in range(a.repeats):
        t = time.perf_counter()
        clf = DecisionTreeClassifier(max_depth=a.depth, criterion="gini", random_state=0).fit(x, y)
        times.append(time.perf_counter() - t)
    sk = {
        "tool": "sklearn", "fit_s": float(np.median(times)), "nodes": int(clf.tree_.node_count),
        "leaves": int(clf.get_n_leaves()), "train_accuracy": float((clf.predict(x) == y).mean()),
    }
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "cart.json"
        path.write_text(json.dumps({"dim": x.shape[1], "n_classes": 4, "states": x.ravel().tolist(),
                                    "labels": y.tolist()}))
        out = subprocess.run([a.magnets, "bench", "cart", "--data", str(path), "--depth", str(a.depth),
                              "--repeats", str(a.repeats)], check=True, capture_output=True, text=True)
    ours = json.loads(out.stdout)
    print(json.dumps(sk))
    print(json.dumps(ours))
    print(f"states {a.states}, depth {a.depth}: magnets {ours['fit_s']:.3f} s ({ours['nodes']} nodes, "
          f"accuracy {ours['train_accuracy']:.4f}), sklearn {sk['fit_s']:.3f} s ({sk['nodes']} nodes, "
          f"accuracy {sk['train_accuracy']:.4f}): {sk['fit_s'] / ours['fit_s']:.2f}x")


if __name__ == "__main__":
    main()

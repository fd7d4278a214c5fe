"""verify, verify_vnnlib and export from Python, checked against independent references:
onnxruntime's evaluation of the ONNX networks, the MILP answers committed with the VNN-COMP
instances, and a numpy forward pass of the exported policy's weights."""

import csv
import importlib.util
import json
import os
from pathlib import Path

import numpy as np
import pytest

import magnets

VNNCOMP = Path(__file__).resolve().parents[2] / "tests" / "fixtures" / "vnncomp"
NET = VNNCOMP / "onnx" / "net003_trained_4x32x4_s3.onnx"


def _onnxruntime():
    if importlib.util.find_spec("onnxruntime") is None:
        if os.environ.get("MAGNETS_REQUIRE_ONNXRUNTIME"):
            raise AssertionError("MAGNETS_REQUIRE_ONNXRUNTIME is set but onnxruntime is not installed")
        pytest.skip("onnxruntime is not installed")
    import onnxruntime

    return onnxruntime.InferenceSession(str(NET), providers=["CPUExecutionProvider"])


def _run(sess, x):
    name = sess.get_inputs()[0].name
    return sess.run(None, {name: np.asarray(x, dtype=np.float32).reshape(len(x), -1)})[0]


def test_verify_exact_ranges_bound_onnxruntime_samples():
    sess = _onnxruntime()
    lo, hi = [-0.5, -0.2, -0.1, -0.3], [0.5, 0.3, 0.1, 0.2]
    ranges = magnets.verify(NET, lo, hi)
    rng = np.random.default_rng(0)
    x = rng.uniform(lo, hi, size=(20_000, 4))
    y = _run(sess, x)
    for j, r in enumerate(ranges):
        assert r["exact"]
        assert r["min"] <= y[:, j].min() + 1e-5 and y[:, j].max() <= r["max"] + 1e-5
        # the extremes are attained where the verifier says
        at_max = _run(sess, [r["argmax"]])[0, j]
        at_min = _run(sess, [r["argmin"]])[0, j]
        assert abs(at_max - r["max"]) < 1e-4 and abs(at_min - r["min"]) < 1e-4
        assert all(l - 1e-9 <= v <= h + 1e-9 for v, l, h in zip(r["argmax"], lo, hi))


def test_verify_errors():
    with pytest.raises(ValueError, match="lo has 2 values, hi 1"):
        magnets.verify(NET, [0, 0], [1])
    with pytest.raises(ValueError, match="box dimension 0"):
        magnets.verify(NET, [1, 0, 0, 0], [0, 1, 1, 1])
    with pytest.raises(ValueError, match="dimensions"):
        magnets.verify(NET, [0, 0], [1, 1])
    with pytest.raises(OSError):
        magnets.verify("no/such/net.onnx", [0], [1])


def _reference():
    with open(VNNCOMP / "reference.csv") as f:
        return list(csv.DictReader(f))


def test_verify_vnnlib_agrees_with_the_milp():
    sess = _onnxruntime()
    rows = [r for r in _reference() if r["onnx"] == "onnx/net003_trained_4x32x4_s3.onnx" and r["milp"] in ("sat", "unsat")]
    assert len(rows) >= 3
    for row in rows:
        res = magnets.verify_vnnlib(VNNCOMP / row["onnx"], VNNCOMP / row["vnnlib"], timeout=60)
        assert res["answer"] == row["milp"], (row, res)
        if res["answer"] == "sat":
            # the counterexample's outputs, recomputed by onnxruntime
            np.testing.assert_allclose(_run(sess, [res["x"]])[0], res["y"], rtol=0, atol=1e-5)


def test_export_programs_match_a_numpy_forward_pass(tmp_path):
    policy = tmp_path / "policy.json"
    rng = np.random.default_rng(1)
    sizes = [4, 8, 2]
    layers = [
        {"w": rng.normal(size=(o, i)).round(3).tolist(), "b": rng.normal(size=o).round(3).tolist(), "relu": k == 0}
        for k, (i, o) in enumerate(zip(sizes, sizes[1:]))
    ]
    net = {"layers": layers}
    doc = {"env": "CartPole-v1", "kind": "original", "action_space": {"type": "discrete", "n": 2}, "net": {"relu": net}}
    policy.write_text(json.dumps(doc))
    files = magnets.export(policy, ["python", "onnx"], tmp_path / "out")
    assert {Path(f).name for f in files} >= {"policy.py", "policy.onnx"}
    spec = importlib.util.spec_from_file_location("exported_policy", tmp_path / "out" / "policy.py")
    program = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(program)
    for x in rng.uniform(-1, 1, size=(50, 4)):
        h = np.maximum(np.array(layers[0]["w"]) @ x + layers[0]["b"], 0)
        y = np.array(layers[1]["w"]) @ h + layers[1]["b"]
        assert program.get_action(list(x)) == int(np.argmax(y))
    with pytest.raises(ValueError, match="unknown format"):
        magnets.export(policy, ["pdf"], tmp_path / "bad")


def test_a_tree_policy_exports_its_programs_by_default(tmp_path):
    """A decision tree (VIPER's form) exported with no formats gets its programs (python, c,
    rust), as ``magnets export`` gives it: a tree is no network for ONNX, NNet or VNN-LIB.
    The Python program acts as the tree read by hand: push right when the pole leans right
    (x[2] > 0), unless the cart is far right (x[0] > 1)."""
    tree = {"in_dim": 4, "out_dim": 2, "nodes": [
        {"split": {"guard": {"terms": [[2, 1.0]], "threshold": 0.0}, "then": 1, "otherwise": 2}},
        {"leaf": {"action": 0}},
        {"split": {"guard": {"terms": [[0, 1.0]], "threshold": 1.0}, "then": 3, "otherwise": 4}},
        {"leaf": {"action": 1}},
        {"leaf": {"action": 0}},
    ]}
    policy = tmp_path / "tree.json"
    doc = {"env": "CartPole-v1", "kind": "viper", "action_space": {"type": "discrete", "n": 2}, "net": {"tree": tree}}
    policy.write_text(json.dumps(doc))
    files = magnets.export(policy, [], tmp_path / "out")
    suffixes = sorted(Path(f).suffix for f in files)
    assert {".py", ".c", ".h", ".rs"} <= set(suffixes) and not {".onnx", ".nnet", ".vnnlib"} & set(suffixes), suffixes
    spec = importlib.util.spec_from_file_location("exported_tree", tmp_path / "out" / "policy.py")
    program = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(program)
    rng = np.random.default_rng(2)
    for x in rng.uniform(-2, 2, size=(60, 4)):
        want = 1 if x[2] > 0 and x[0] <= 1 else 0
        assert program.get_action(list(x)) == want

"""Check one VNN-COMP counterexample in onnxruntime with the independent VNN-LIB reader of
benches/vnncomp/compare.py. argv: model.onnx vnnlib result.txt; exit 0 when it checks out
(inputs float32 and inside the box, onnxruntime's outputs satisfy the property), 1 when not
(the reason on stderr), 3 when onnxruntime is missing."""
import os
import sys

try:
    import onnxruntime  # noqa: F401
except ImportError as e:
    print(f"missing Python package: {e.name} (pip install onnxruntime)", file=sys.stderr)
    sys.exit(3)
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "benches", "vnncomp"))
from compare import check_counterexample  # noqa: E402

ok, why = check_counterexample("", sys.argv[1], sys.argv[2], sys.argv[3], True)
if not ok:
    print(why, file=sys.stderr)
sys.exit(0 if ok else 1)

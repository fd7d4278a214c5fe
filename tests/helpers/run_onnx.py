"""Check an exported policy.onnx with the onnx checker and run it in onnxruntime on states.

argv: model.onnx states.json; prints one line of outputs per state (repr of float32 values).
Needs `pip install onnx onnxruntime` (CI's .ci/run installs them); exits 3 when missing."""
import json
import sys

try:
    import numpy as np
    import onnx
    import onnxruntime as ort
except ImportError as e:
    print(f"missing Python package: {e.name} (pip install onnx onnxruntime)", file=sys.stderr)
    sys.exit(3)

model = onnx.load(sys.argv[1])
onnx.checker.check_model(model, full_check=True)
with open(sys.argv[2]) as f:
    states = np.asarray(json.load(f), dtype=np.float32)
sess = ort.InferenceSession(sys.argv[1], providers=["CPUExecutionProvider"])
(y,) = sess.run(["outputs"], {"state": states})
print("\n".join(" ".join(repr(float(v)) for v in row) for row in y))

"""Run any ONNX model (plain or gzipped) in onnxruntime, one sample at a time.

argv: model.onnx[.gz] points.json; points.json is a list of input vectors; prints one line of
float32 outputs (repr) per point. The input is reshaped to the model's declared rank with
batch 1. Exits 3 when onnxruntime is missing."""
import gzip
import json
import sys

try:
    import numpy as np
    import onnxruntime as ort
except ImportError as e:
    print(f"missing Python package: {e.name} (pip install onnxruntime)", file=sys.stderr)
    sys.exit(3)

data = open(sys.argv[1], "rb").read()
if data[:2] == b"\x1f\x8b":
    data = gzip.decompress(data)
sess = ort.InferenceSession(data, providers=["CPUExecutionProvider"])
inp = sess.get_inputs()[0]
shape = [d if isinstance(d, int) and d > 0 else 1 for d in inp.shape]
for x in json.load(open(sys.argv[2])):
    y = sess.run(None, {inp.name: np.asarray(x, dtype=np.float32).reshape(shape)})[0]
    print(" ".join(repr(float(v)) for v in np.asarray(y).reshape(-1)))

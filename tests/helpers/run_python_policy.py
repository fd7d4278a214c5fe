"""Run an exported policy.py on states: reads a JSON list of states from argv[2], prints one
line per state: the outputs (repr, full precision), then the action.

Used by tests/export.rs; the exported module must need nothing beyond the standard library."""
import importlib.util
import json
import sys

spec = importlib.util.spec_from_file_location("policy", sys.argv[1])
policy = importlib.util.module_from_spec(spec)
spec.loader.exec_module(policy)
with open(sys.argv[2]) as f:
    states = json.load(f)
out = []
for s in states:
    o = policy.outputs(s)
    a = policy.get_action(s)
    out.append(" ".join(repr(v) for v in o) + " | " + (" ".join(repr(v) for v in a) if isinstance(a, list) else str(a)))
print("\n".join(out))

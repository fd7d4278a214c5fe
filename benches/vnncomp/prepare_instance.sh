#!/usr/bin/env bash
# VNN-COMP tool script: prepare_instance.sh v1 BENCHMARK ONNX VNNLIB
# Nothing to prepare between instances (no GPU state, no daemon): check that the files read.
set -euo pipefail
if [ "$#" -ne 4 ] || [ "$1" != "v1" ]; then
  echo "usage: prepare_instance.sh v1 BENCHMARK ONNX VNNLIB" >&2
  exit 1
fi
for f in "$3" "$4"; do
  [ -r "$f" ] || { echo "prepare_instance.sh: cannot read $f" >&2; exit 1; }
done
exit 0

#!/usr/bin/env bash
# VNN-COMP tool script: run_instance.sh v1 BENCHMARK ONNX VNNLIB RESULTS_FILE TIMEOUT
# Writes sat (with the counterexample), unsat, timeout or unknown to RESULTS_FILE. The binary is
# $MAGNETS_BIN, else target/release/magnets of this repository (cargo build --release first).
set -euo pipefail
if [ "$#" -ne 6 ] || [ "$1" != "v1" ]; then
  echo "usage: run_instance.sh v1 BENCHMARK ONNX VNNLIB RESULTS_FILE TIMEOUT" >&2
  exit 1
fi
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
bin="${MAGNETS_BIN:-$here/../../target/release/magnets}"
exec "$bin" verify --net "$3" --vnnlib "$4" --timeout "$6" --out "$5"

#!/usr/bin/env bash
# The benchmarks (bench/), on one core; results also in out/bench.json.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/build.sh"
mkdir -p "$root/out"
taskset -c 0 "$root/build/bench/bench_virtual_gyro" --benchmark_out="$root/out/bench.json" \
  --benchmark_out_format=json "$@"

#!/usr/bin/env bash
# The main job: set up, build, and run a simulated bench session on the virtual gyro
# (28 cm triangle, the paper's Fig. 9 case, 100 MHz card), printing its summary.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/build.sh"
mkdir -p "$root/out"
summary="$root/out/bench-summary.json"
"$root/build/cli/rlgc" simulate --length 0.28 --lockin 0.05 --clock 100e6 --duration 20 --seed 1 \
  --json "$summary"
echo "summary written to $summary"

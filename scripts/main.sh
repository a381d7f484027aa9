#!/usr/bin/env bash
# The main job: set up, build, and run a simulated bench session on the virtual gyro
# (28 cm triangle, the paper's Fig. 9 case, 100 MHz card) through the live compensator,
# recording it, then print its summary and where the recording and the summary are.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/build.sh"
mkdir -p "$root/out"
recording="$root/out/bench-session.rlg"
summary="$root/out/bench-summary.json"
"$root/build/cli/rlgc" record --source sim --length 0.28 --lockin 0.05 --clock 100e6 --duration 20 \
  --seed 1 --estimator model --output "$recording" --json "$summary"
echo "recording written to $recording (inspect: build/cli/rlgc info $recording)"
echo "summary written to $summary"

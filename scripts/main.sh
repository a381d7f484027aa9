#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The main job: set up, build, and run a bounded live bench session (rlgc bench) on the
# virtual gyro -- a 28 cm triangle, the paper's Fig. 9 case, on a 100 MHz card, paced to
# the wall clock -- compensating and recording it, draw its plots (rlgc-gui render, no
# display needed), then print where the recording, the summary and the plots are. MAIN_SECONDS (default 20) sets its length.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/build.sh" main
mkdir -p "$root/out"
recording="$root/out/bench-session.rlg"
summary="$root/out/bench-summary.json"
"$root/build/cli/rlgc" bench --source sim --duration "${MAIN_SECONDS:-20}" --length 0.28 --lockin 0.05 \
  --clock 100e6 --seed 1 --estimator model --output "$recording" --json "$summary"
echo "recording written to $recording (inspect: build/cli/rlgc info $recording)"
echo "summary written to $summary"
"$root/build/gui/rlgc-gui" render "$summary" --plots "$root/out/plots" >/dev/null
echo "plots written to $root/out/plots: $(cd "$root/out/plots" && ls *.png | tr '\n' ' ')(draw a session live: build/gui/rlgc-gui)"

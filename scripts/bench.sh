#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The benchmarks (bench/), on one core; results also in out/bench.json.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/build.sh" all -DRLGC_LTO=ON  # the compensator's per-edge path crosses files
mkdir -p "$root/out"
for b in bench_virtual_gyro bench_compensator bench_recording bench_usb_decode bench_sigrok; do
  taskset -c 0 "$root/build/bench/$b" --benchmark_out="$root/out/$b.json" \
    --benchmark_out_format=json "$@"
done
# Calibration is measured with one and two jobs: on both cores.
"$root/build/bench/bench_calibration" --benchmark_out="$root/out/bench_calibration.json" --benchmark_out_format=json "$@"
# The GUI frame time: offscreen, the Allan worker beside it.
"$root/build/bench/bench_gui" --benchmark_out="$root/out/bench_gui.json" --benchmark_out_format=json "$@"
# The Allan family on 1e8 samples against a plain numpy implementation, same run (Debian's
# python3, not one a user's PATH may put first: python3-numpy is installed for it).
/usr/bin/python3 "$root/bench/allan_vs_numpy.py" --bench "$root/build/bench/bench_allan" > "$root/out/allan_vs_numpy.json"
cat "$root/out/allan_vs_numpy.json"
# rlgc from outside the process, as a user runs it: simulate (one core) and replay.
/usr/bin/python3 "$root/bench/end_to_end.py" --rlgc "$root/build/cli/rlgc" > "$root/out/end_to_end.json"
cat "$root/out/end_to_end.json"

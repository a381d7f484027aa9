#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Builds the libFuzzer targets with clang (ASan + UBSan) in build-fuzz/ and runs each for a
# bounded time over its committed corpus. Any crash fails the script. FUZZ_SECONDS (default
# 20) bounds each run; new corpus entries go to a scratch directory, not the repository.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/setup-deps.sh"
seconds=${FUZZ_SECONDS:-20}
cmake -S "$root" -B "$root/build-fuzz" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DRLGC_FUZZ=ON -DRLGC_BUILD_TESTS=OFF -DRLGC_BUILD_BENCH=OFF -DRLGC_WERROR=OFF >/dev/null
cmake --build "$root/build-fuzz" -j"$(nproc)" --target fuzz_recording_reader fuzz_ptu fuzz_packet_decoder fuzz_sr_metadata fuzz_edge_fit_file >/dev/null
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
status=0
for t in recording_reader:recording ptu:ptu packet_decoder:packets sr_metadata:sr_metadata edge_fit_file:edge_fits; do
  target=${t%%:*}
  corpus=${t##*:}
  mkdir -p "$scratch/$corpus" "$scratch/artifacts"
  echo "fuzz_$target: ${seconds} s over tests/fuzz/corpus/$corpus"
  if ! ASAN_OPTIONS=detect_leaks=1 "$root/build-fuzz/tests/fuzz/fuzz_$target" -max_total_time="$seconds" \
      -rss_limit_mb=2048 -max_len=262144 -print_final_stats=1 -artifact_prefix="$scratch/artifacts/" \
      "$scratch/$corpus" "$root/tests/fuzz/corpus/$corpus" > "$scratch/$target.log" 2>&1; then
    status=1
    grep -E "ERROR|SUMMARY|artifact" "$scratch/$target.log" | head -20 >&2
    echo "fuzz_$target found a problem (log above); the input is in $scratch/artifacts (kept)" >&2
    trap - EXIT
  fi
  grep -E "^stat::(number_of_executed_units|peak_rss_mb)" "$scratch/$target.log" || true
done
[ "$status" = 0 ] && echo "fuzzing: no crash"
exit "$status"

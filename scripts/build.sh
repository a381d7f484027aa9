#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Configures and builds rlgc (Release) in build/.
#   build.sh main [cmake args]   what the main job runs: rlgc and rlgc-gui (no test packages needed)
#   build.sh all  [cmake args]   everything: libraries, rlgc, tests, benchmarks (the default)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
what=all
case "${1:-}" in main|all) what=$1; shift ;; esac
bash "$root/scripts/setup-deps.sh" "$what"
if [ "$what" = main ]; then
  cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release -DRLGC_BUILD_TESTS=OFF -DRLGC_BUILD_BENCH=OFF "$@" >/dev/null
  cmake --build "$root/build" -j"$(nproc)" --target rlgc rlgc-gui
else
  cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release -DRLGC_BUILD_TESTS=ON -DRLGC_BUILD_BENCH=ON "$@" >/dev/null
  cmake --build "$root/build" -j"$(nproc)"
fi

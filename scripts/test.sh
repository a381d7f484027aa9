#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The tests: set up, build, run every test with ctest.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
# Without link-time optimisation: it roughly doubles the link of each of the ~40 test and
# benchmark programs and changes no result (scripts/bench.sh builds with it).
bash "$root/scripts/build.sh" all -DRLGC_LTO=OFF
# A bounded fuzzing run of each fuzz target over its corpus.
FUZZ_SECONDS=${FUZZ_SECONDS:-10} bash "$root/scripts/fuzz.sh"
cd "$root/build"
ctest --output-on-failure -j"$(nproc)"

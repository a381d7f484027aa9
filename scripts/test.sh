#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The tests: set up, build, run every test with ctest.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
# Without link-time optimisation: it roughly doubles the link of each of the ~40 test and
# benchmark programs and changes no result (scripts/bench.sh builds with it).
started=$SECONDS
bash "$root/scripts/build.sh" all -DRLGC_LTO=OFF
built=$SECONDS
# A bounded fuzzing run of each fuzz target over its corpus: a smoke run that keeps the
# targets building and their corpora crash-free within the 15-minute test budget (the full
# set-up, build and tests took 829-862 s on 2 cores with 10 s per target); longer runs:
# FUZZ_SECONDS=600 bash scripts/fuzz.sh.
FUZZ_SECONDS=${FUZZ_SECONDS:-5} bash "$root/scripts/fuzz.sh"
fuzzed=$SECONDS
cd "$root/build"
status=0
ctest --output-on-failure -j"$(nproc)" || status=$?
# Where the 15-minute budget goes (the set-up includes the apt packages on a fresh machine).
echo "rlgc test: set-up and build $((built - started)) s, fuzz build and runs $((fuzzed - built)) s, ctest $((SECONDS - fuzzed)) s"
exit "$status"

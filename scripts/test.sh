#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The tests: set up, build, run every test with ctest.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/build.sh" all
# A bounded fuzzing run of the recording reader and the PTU parser over their corpora.
FUZZ_SECONDS=${FUZZ_SECONDS:-15} bash "$root/scripts/fuzz.sh"
cd "$root/build"
ctest --output-on-failure -j"$(nproc)"

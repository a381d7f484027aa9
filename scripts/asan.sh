#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The test suite built with AddressSanitizer and UBSan, in build-asan/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/setup-deps.sh"
# Libraries' own leaks (Qt's offscreen plugin, libsigrok) are suppressed, ours never:
# tests/lsan.supp. The full unwinder finds the library frames under glib's g_malloc.
export LSAN_OPTIONS="suppressions=$root/tests/lsan.supp:fast_unwind_on_malloc=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
cmake -S "$root" -B "$root/build-asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRLGC_SANITIZE=ON \
  -DRLGC_BUILD_BENCH=OFF >/dev/null
cmake --build "$root/build-asan" -j"$(nproc)"
cd "$root/build-asan"
ctest --output-on-failure -j"$(nproc)"

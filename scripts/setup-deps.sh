#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Installs the Debian packages rlgc needs, only those missing (idempotent, non-interactive).
#   setup-deps.sh [main|all]         install what the main job needs, or everything (default)
#   setup-deps.sh --list [main|all]  print the package names, one per line
# tests/setup/check_deps.sh holds the build to this list: every file the build uses must come
# from one of these packages or what they depend on.
set -euo pipefail

# The main job: build rlgc and run it.
main_packages=(g++ cmake make pkg-config
               libeigen3-dev libfmt-dev libcli11-dev nlohmann-json3-dev libtomlplusplus-dev
               libzstd-dev libxxhash-dev
               libgsl-dev                                         # the virtual detector's inverse normal CDF
               libusb-1.0-0-dev libreaderwriterqueue-dev
               qtbase5-dev libqcustomplot-dev fonts-dejavu-core   # rlgc-gui and its plots (the main job's too)
               libsigrokcxx-dev libglibmm-2.4-dev libzip-dev      # sigrok sources (its .pc needs glibmm, not pulled in)
               sigrok-cli sigrok-firmware-fx2lafw)                # for users: PulseView's cli, the fx2lafw firmware
# The tests, benchmarks and fuzzers on top.
test_packages=(libgtest-dev libgmock-dev libbenchmark-dev
               libumockdev-dev umockdev   # umockdev ships libumockdev-preload.so, which test_usb links
               clang libclang-rt-14-dev   # clang + its runtime: the libFuzzer targets
               python3-numpy)             # bench/allan_vs_numpy.py, the reference `rlgc allan` is timed against

list=0
if [ "${1:-}" = "--list" ]; then list=1; shift; fi
case "${1:-all}" in
  main) packages=("${main_packages[@]}") ;;
  all) packages=("${main_packages[@]}" "${test_packages[@]}") ;;
  *) echo "setup-deps: usage: setup-deps.sh [--list] [main|all]" >&2; exit 2 ;;
esac
if [ "$list" = 1 ]; then printf '%s\n' "${packages[@]}"; exit 0; fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
echo "setup-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"

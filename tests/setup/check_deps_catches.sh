#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The dependency check can fail: with umockdev (the package test_usb's preload library comes
# from) taken out of a copy of setup-deps, it must fail and name the package.
#   check_deps_catches.sh BUILD_DIR SETUP_DEPS_SCRIPT
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
copy=$(mktemp)
trap 'rm -f "$copy"' EXIT
sed 's/ umockdev\b\([^-]\)/ \1/' "$2" > "$copy"
if bash "$copy" --list all | grep -qx umockdev; then echo "could not take umockdev out of $2"; exit 1; fi
out=$(bash "$here/check_deps.sh" "$1" "$copy")
rc=$?
echo "$out"
[ "$rc" -ne 0 ] && grep -q "add umockdev to it" <<<"$out"

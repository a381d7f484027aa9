#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The layers of docs/architecture.md, checked on every #include "rlgc/…" of every folder:
#   core     nothing of ours
#   calib    core
#   daq      core              replay   core          (never each other)
#   session  core calib daq replay
#   frontend session, core, calib, and the virtual gyro's parameters (the shared flags)
#   cli, gui frontend and the same (never each other)
#   validation  nothing of ours at all: the independent simulator
#   bench, tests may use any module; only the libraries and front ends are checked.
#   check_layers.sh SOURCE_DIR
set -uo pipefail
root=${1:?source dir}
sim_config='rlgc/daq/virtual/(gyro_params|virtual_card_config)\.hpp'
declare -A allowed=(
  [core]='rlgc/core/'
  [calib]='rlgc/(core|calib)/'
  [daq]='rlgc/(core|daq)/'
  [replay]='rlgc/(core|replay)/'
  [session]='rlgc/(core|calib|daq|replay|session)/'
  [frontend]="rlgc/(core|calib|session|frontend)/|$sim_config"
  [cli]="rlgc/(core|calib|session|frontend)/|$sim_config"
  [gui]="rlgc/(core|calib|session|frontend|gui)/|$sim_config"
  [validation]='(nothing of ours)'
)
status=0
for folder in "${!allowed[@]}"; do
  [ -d "$root/$folder" ] || continue
  while IFS= read -r hit; do
    file=${hit%%:*}
    inc=$(sed -n 's/.*#include "\(rlgc\/[^"]*\)".*/\1/p' <<<"${hit#*:}")
    [ -z "$inc" ] && continue
    if ! grep -qE "^(${allowed[$folder]})" <<<"$inc"; then
      echo "check_layers: ${file#"$root"/} includes $inc, but $folder/ may include only ${allowed[$folder]}"
      status=1
    fi
  done < <(grep -rn --include='*.cpp' --include='*.hpp' --include='*.h' '#include "rlgc/' "$root/$folder")
done
[ "$status" = 0 ] && echo "check_layers: every include of core, calib, daq, replay, session, frontend, cli, gui and validation keeps to its layer"
exit "$status"

#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The calibration study of docs/calibration.md: virtual gyros whose best settings differ
# from the defaults, or whose physics differs from the compensator's assumptions, each
# recorded for STUDY_SECONDS (default 150) and calibrated with the default grid; the chosen
# setting against the current (default) one on the held-out part, by the Allan ARW and by
# the simulator's truth. Writes docs/calibration-study.md. Needs python3 for the table.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/build.sh" main >/dev/null
rlgc="$root/build/cli/rlgc"
seconds=${STUDY_SECONDS:-150}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cases=(
  "paper-28cm-100MHz|--length 0.28 --clock 100e6"
  "15cm-20MHz|--length 0.15 --clock 20e6"
  "34cm-20MHz|--length 0.34 --clock 20e6"
  "noisy-detector|--detector-noise 0.02 --hysteresis 0.005"
  "drifting-lockin|--lockin-drift 0.3 --drift-period 60 --beta-drift 0.05"
  "timing-jitter-20MHz|--clock 20e6 --jitter 5e-9"
)
for c in "${cases[@]}"; do
  name=${c%%|*}
  flags=${c#*|}
  mkdir -p "$work/$name"
  echo "study: $name ($flags), $seconds s" >&2
  # shellcheck disable=SC2086
  "$rlgc" record --duration "$seconds" --seed 7 $flags --output "$work/$name/rec.rlg" >/dev/null
  SOURCE_DATE_EPOCH=0 "$rlgc" calibrate "$work/$name/rec.rlg" --output "$work/$name" --jobs "$(nproc)" >/dev/null
  echo "$flags" > "$work/$name/flags"
done
# The study's history (its "Rerun …" paragraphs, written by hand after each run: why it was
# rerun and what moved) is carried over from the page being replaced.
doc="$root/docs/calibration-study.md"
python3 - "$work" "$seconds" "$doc" > "$doc.new" <<'PY'
import json, os, sys
work, seconds, old_doc = sys.argv[1], sys.argv[2], sys.argv[3]
history = []
if os.path.exists(old_doc):
    history = [p for p in open(old_doc, encoding="utf-8").read().split("\n\n") if p.startswith("Rerun ")]
print("# Calibration study\n")
print(f"Written by `scripts/calibration-study.sh` ({seconds} s per case, seed 7, the default grid). Each virtual gyro "
      "is recorded, calibrated on its first 60 %, and the chosen setting is scored with the current (default) one on the "
      "held-out rest, after a gap of the model's longest memory. ARW: Allan, τ^-½ over 0.1–10 s (deg/√h); "
      "true RW: from the simulator's truth on the same held-out part.\n")
for p in history:
    print(p.strip() + "\n")
print("| case | flags | chosen | test ARW chosen | test ARW default | true RW chosen | true RW default | true RW uncomp. | chosen/default (truth) | Ω_L found (deg/s) |")
print("|---|---|---|---|---|---|---|---|---|---|")
for name in sorted(os.listdir(work)):
    d = os.path.join(work, name)
    if not os.path.isdir(d): continue
    j = json.load(open(os.path.join(d, "calib-report.json")))["gyros"][0]
    flags = open(os.path.join(d, "flags")).read().strip()
    ch, base = j["chosen"], j["baseline"]
    f = lambda x: "n/a" if x is None else f"{x:.3g}"
    tc = ch["test"].get("rw_true_compensated_deg_rth"); tb = base["test"].get("rw_true_compensated_deg_rth")
    lock = j["lockin"]
    lk = f"{lock['lockin_dps']:.5f} ± {lock['lockin_sigma_dps']:.5f}" if "lockin_dps" in lock else "n/a"
    print(f"| {name} | `{flags}` | {ch['label']} | {f(ch['test']['arw_deg_rth'])} | {f(base['test']['arw_deg_rth'])} | "
          f"{f(tc)} | {f(tb)} | {f(ch['test'].get('rw_true_uncompensated_deg_rth'))} | "
          f"{f(tc / tb if tc and tb else None)} | {lk} |")
PY
mv "$doc.new" "$doc"
echo "docs/calibration-study.md written (its Rerun paragraphs kept: add one saying why this run was made)" >&2

#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Writes the golden session figures that tests/cli/test_golden_figures.cpp holds rlgc to.
# First captured with the rlgc binary of commit 6ad2c30, before the session engine replaced
# the per-command loops (issue 9), so the test showed the refactor changed no figure;
# recaptured when the model estimator changed by design (issue 12: harmonics, a bank of
# memories, the consistency check, the measured dither frequency in every fit), and when the
# joint fit gained a free s⁴ term (the dither's non-sinusoidal shape) and the comparators'
# offset pattern, and when those offsets got their prior (figures moved by ≈ 4e-5 relative),
# and when the small Cholesky solves became L·D·Lᵀ written out (FixedCholesky: rounding
# alone, figures moved by 1.3e-8 relative at most, the bias instability; rw_ratio 6e-9), and
# when the joint fit's second pass summed its normal equations as column dot products
# (rounding alone: 2.1e-8 relative at most, the compensated Allan deviation at the longest τ),
# and when the noise-term fit took its weights from its own model and left out odd averaging
# factors (by design: the ARW of these 4-s sessions moved by up to 36 %, towards the truth,
# e.g. the 20 MHz joint session's uncompensated ARW 0.73 → 0.99 of the truth's, alignment 130 → 241 s),
# and when the pick-off angle's crossing times were fitted over ±8 dither periods (by design:
# the tick's rounding averaged out; the Allan curves and what rests on them moved, e.g. the
# model session's compensated ADEV at 2τ0 by −12 %; the turnarounds and truth figures did not),
# and when the comparators' level pattern was learned at the pick-offs and taken out of the
# angle samples, its quadrature part out of the joint fits, and each sample became ψ from a
# cubic through its 16 crossings (by design; on these ideal detectors the pattern is the
# tick's noise, ≈ 1e-5 rad: the model session's rw_ratio moved 16.12 → 16.26, its compensated
# Allan ARW −0.6 %, the uncompensated −0.05 %), and when the model's consistency check began
# its statistics halfway through the warm-up instead of at its first turnaround (by design:
# it no longer falls back to the fits just as the model takes over; the model session's
# rw_ratio 16.38 → 22.12, the recorded one's 15.27 → 22.16, their compensated Allan ARW
# −21 % and −32 %; the joint and paper sessions did not move), and when the pick-off's times
# were fitted only where their rounding walks from period to period (by design: on these
# whole-tick periods the residuals are white and the stamps are kept; the Allan figures moved,
# the model session's compensated ARW −0.6 %, the recorded one's −7.6 %, truth figures not),
# and when `--angle-from auto` took the edges on cards coarser than 10 ns (by design: the
# 20 MHz joint session's Allan figures moved, its compensated ARW +1.1 %; its turnarounds
# and truth figures did not, the pick-offs still teaching the level pattern), and when `auto`
# took the edges on every card and the edge angle's first half cycles waited for the measured
# dither frequency instead of being lost (by design, docs/angle-source-study.md: the Allan
# figures moved, the compensated ARW over the truth 0.996 → 0.973 for the model session,
# 0.895 → 0.964 for the recorded one, 1.026 → 1.000 for its joint replay; the 20 MHz joint
# session 63 angle samples more; turnarounds and truth figures did not move), and when the
# edge fit stopped re-centring once a pass moved the centre less than 1e-4 of a half period
# (by design, ≈ 12 % of the edge fit's time: the Allan figures moved, the compensated ADEV at
# the shortest τ by up to +0.1 %, the Allan ARW by at most 1.7e-4 relative; turnarounds and
# truth figures did not), and when the lock-in model's young filters re-solved after 1/32 of
# the turnarounds they had learned instead of 1/32 of their memory (by design: the bank's
# longest memory no longer predicted stale steps for its first hundreds of turnarounds; the
# model session's rw_ratio 22.12 → 24.01, the recorded one's 22.16 → 22.54, their
# compensated Allan ARW −6.0 % and −2.0 %; the joint and paper sessions within 1e-10), and
# when the joint fit's lock-in ripple terms became the exact first-order response near the
# vertex, a Fresnel integral, instead of its two asymptotic terms alone (by design: the fitted
# steps no longer fall short by the tail inside the window; the model session's rw_ratio
# 24.01 → 206.9, the recorded one's 22.54 → 119.6, their compensated Allan ARW 0.000127 →
# 0.0000172 and 0.000133 → 0.0000244 deg/√h; the 20 MHz joint session's rw_ratio 1.130 →
# 1.158; the paper session's figures did not move), and when the default window became skip
# 0, fit 12 (by design, docs/compensator.md "The fit window": the model session's rw_ratio
# 206.9 → 311.6, the recorded one's 119.6 → 210.4, their compensated Allan ARW 0.0000172 →
# 0.0000090 and 0.0000244 → 0.0000140 deg/√h; the 20 MHz joint session's rw_ratio 1.158 →
# 2.749; the paper session and the joint replay at skip 2, fit 8 did not move), and when the
# simulator's truth left out the lock-in ripple at its peak-rate samples (by design,
# core/include/rlgc/core/truth.hpp: a bounded term that read as walk once an input rate, here
# the earth's, turned it from sample to sample; truth figures only: the model session's
# rw_ratio 311.6 -> 334.2, the recorded one's 210.4 -> 217.2, fresnel_rms_rel 0.042 ->
# 0.00035, step_corr 0.99913 -> 0.999997; the joint and paper sessions' ratios within 5e-5
# relative; no Allan, angle or turnaround figure moved), and when the joint fit's odd motion
# term became 2·s·D(s), the exact shape of a dither amplitude that changes across the
# turnaround, instead of s³ (by design, tests/core/test_estimators.cpp
# JointFit.FollowsADitherWhoseAmplitudeChanges: the model session's rw_ratio 334.2 -> 363.2,
# the recorded one's 217.2 -> 206.0, their compensated Allan ARW -9.9 % and +4.5 %; the joint
# sessions' rw_ratio -0.3 % and -0.5 %; the paper session did not move), when the edge
# angle's first pass started half a period after the last window's zero (by design,
# DitherStripperCentre: Allan figures only, up to 0.5 %), and when the summary gained each
# Allan ARW's 95 % interval (`arw_allan_*_lo/hi_deg_rth`: keys added, nothing moved), and when
# the ARW fit left out a flicker term it does not resolve (by design, tests/core/test_allan.cpp
# TheArwAndItsIntervalHoldTheTrueArwWhereverTheWalkShows: the joint replay's uncompensated
# ARW +3.6 %, 0.965 -> 0.999 of its truth; the two-gyro simulate's compensated +1.3 % and
# +1.1 %; every other figure as it was), and when the edge fit, started from the last
# window's zero where the last window's prediction had held, took its one fit's sample at the
# zero that fit found instead of fitting again there (by design, DitherStripperCentre
# TheSampleIsTheDitherFreePhaseAtItsTime: Allan figures only, the compensated ADEV by up to
# 9e-4 relative, the Allan ARW by up to 6e-4, the alignment time from it 1.2e-3; turnarounds
# and truth figures did not move), and when a window's prediction took the zeros' own spacing
# instead of the measured half period (by design, DitherStripperCentre
# APredictionTakesTheZerosSpacingNotTheToldPeriod: these 4-s sessions' first seconds, where
# the measured frequency settles, now fit once a window too; Allan figures only, the
# compensated ADEV by up to -3.6e-3 relative, the Allan ARW by up to 1.2e-3), and when the
# edge fit's carrier took the zeros' own spacing instead of the measured frequency, a mean
# since the start (by design, DitherStripperCentre TheCarrierIsTheZerosOwnFrequencyNotTheToldOne
# and EdgeAngle FollowsADitherWhoseResonanceMovesAsItWarms: Allan figures only, the
# compensated ADEV by up to -3.1 % at the shortest τ of these start-up-heavy sessions, the
# compensated Allan ARW by up to +0.5 %; turnarounds and truth figures did not move).
# Usage: bash tests/data/golden/capture.sh BUILD/cli/rlgc   (writes next to this script)
set -euo pipefail
rlgc=${1:?path to the rlgc binary}
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$rlgc" simulate --duration 4 --seed 11 --json "$here/simulate_model.json" >/dev/null
"$rlgc" simulate --duration 4 --seed 11 --gyros 2 --estimator joint --clock 20e6 --json "$here/simulate_joint_2gyros_20MHz.json" >/dev/null
"$rlgc" simulate --duration 4 --seed 11 --estimator paper --length 0.15 --json "$here/simulate_paper_15cm.json" >/dev/null
"$rlgc" bench --source sim --pace max --duration 4 --seed 11 --no-record --quiet --json "$here/bench_sim.json" >/dev/null
"$rlgc" record --source sim --duration 4 --seed 12 --output "$tmp/r.rlg" --json "$here/record.json" >/dev/null
"$rlgc" replay "$tmp/r.rlg" --json "$here/replay_model.json" >/dev/null
"$rlgc" replay "$tmp/r.rlg" --estimator joint --skip 2 --fit 8 --json "$here/replay_joint_2_8.json" >/dev/null
# Only the figures are golden: the angle series (thousands of points) stays out of the files.
python3 - "$here" <<'PY'
import json, pathlib, sys
def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k != "angle_series"}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v
for f in pathlib.Path(sys.argv[1]).glob("*.json"):
    f.write_text(json.dumps(strip(json.loads(f.read_text())), indent=2, sort_keys=True) + "\n")
PY
echo "golden figures written to $here"

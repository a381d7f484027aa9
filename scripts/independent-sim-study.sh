#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The independent-simulator study (docs/independent-simulator-study.md, read in docs/independent-simulator.md): gyros written by
# validation/independent_gyro_sim.cpp (a simulator that shares nothing with rlgc's virtual
# gyro: a resonator dither with drive noise and, where asked, a white force, or a prescribed
# dither whose amplitude is drawn once a cycle; a second lock-in harmonic; comparator offsets
# and a quadrature error; a time tagger's PTU file), imported and
# replayed through rlgc as a bench would: told only the cavity, the nominal dither frequency
# and the latitude. Every estimator with the pick-off's angle, the model with the edges' angle;
# against the simulator's own truth (the lock-in error's per-cycle walk).
#   STUDY_SECONDS (default 30): each gyro's length. STUDY_OUT (default
#   docs/independent-simulator-study.md): the report. STUDY_RLGC, STUDY_SIM: the binaries (default
#   this tree's, built first). STUDY_RLGC_BEFORE: another rlgc whose model (pick-off angle) is
#   shown beside this one's. Needs python3.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
if [ -z "${STUDY_RLGC:-}" ] || [ -z "${STUDY_SIM:-}" ]; then
  bash "$root/scripts/build.sh" main >/dev/null
  cmake --build "$root/build" -j"$(nproc)" --target rlgc-independent-sim >/dev/null
fi
python3 - "${STUDY_RLGC:-$root/build/cli/rlgc}" "${STUDY_SIM:-$root/build/validation/rlgc-independent-sim}" \
  "${STUDY_SECONDS:-30}" "$(nproc)" "${STUDY_RLGC_BEFORE:-}" > "${STUDY_OUT:-$root/docs/independent-simulator-study.md}" <<'PY'
import json, math, os, shutil, subprocess, sys, tempfile, time
from concurrent.futures import ThreadPoolExecutor

rlgc, sim, seconds, jobs, before = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), sys.argv[5]
MAP = "1:A+,2:A-,3:B+,4:B-,5:P+"

# Each case: what the simulator is given (its defaults otherwise: 22 cm square, 512.3 Hz
# resonator of Q 800, 120 deg/s, amplitude loop 5 ms, drive noise 2 % at 100 Hz, white force
# 0.1 %, Ω_L 0.08 deg/s, β 1.1, h₂ 0.15 at 0.4 rad, offsets +2 %/−1.5 %, quadrature error
# 0.03 rad, 12.5 ns tagger) and what the bench tells rlgc.
BENCH = {"length": 0.22, "shape": "square", "dither": 512, "latitude": 48.1}
CASES = [
    ("smooth: drive noise only", {"force_wander": 0}, BENCH),
    ("drive noise at 20 Hz (smoother)", {"force_wander": 0, "drive_bw": 20}, BENCH),
    ("drive noise at 500 Hz (rougher)", {"force_wander": 0, "drive_bw": 500}, BENCH),
    ("white force 0.1 % (the default)", {}, BENCH),
    ("white force 0.3 %", {"force_wander": 0.003}, BENCH),
    ("white force 1.5 %", {"force_wander": 0.015}, BENCH),
    ("34 cm triangle, 400 Hz, 50 ns, Ω_L 0.03", {"length": 0.34, "shape": "triangle", "dither": 401.7, "dither_rate": 95,
      "lockin": 0.03, "beta": -2.0, "h2": 0.05, "resolution": 50e-9, "offset_a": -0.01, "offset_b": 0.005,
      "quad_error": 0.01, "force_wander": 0.0005, "seed": 11},
     {"length": 0.34, "shape": "triangle", "dither": 400, "latitude": 48.1}),
    ("15 cm triangle, 630 Hz, 5 ns, Ω_L 0.2, rate noise", {"length": 0.15, "shape": "triangle", "dither": 633.2,
      "dither_rate": 150, "lockin": 0.2, "beta": 2.5, "h2": 0.25, "beta2": -1.0, "resolution": 5e-9,
      "offset_a": 0.03, "offset_b": 0.025, "quad_error": 0.06, "rate_noise": 2e-4, "force_wander": 0.0005,
      "seed": 23}, {"length": 0.15, "shape": "triangle", "dither": 630, "latitude": 48.1}),
    # methods.md's dither taken at its word, not a resonator: a rate A·sin ωt whose amplitude
    # is drawn once a cycle (5 % RMS).
    ("per cycle: amplitude linear between cycles", {"dither_model": "linear", "cycle_phase": 0}, BENCH),
    ("per cycle: amplitude held, stepping at the peak rate", {"dither_model": "hold", "cycle_phase": 90}, BENCH),
]
ESTIMATORS = ("none", "paper", "joint", "model")

def run(cmd):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

def case(i):
    name, given, bench = CASES[i]
    d = tempfile.mkdtemp(prefix=f"rlgc-indep-{i}-")
    ptu, truth = os.path.join(d, "g.ptu"), os.path.join(d, "truth.json")
    args = [sim, f"duration={seconds}", f"out={ptu}", f"truth={truth}"] + [f"{k}={v}" for k, v in given.items()]
    started = time.time()
    run(args)
    rec = os.path.join(d, "g.rlg")
    told = ["--length", str(bench["length"]), "--shape", bench["shape"], "--dither-freq", str(bench["dither"]),
            "--latitude", str(bench["latitude"])]
    run([rlgc, "import", ptu, "--map", MAP, "--output", rec] + told)
    out = {"truth": json.load(open(truth)), "given": given, "name": name}
    def replay(binary, key, opts):
        j = os.path.join(d, key + ".json")
        run([binary, "replay", rec, "--json", j, "--no-edge-fit-cache"] + opts)
        out[key] = json.load(open(j))
    for e in ESTIMATORS:
        replay(rlgc, "pickoff-" + e, ["--angle-from", "pickoff", "--estimator", e])
    replay(rlgc, "pickoff-model-nocheck", ["--angle-from", "pickoff", "--no-consistency-check"])
    replay(rlgc, "edges-model", ["--angle-from", "edges"])
    if before:
        replay(before, "before-model", ["--angle-from", "pickoff"])
    out["seconds"] = time.time() - started
    shutil.rmtree(d)
    return out

started = time.time()
with ThreadPoolExecutor(max_workers=jobs) as pool:
    results = list(pool.map(case, range(len(CASES))))

def f(x, digits=3):
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{digits}g}"

def arw(s, which):
    return s.get(f"arw_allan_{which}_deg_rth")

def ci(s, which):
    lo, hi = s.get(f"arw_allan_{which}_lo_deg_rth"), s.get(f"arw_allan_{which}_hi_deg_rth")
    return f"{f(lo, 2)}–{f(hi, 2)}"

print("# rlgc against an independent simulator")
print()
print("Generated by `scripts/independent-sim-study.sh` "
      f"({len(CASES)} gyros × {seconds} s, {time.time() - started:.0f} s on {jobs} cores). The simulator, "
      "`validation/independent_gyro_sim.cpp`, shares no code and no modelling choice with rlgc's virtual gyro "
      "(docs/independent-simulator.md says what it models, why, and what this study found); rlgc reads its PTU files as a time "
      "tagger's, told only the cavity, the *nominal* dither frequency and the latitude. The truth is the "
      "simulator's own: the lock-in error e = ψ − ψ₀ against its lock-in-free twin, sampled once a dither cycle "
      "at the peak rate, its per-cycle walk (methods.md §5).")
print()
print("## The walk: Allan ARW (deg/√h), the pick-off's angle")
print()
head = "| gyro | truth (lock-in) | eq. 6 | none | paper | joint | model | model, no check |"
if before:
    head += " model, before |"
print(head)
print("|" + "---|" * (head.count("|") - 1))
for r in results:
    t = r["truth"]
    row = f"| {r['name']} | {f(t['lockin_rw_deg_per_rt_h'])} | {f(t['eq6_first_order_deg_per_rt_h'])} | "
    row += f"{f(arw(r['pickoff-none'], 'uncompensated'))} | "
    row += " | ".join(f(arw(r['pickoff-' + e], 'compensated')) for e in ESTIMATORS[1:])
    row += f" | {f(arw(r['pickoff-model-nocheck'], 'compensated'))} |"
    if before:
        row += f" {f(arw(r['before-model'], 'compensated'))} |"
    print(row)
print()
print("`none` is the uncompensated walk rlgc reads (against the truth's). The rate noise of the 15 cm gyro "
      "(2·10⁻⁴ deg/√h, white) is in every figure rlgc reads and not in the truth's lock-in walk.")
print()
print("## The edges' angle (no pick-off), the model")
print()
print("| gyro | uncompensated (95 %) | compensated (95 %) | the pick-off's compensated | ADEV at τ₀, edges / pick-off (deg/h) |")
print("|---|---|---|---|---|")
for r in results:
    e, p = r["edges-model"], r["pickoff-model"]
    a0e = e["allan_compensated"]["oadev_deg_per_h"][0] if e.get("allan_compensated") else None
    a0p = p["allan_compensated"]["oadev_deg_per_h"][0] if p.get("allan_compensated") else None
    print(f"| {r['name']} | {f(arw(e, 'uncompensated'))} ({ci(e, 'uncompensated')}) | "
          f"{f(arw(e, 'compensated'))} ({ci(e, 'compensated')}) | {f(arw(p, 'compensated'))} | {f(a0e)} / {f(a0p)} |")
print()
print("## What rlgc learned, against what the simulator was given (the model, the pick-off's angle)")
print()
print("| gyro | Ω_L (deg/s) | β (rad) | h₂ | quadrature error (rad) | offsets A, B | dither (Hz), truth |")
print("|---|---|---|---|---|---|---|")
DEFAULTS = {"lockin": 0.08, "beta": 1.1, "h2": 0.15, "quad_error": 0.03, "offset_a": 0.02, "offset_b": -0.015}
for r in results:
    s, g = r["pickoff-model"], dict(DEFAULTS, **r["given"])
    ro = s.get("readout", {})
    harm = s.get("model_health", {}).get("harmonics_relative") or []
    print(f"| {r['name']} | {f(s.get('lockin_estimated_dps'), 4)} ({g['lockin']}) | {f(s.get('beta_estimated_rad'), 3)} ({g['beta']}) | "
          f"{f(harm[0] if harm else None, 2)} ({g['h2']}) | {f(ro.get('quadrature_error_rad'), 3)} ({g['quad_error']}) | "
          f"{f(ro.get('comparator_offset_a'), 3)}, {f(ro.get('comparator_offset_b'), 3)} ({g['offset_a']}, {g['offset_b']}) | "
          f"{s.get('dither_freq_measured_hz', float('nan')):.3f}, {r['truth']['dither_freq_hz']:.3f} |")
PY

#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The angle-source study of docs/angle-source-study.md: virtual gyros drawn at random over the
# ranges a lab meets (perimeter, shape, dither frequency and amplitude, lock-in, detector,
# comparators, timing jitter, card clock), each simulated for STUDY_SECONDS (default 80; it
# was 20, too short once the compensated walk had fallen 20-fold: docs/compensator.md) with
# the dither-free angle from the pick-off and from the edges. The compensated Allan ARW of
# each over the simulator's truth (the compensated random walk of the same session): the one
# figure a real bench has without a truth, and how far each angle source lets it stray.
# STUDY_CASES (default 24) and STUDY_SEED (default 7) choose the draw. STUDY_DITHER_WARMUP
# (default 0: none), a fraction of the dither frequency: each gyro's dither resonance then also
# moves by up to that much as it warms (--dither-warmup, τ 10-60 s), drawn apart so that the
# other parameters stay the same gyros'. STUDY_OUT (default docs/angle-source-study.md): where
# the report goes. STUDY_RLGC: the rlgc binary (default: this tree's, built first). Needs
# python3.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
[ -n "${STUDY_RLGC:-}" ] || bash "$root/scripts/build.sh" main >/dev/null
python3 - "${STUDY_RLGC:-$root/build/cli/rlgc}" "${STUDY_SECONDS:-80}" "${STUDY_CASES:-24}" "${STUDY_SEED:-7}" \
  "$(nproc)" "${STUDY_DITHER_WARMUP:-0}" > "${STUDY_OUT:-$root/docs/angle-source-study.md}" <<'PY'
import json, math, os, random, subprocess, sys, tempfile, time
from concurrent.futures import ThreadPoolExecutor

rlgc, seconds, cases, seed, jobs = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
warmup = float(sys.argv[6])
rng = random.Random(seed)
SOURCES = ("pickoff", "edges")

def draw():
    # The ranges, not the paper's values: what a lab's gyros and cards span.
    return {
        "--length": round(rng.uniform(0.15, 0.45), 3),
        "--shape": rng.choice(["triangle", "square"]),
        "--dither-freq": round(rng.uniform(300, 700), 3),
        "--dither-amp": round(rng.uniform(50, 300), 1),
        "--dither-noise": round(rng.uniform(0, 0.1), 3),
        "--lockin": round(rng.uniform(0.02, 0.2), 3),
        "--beta": round(rng.uniform(-3, 3), 2),
        "--detector-noise": round(rng.choice([0, 0, rng.uniform(0, 0.02)]), 4),
        "--hysteresis": round(rng.choice([0, rng.uniform(0, 0.05)]), 3),
        "--offset-a": round(rng.uniform(-0.03, 0.03), 3),
        "--offset-b": round(rng.uniform(-0.03, 0.03), 3),
        "--quad-error": round(rng.uniform(0, 0.1), 3),
        "--jitter": float(f"{rng.choice([0, 0, rng.uniform(0, 2e-9)]):.3g}"),
        "--clock": rng.choice([100e6, 100e6, 100e6, 50e6, 20e6]),
        "--seed": rng.randint(1, 1000),
    }

configs = [draw() for _ in range(cases)]
if warmup > 0:
    # Its own generator: the gyros are the same as without, each now warming.
    warm_rng = random.Random(seed + 1)
    for c in configs:
        c["--dither-warmup"] = round(warm_rng.uniform(-warmup, warmup) * c["--dither-freq"], 3)
        c["--warmup-time"] = round(warm_rng.uniform(10, 60), 1)
work = tempfile.mkdtemp()

def run(job):
    i, source = job
    out = os.path.join(work, f"{i}-{source}.json")
    args = [x for k, v in configs[i].items() for x in (k, str(v))]
    p = subprocess.run([rlgc, "simulate", "--duration", seconds, "--angle-from", source, "--json", out] + args,
                       capture_output=True, text=True)
    if p.returncode != 0:
        return i, source, None, p.stderr.strip().splitlines()[-1] if p.stderr.strip() else "failed"
    d = json.load(open(out))
    truth, allan = d.get("rw_true_compensated_deg_rth"), d.get("arw_allan_compensated_deg_rth")
    if not truth or not allan:
        return i, source, None, "no Allan ARW or no truth"
    # Whether the ARW's own 95 % interval holds the truth (None: the fit gave none).
    lo, hi = d.get("arw_allan_compensated_lo_deg_rth"), d.get("arw_allan_compensated_hi_deg_rth")
    covered = None if lo is None or hi is None else lo <= truth <= hi
    return i, source, (allan / truth, covered), f"{d.get('realtime_factor', float('nan')):.1f}"

started = time.time()
with ThreadPoolExecutor(jobs) as ex:
    results = list(ex.map(run, [(i, s) for i in range(cases) for s in SOURCES]))
elapsed = time.time() - started
ratio = {(i, s): (r, info) for i, s, r, info in results}

def summary(source, clocks):
    got = [ratio[(i, source)][0] for i in range(cases)
           if configs[i]["--clock"] in clocks and ratio[(i, source)][0] is not None]
    missing = sum(1 for i in range(cases) if configs[i]["--clock"] in clocks and ratio[(i, source)][0] is None)
    if not got:
        return f"| {source} | 0 | {missing} | n/a | n/a | n/a | n/a | n/a |"
    v = [r for r, _ in got]
    rms = math.sqrt(sum(math.log(x) ** 2 for x in v) / len(v))
    within = sum(1 for x in v if abs(x - 1) <= 0.05)
    intervals = [c for _, c in got if c is not None]
    covered = f"{sum(intervals)}/{len(intervals)}" if intervals else "n/a"
    return (f"| {source} | {len(v)} | {missing} | {rms:.3f} | {within}/{len(v)} | {covered} | {min(v):.3f} | "
            f"{max(v):.3f} |")

print("# Angle-source study\n")
print(f"Written by `scripts/angle-source-study.sh`: {cases} virtual gyros drawn at random (seed {seed}), "
      f"each `rlgc simulate --duration {seconds}` with `--angle-from pickoff` and with `--angle-from edges`, "
      f"the model estimator; {elapsed:.0f} s on {jobs} cores. "
      + (f"Each gyro's dither resonance moves by up to ±{100 * warmup:g} % of its frequency as it warms "
         "(`--dither-warmup`, τ 10–60 s), which the compensator is not told. " if warmup > 0 else "")
      + "The figure is the compensated Allan ARW over the "
      "simulator's truth (the compensated random walk of the same session): 1 is right. "
      "\"Truth within its 95 %\" counts the sessions whose ARW interval (the summary's "
      "`arw_allan_compensated_lo/hi_deg_rth`) holds the truth: what the record's length lets the ARW claim. "
      "A missing figure (n/a) says why.\n")
for title, clocks in (("100 MHz cards", (100e6,)), ("50 and 20 MHz cards", (50e6, 20e6)),
                      ("all cards", (100e6, 50e6, 20e6))):
    print(f"**{title}**\n")
    print("| angle from | figures | n/a | RMS of ln(Allan/truth) | within ±5 % | truth within its 95 % | lowest | "
          "highest |")
    print("|---|---|---|---|---|---|---|---|")
    for s in SOURCES:
        print(summary(s, clocks))
    print()
print("| # | clock | pick-off | edges | real time pick-off / edges | gyro |")
print("|---|---|---|---|---|---|")
for i, c in enumerate(configs):
    cells = []
    for s in SOURCES:
        r, info = ratio[(i, s)]
        cells.append(f"{r[0]:.3f}{'' if r[1] is not False else ' (truth outside its 95 %)'}" if r is not None
                     else f"n/a ({info})")
    rt = " / ".join(ratio[(i, s)][1] if ratio[(i, s)][0] is not None else "–" for s in SOURCES)
    gyro = " ".join(f"{k[2:]}={v}" for k, v in c.items() if k != "--clock")
    print(f"| {i} | {c['--clock'] / 1e6:g} MHz | {cells[0]} | {cells[1]} | {rt} | {gyro} |")
PY
echo "${STUDY_OUT:-docs/angle-source-study.md} written" >&2

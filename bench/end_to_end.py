#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""rlgc measured from outside the process, as a user runs it (issue 14):

  python3 bench/end_to_end.py [--rlgc build/cli/rlgc] [--repeat 3]

- `rlgc simulate --duration 60` with the default gyro, pinned to one core (target >= 20x
  real time, wall clock from start to exit: start-up, the compensator, the summary);
- the same with detector noise (2 % at 5 MHz, 1 % hysteresis, 1 ns jitter), 20 s;
- `rlgc replay` of a 60 s three-gyro recording from the page cache, both cores (target
  >= 100 M events/s; the recording is made first, by `rlgc bench --pace max`), its gyros
  on one thread per core (the default) and again on one (`--threads 1`), each fitting
  every window (`--no-edge-fit-cache`); then with the edge fits an earlier replay cached
  beside the file (the default after a first replay: one untimed replay writes it).

Each is run with the default angle (the edges) and again with `--angle-from pickoff`, the
cheaper angle the targets were first set for (docs/angle-source-study.md says what it costs
in accuracy).

Prints JSON: each run's wall seconds, the median, and the median's real-time factor or
events per second. The VM's speed drifts between periods: compare figures of one run."""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time


def wall_s(cmd):
    start = time.monotonic()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.monotonic() - start


def timed(cmd, repeat):
    runs = [wall_s(cmd) for _ in range(repeat)]
    return {"command": " ".join(cmd), "wall_s": runs, "median_wall_s": statistics.median(runs)}


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rlgc", default=os.path.join(here, "..", "build", "cli", "rlgc"))
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    if not os.access(args.rlgc, os.X_OK):
        sys.exit(f"end_to_end: no rlgc at {args.rlgc} (build it, or pass --rlgc)")
    one_core = ["taskset", "-c", "0"]
    out = {}

    for angle, suffix in (([], ""), (["--angle-from", "pickoff"], "_pickoff")):
        simulated_s = 60.0
        r = timed(one_core + [args.rlgc, "simulate", "--duration", str(simulated_s)] + angle, args.repeat)
        r["realtime_factor"] = simulated_s / r["median_wall_s"]
        out["simulate_default_60s" + suffix] = r

        noisy_s = 20.0
        r = timed(one_core + [args.rlgc, "simulate", "--duration", str(noisy_s), "--detector-noise", "0.02",
                              "--hysteresis", "0.01", "--jitter", "1e-9"] + angle, args.repeat)
        r["realtime_factor"] = noisy_s / r["median_wall_s"]
        out["simulate_detector_noise_20s" + suffix] = r

    with tempfile.TemporaryDirectory() as tmp:
        rec = os.path.join(tmp, "three-gyros-60s.rlg")
        subprocess.run([args.rlgc, "bench", "--source", "sim", "--gyros", "3", "--length", "0.34", "--duration", "60",
                        "--pace", "max", "--quiet", "--output", rec], check=True, stdout=subprocess.DEVNULL)
        fitted = ["--no-edge-fit-cache"]
        subprocess.run([args.rlgc, "replay", rec], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for angle, suffix in ((fitted, ""), (fitted + ["--threads", "1"], "_one_thread"), ([], "_edge_fit_cache"),
                              (["--angle-from", "pickoff"], "_pickoff")):
            summary = os.path.join(tmp, "replay.json")
            r = timed([args.rlgc, "replay", rec, "--json", summary] + angle, args.repeat)
            with open(summary) as f:
                events = json.load(f)["events"]
            r["events"] = events
            if suffix == "_edge_fit_cache":
                with open(summary) as f:
                    edge = json.load(f)["edge_angle"]
                # Every window from the cache, or the figure is not the cache's.
                assert edge["windows_from_cache"] == edge["windows_fitted"] + edge["windows_dropped"], edge
            r["events_per_s"] = events / r["median_wall_s"]
            out["replay_three_gyros_60s" + suffix] = r

    json.dump(out, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()

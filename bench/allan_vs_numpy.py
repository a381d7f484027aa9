#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""rlgc's Allan family against a plain numpy implementation of the same estimators (ADEV,
overlapping ADEV, MDEV, HDEV) at the same octave τ, on the same phase series, in one run.

  python3 bench/allan_vs_numpy.py [--samples 1e8] [--repeat 3] [--bench build/bench/bench_allan]

Writes the series (a random walk with white phase noise, seeded) to a temporary float64 file,
runs bench_allan on it, then numpy; prints each side's median seconds, their ratio, and the
largest relative difference of the results (issue 14: rlgc at least 5x faster).
Target memory: numpy needs a few arrays of the series' size (8 bytes a sample each)."""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np


def octave_factors(n):
    m, out = 1, []
    while m <= n // 4:
        out.append(m)
        m *= 2
    return out


def allan_numpy(x, factors):
    """The textbook formulas, vectorised; τ0 = 1 (deviations of the phase's rate)."""
    n = len(x)
    res = {"adev": [], "oadev": [], "mdev": [], "hdev": []}
    for m in factors:
        d = x[2 * m:] - 2.0 * x[m:n - m] + x[:n - 2 * m]          # second differences
        res["oadev"].append(np.sqrt(np.dot(d, d) / (2.0 * m * m * len(d))))
        dn = d[::m]
        res["adev"].append(np.sqrt(np.dot(dn, dn) / (2.0 * m * m * len(dn))))
        # MDEV: moving sums of m second differences, via a cumulative sum.
        c = np.concatenate(([0.0], np.cumsum(d)))
        s = c[m:] - c[:-m]
        s = s[: n - 3 * m + 1]
        res["mdev"].append(np.sqrt(np.dot(s, s) / (2.0 * m ** 4 * len(s))))
        h = x[3 * m:] - 3.0 * x[2 * m:n - m] + 3.0 * x[m:n - 2 * m] - x[:n - 3 * m]
        hn = h[::m]
        res["hdev"].append(np.sqrt(np.dot(hn, hn) / (6.0 * m * m * len(hn))))
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=float, default=1e8)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--bench", default=os.path.join(os.path.dirname(__file__), "..", "build", "bench", "bench_allan"))
    ap.add_argument("--jobs", type=int, default=os.cpu_count())
    a = ap.parse_args()
    n = int(a.samples)
    rng = np.random.default_rng(7)
    x = np.cumsum(rng.standard_normal(n)) * 1e-3 + rng.standard_normal(n) * 1e-6 + 1e3
    with tempfile.NamedTemporaryFile(suffix=".f64", delete=False) as f:
        path = f.name
    try:
        x.astype("<f8").tofile(path)
        factors = octave_factors(n)
        cpp = json.loads(subprocess.run([a.bench, path, "--repeat", str(a.repeat), "--jobs", str(a.jobs)],
                                        check=True, capture_output=True, text=True).stdout)
        np_times = []
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            ref = allan_numpy(x, factors)
            np_times.append(time.perf_counter() - t0)
    finally:
        os.unlink(path)
    worst = 0.0
    for key in ("adev", "oadev", "mdev", "hdev"):
        for ours, theirs in zip(cpp[key], ref[key]):
            worst = max(worst, abs(ours - theirs) / abs(theirs))
    t_cpp = statistics.median(cpp["seconds"])
    t_np = statistics.median(np_times)
    print(json.dumps({
        "samples": n, "factors": len(factors), "jobs": cpp["jobs"],
        "rlgc_s": cpp["seconds"], "numpy_s": np_times,
        "rlgc_median_s": t_cpp, "numpy_median_s": t_np,
        "speedup": t_np / t_cpp, "target": 5.0,
        "max_relative_difference": worst,
    }, indent=1))
    return 0 if worst < 1e-9 else 1


if __name__ == "__main__":
    sys.exit(main())

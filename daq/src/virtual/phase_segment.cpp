// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/virtual/phase_segment.hpp"

#include <algorithm>
#include <cmath>

namespace rlgc::sim {

PhaseSegment::PhaseSegment(double t0_s, double h_s, double psi0_rad, double rate0_rad_per_s,
                           double psi1_rad, double rate1_rad_per_s)
    : t0_(t0_s), h_(h_s) {
  const double d0 = h_s * rate0_rad_per_s;
  const double d1 = h_s * rate1_rad_per_s;
  const double dpsi = psi1_rad - psi0_rad;
  c_ = {psi0_rad, d0, 3.0 * dpsi - 2.0 * d0 - d1, -2.0 * dpsi + d0 + d1};
}

double PhaseSegment::value(double u) const { return c_[0] + u * (c_[1] + u * (c_[2] + u * c_[3])); }

double PhaseSegment::derivative_per_u(double u) const {
  return c_[1] + u * (2.0 * c_[2] + u * 3.0 * c_[3]);
}

int PhaseSegment::monotonic_pieces(std::array<double, 4>& breaks) const {
  // Fast path for the common case: the derivative c1 + 2c2·u + 3c3·u² keeps its sign on
  // [0, 1] if it does at both ends and at its own extremum (when that lies inside).
  const double d0 = c_[1];
  const double d1 = c_[1] + 2.0 * c_[2] + 3.0 * c_[3];
  if ((d0 > 0.0 && d1 > 0.0) || (d0 < 0.0 && d1 < 0.0)) {
    // The extremum u = −c2/(3c3) lies inside (0, 1) where c2 and c3 differ in sign and
    // |c2| < 3|c3|; the derivative there, c1 − c2²/(3c3), has the sign of (3c1c3 − c2²)·c3.
    // (Tested so, without the division: most steps have no extremum inside.)
    const double c2 = c_[2];
    const double c3 = c_[3];
    const bool extremum_inside = (c2 > 0.0 ? c3 < 0.0 : c2 < 0.0 && c3 > 0.0) && std::abs(c2) < 3.0 * std::abs(c3);
    if (!extremum_inside || ((3.0 * d0 * c3 - c2 * c2 > 0.0) == (c3 > 0.0)) == (d0 > 0.0)) {
      breaks[0] = 0.0;
      breaks[1] = 1.0;
      return 1;
    }
  }
  // Roots of the derivative inside (0, 1).
  std::array<double, 2> roots{};
  int n_roots = 0;
  const double qa = 3.0 * c_[3];
  const double qb = 2.0 * c_[2];
  const double qc = c_[1];
  if (std::abs(qa) < 1e-300) {
    if (qb != 0.0) roots[n_roots++] = -qc / qb;
  } else {
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc > 0.0) {
      // Numerically stable pair of roots.
      const double q = -0.5 * (qb + std::copysign(std::sqrt(disc), qb));
      roots[n_roots++] = q / qa;
      if (q != 0.0) roots[n_roots++] = qc / q;
    }
  }
  std::sort(roots.begin(), roots.begin() + n_roots);
  int n = 0;
  breaks[n++] = 0.0;
  for (int i = 0; i < n_roots; ++i) {
    if (roots[i] > 0.0 && roots[i] < 1.0) breaks[n++] = roots[i];
  }
  breaks[n++] = 1.0;
  return n - 1;
}

double PhaseSegment::solve(double level_rad, double ua, double ub) const {
  return solve(level_rad, ua, ub, value(ua), value(ub));
}

double PhaseSegment::solve(double level_rad, double ua, double ub, double psi_a,
                           double psi_b) const {
  // Safeguarded Newton: the bracket [lo, hi] always holds the root, so a Newton step that
  // leaves it falls back to bisection. Newton converges quadratically here (a smooth
  // monotonic cubic); it stops when its step is below 1e-4 of the segment and the error that
  // step leaves, estimated from ψ'' and ψ', is below 1e-9 of it (< 4e-15 s for a 4 µs step,
  // far below even a picosecond tagger's resolution). (The step's size alone, as before,
  // left up to 1e-6 of the segment on strongly curved pieces: PhaseSegment tests.)
  constexpr int kMaxIterations = 30;
  constexpr double kTolU = 1e-4;
  constexpr double kErrU = 1e-9;
  double lo = ua;
  double hi = ub;
  const double f_lo = psi_a - level_rad;
  const double f_hi = psi_b - level_rad;
  if (f_lo == 0.0) return lo;
  if (f_hi == 0.0) return hi;
  const bool lo_negative = f_lo < 0.0;
  double u = lo - 1.0;  // no start yet
  if (c_[1] != 0.0) {
    // Away from a turnaround ψ is nearly linear over a step: ψ = c0 + c1·(u + a·u² + b·u³)
    // with small a and b. Its series reversion to third order,
    // u = t − a·t² + (2a² − b)·t³ with t = (level − c0)/c1, errs by ~5ab·t⁴ (≈ 1e-5 of the
    // step at the default 2 rad a step) where the secant errs by ~a/4, so the first Newton
    // step is already below the tolerance: 1.01 iterations per edge instead of 1.73 (the
    // default gyro). Near a turnaround a and b are not small and the secant stays.
    constexpr double kReversionLimit = 0.05;  // |a| + |b|: the reversion's terms fall by ≥ 20×
    const double inv_c1 = 1.0 / c_[1];
    const double a = c_[2] * inv_c1;
    const double b = c_[3] * inv_c1;
    if (std::abs(a) + std::abs(b) < kReversionLimit) {
      const double t = (level_rad - c_[0]) * inv_c1;
      const double reverted = t * (1.0 - t * (a - t * (2.0 * a * a - b)));
      if (reverted > lo && reverted < hi) u = reverted;
    }
  }
  if (!(u >= lo)) u = lo + (hi - lo) * f_lo / (f_lo - f_hi);  // the secant's start
  for (int i = 0; i < kMaxIterations; ++i) {
    const double f = value(u) - level_rad;
    if (f == 0.0) return u;
    if ((f < 0.0) == lo_negative) {
      lo = u;
    } else {
      hi = u;
    }
    const double d = derivative_per_u(u);
    const double newton = d != 0.0 ? u - f / d : lo - 1.0;
    if (newton >= lo && newton <= hi) {
      // Newton's error after a step s is ≈ |ψ''|/(2|ψ'|)·s²: small once s is, but on a
      // strongly curved piece (near a turnaround) not as small as s² alone suggests.
      const double step = newton - u;
      const double curvature = 2.0 * c_[2] + 6.0 * c_[3] * u;
      if (std::abs(step) <= kTolU && std::abs(curvature) * step * step <= 2.0 * kErrU * std::abs(d)) return newton;
      u = newton;
    } else {
      u = 0.5 * (lo + hi);  // Newton left the bracket: bisect
      if (hi - lo <= kErrU) return u;
    }
  }
  return u;
}

}  // namespace rlgc::sim

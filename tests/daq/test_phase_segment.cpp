// SPDX-License-Identifier: GPL-3.0-or-later
// PhaseSegment::solve against bisection, on the shapes an integrator step takes: nearly
// linear (the fast beat, where the solve starts from the cubic's series reversion), strongly
// curved, and through a turnaround (split into monotonic pieces, where it starts from the
// secant). Every edge time of the virtual gyro comes from this solve.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>

#include "rlgc/daq/virtual/phase_segment.hpp"

using rlgc::sim::PhaseSegment;

namespace {

/// The root of ψ(u) = level in [lo, hi] by bisection to the last bit.
double bisect(const PhaseSegment& s, double level, double lo, double hi) {
  const bool rising = s.value(hi) > s.value(lo);
  for (int i = 0; i < 200 && lo < hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (mid == lo || mid == hi) break;
    if ((s.value(mid) < level) == rising) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

struct Shape {
  const char* name;
  double rate_spread;  // end rate = start rate · (1 + spread·x), x uniform in [−1, 1]
  double bend;         // ψ(1) − ψ(0) = h·(mean rate)·(1 + bend·x)
};

/// Random segments of one shape: the largest deviation of solve from bisection over every
/// level k·π/2 inside each monotonic piece, in units of the step (u).
double worst_error_u(const Shape& shape, int& levels_checked) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> start(-1e4, 1e4);
  constexpr double kStep_s = 3e-6;
  constexpr double kRate_rad_per_s = 6e5;  // 1.8 rad a step: the fast beat
  double worst = 0.0;
  for (int trial = 0; trial < 2000; ++trial) {
    const double rate0 = kRate_rad_per_s * (trial % 2 == 0 ? 1.0 : -1.0);
    const double rate1 = rate0 * (1.0 + shape.rate_spread * unit(rng));
    const double psi0 = start(rng);
    const double psi1 = psi0 + kStep_s * 0.5 * (rate0 + rate1) * (1.0 + shape.bend * unit(rng));
    const PhaseSegment s(0.0, kStep_s, psi0, rate0, psi1, rate1);
    std::array<double, 4> breaks{};
    const int pieces = s.monotonic_pieces(breaks);
    for (int p = 0; p < pieces; ++p) {
      const double ua = breaks[p];
      const double ub = breaks[p + 1];
      const double pa = s.value(ua);
      const double pb = s.value(ub);
      constexpr double kQuarter = M_PI / 2.0;
      const double lo_level = std::min(pa, pb);
      const double hi_level = std::max(pa, pb);
      for (double k = std::ceil(lo_level / kQuarter); k * kQuarter <= hi_level; k += 1.0) {
        const double level = k * kQuarter;
        const double u = s.solve(level, ua, ub, pa, pb);
        EXPECT_GE(u, ua);
        EXPECT_LE(u, ub);
        const double ref = bisect(s, level, ua, ub);
        worst = std::max(worst, std::abs(u - ref));
        ++levels_checked;
      }
    }
  }
  return worst;
}

}  // namespace

TEST(PhaseSegment, SolveMatchesBisectionOnEveryShapeOfStep) {
  // Nearly linear (the reversion's case), curved enough for the secant to take over, and
  // rates changing sign inside the step (turnarounds: two or three monotonic pieces).
  const Shape shapes[] = {{"nearly linear", 0.01, 0.002},
                          {"curved", 0.3, 0.1},
                          {"through a turnaround", 2.5, 0.8}};
  for (const Shape& shape : shapes) {
    int levels = 0;
    const double worst = worst_error_u(shape, levels);
    SCOPED_TRACE(shape.name);
    EXPECT_GT(levels, 1000);
    // The solve's own claim: good to ~1e-8 of the step (docs/virtual-gyro.md); at 3 µs a
    // step that is 3e-14 s. Bisection here is exact to rounding; ψ ~ 1e4 rad rounds at
    // ~2e-12 rad, ≈ 1e-12 of the step at this rate.
    EXPECT_LT(worst, 1e-8);
  }
}

TEST(PhaseSegment, SolveReturnsTheEndsAndStaysInsideAStandingBracket) {
  const PhaseSegment s(1.0, 4e-6, 10.0, 1e5, 10.4, 1e5);
  EXPECT_EQ(s.solve(10.0, 0.0, 1.0), 0.0);
  EXPECT_EQ(s.solve(s.value(1.0), 0.0, 1.0), 1.0);
  // A level inside a sub-bracket is found there, not elsewhere in the step.
  const double u = s.solve(s.value(0.6), 0.5, 0.7);
  EXPECT_NEAR(u, 0.6, 1e-12);
  // A start with zero rate (exactly at a vertex) falls back to the secant.
  const PhaseSegment vertex(0.0, 4e-6, 5.0, 0.0, 5.001, 500.0);
  const double v = vertex.solve(5.0005, 0.0, 1.0);
  EXPECT_NEAR(vertex.value(v), 5.0005, 1e-12);
}

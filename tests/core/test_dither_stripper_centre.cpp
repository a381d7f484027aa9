// SPDX-License-Identifier: GPL-3.0-or-later
// The edge fit's centre: each window is fitted again, centred on the zero of the dither it
// found, until the centre moves less than 1e-4 of a half period. A dither whose amplitude
// changes within the window puts its turnarounds asymmetrically, µs off the zero, and leaves
// the fit's envelopes inexact, so the centre converges over passes: the one the fit ends on
// must be the dither's zero to within what the converged fit gives, not where a pass stopped
// short of it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "rlgc/core/compensator/dither_stripper.hpp"
#include "rlgc/core/compensator/edge_fit.hpp"

using namespace rlgc;

namespace {

constexpr double kDitherHz = 400.0;
constexpr double kOmega_rad_per_s = 2.0 * M_PI * kDitherHz;
constexpr double kStep_rad = M_PI / 2.0;  // one quadrature level
constexpr double kAmplitude_rad = 120.0;
/// The amplitude swings by ±10 % at 37 Hz: 0.6 rad of its cycle in a window, more curvature
/// than the window's cubic follows exactly.
constexpr double kSwing = 0.1;
constexpr double kSwingHz = 37.0;
constexpr double kInput_rad_per_s = 3.0;
constexpr double kPhase0_rad = 0.4;
constexpr int kHalfCycles = 200;

double amplitude(double t) { return kAmplitude_rad * (1.0 + kSwing * std::sin(2.0 * M_PI * kSwingHz * t)); }
double psi(double t) { return kInput_rad_per_s * t + amplitude(t) * std::sin(kOmega_rad_per_s * t + kPhase0_rad); }
double psi_rate(double t) {
  const double da = kAmplitude_rad * kSwing * 2.0 * M_PI * kSwingHz * std::cos(2.0 * M_PI * kSwingHz * t);
  return kInput_rad_per_s + da * std::sin(kOmega_rad_per_s * t + kPhase0_rad) +
         amplitude(t) * kOmega_rad_per_s * std::cos(kOmega_rad_per_s * t + kPhase0_rad);
}

/// A root of f between a and b (f(a), f(b) of opposite signs), to the double's resolution.
template <typename F>
double bisect(F&& f, double a, double b) {
  const bool rising = f(a) < 0.0;
  for (int it = 0; it < 200 && a < b; ++it) {
    const double m = 0.5 * (a + b);
    if (m == a || m == b) break;
    if ((f(m) < 0.0) == rising) {
      a = m;
    } else {
      b = m;
    }
  }
  return 0.5 * (a + b);
}

struct Fits final : EdgeFitLog {
  std::vector<EdgeFit> records;
  void on_fit(const EdgeFit& fit) override { records.push_back(fit); }
};

}  // namespace

TEST(DitherStripperCentre, TheFitEndsCentredOnTheDithersZero) {
  DitherStripper stripper(0);
  Fits log;
  stripper.use_fits(nullptr, &log);
  const double half_s = 0.5 / kDitherHz;
  // Turnarounds near ωt + φ₀ = π/2 + kπ, where the rate changes sign; the crossings of every
  // level between two of them, exact (no card tick: the centre's error is the fit's alone).
  const auto turn = [&](int k) {
    const double near_s = (M_PI / 2.0 + k * M_PI - kPhase0_rad) / kOmega_rad_per_s;
    return bisect(psi_rate, near_s - 0.1 * half_s, near_s + 0.1 * half_s);
  };
  double from_s = turn(0);
  for (int k = 1; k <= kHalfCycles; ++k) {
    stripper.on_turnaround(from_s, 0.0, kDitherHz);
    const double to_s = turn(k);
    const int direction = psi(to_s) > psi(from_s) ? 1 : -1;
    auto level = static_cast<long>(direction > 0 ? std::floor(psi(from_s) / kStep_rad) + 1
                                                 : std::ceil(psi(from_s) / kStep_rad) - 1);
    for (;; level += direction) {
      const double target = static_cast<double>(level) * kStep_rad;
      if ((psi(to_s) - target) * direction < 0.0) break;
      stripper.on_crossing(bisect([&](double t) { return psi(t) - target; }, from_s, to_s), target);
    }
    from_s = to_s;
  }
  ASSERT_GT(log.records.size(), static_cast<std::size_t>(kHalfCycles - 10));
  // The turnarounds' midpoint is off the zero by up to 3.7 µs (what the passes correct); the
  // centre the fit ends on is within 1 ns of it in every window: 0.22 ns here, 0.02 ns with
  // every pass taken, 4.6 ns when re-centring stops after its first step.
  double worst_midpoint_s = 0.0;
  double worst_centre_s = 0.0;
  int samples = 0;
  for (const EdgeFit& f : log.records) {
    // The first window reaches before the first crossing: dropped.
    if (f.outcome == EdgeFit::Outcome::dropped) continue;
    ASSERT_EQ(f.outcome, EdgeFit::Outcome::sample);
    const double zero_s =
        (std::round((kOmega_rad_per_s * f.centre_s + kPhase0_rad) / M_PI) * M_PI - kPhase0_rad) / kOmega_rad_per_s;
    worst_midpoint_s = std::max(worst_midpoint_s, std::abs(0.5 * (f.turn_before_s + f.turn_after_s) - zero_s));
    worst_centre_s = std::max(worst_centre_s, std::abs(f.centre_s - zero_s));
    ++samples;
  }
  std::printf("%d windows: midpoint off the zero by up to %.3g s, the fit's centre by up to %.3g s\n", samples,
              worst_midpoint_s, worst_centre_s);
  EXPECT_GT(samples, kHalfCycles - 10);
  EXPECT_GT(worst_midpoint_s, 1e-6);
  EXPECT_LT(worst_centre_s, 1e-9);
}

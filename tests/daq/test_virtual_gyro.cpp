// SPDX-License-Identifier: GPL-3.0-or-later
// Physics of the virtual gyro against theory (methods.md §2, §5) and against itself
// integrated much more finely.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "rlgc/core/theory.hpp"
#include "rlgc/core/truth_stats.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/daq/virtual/virtual_gyro.hpp"

using namespace rlgc;
using namespace rlgc::sim;

namespace {

GyroOutput run(const GyroParams& p, double duration_s, std::uint64_t seed = 7) {
  VirtualGyro g(p, seed);
  GyroOutput out;
  g.run_until(duration_s, out);
  return out;
}

double eq6_deg_per_rt_h(const GyroParams& p) {
  return rad_per_rt_s_to_deg_per_rt_h(dither_random_walk_rad_per_rt_s(
      p.lockin_rad_per_s(), p.shape, p.perimeter_m, p.dither_amp_rad_per_s(), p.wavelength_m));
}

}  // namespace

class RandomWalkVsEq6 : public ::testing::TestWithParam<double> {};

TEST_P(RandomWalkVsEq6, WithinTenPercent) {
  GyroParams p;
  p.perimeter_m = GetParam();
  const GyroOutput out = run(p, 5.0);
  const TruthSummary s = summarize_truth(out.turnarounds, p.k_fringes_per_rad(), p.dither_freq_hz);
  ASSERT_GT(s.turnarounds, 3900U);
  const double measured = rad_per_rt_s_to_deg_per_rt_h(s.rw_rad_per_rt_s);
  EXPECT_NEAR(measured / eq6_deg_per_rt_h(p), 1.0, 0.10)
      << "L = " << p.perimeter_m << " m: measured " << measured << ", eq. 6 " << eq6_deg_per_rt_h(p);
}

INSTANTIATE_TEST_SUITE_P(Lengths, RandomWalkVsEq6, ::testing::Values(0.15, 0.28, 0.34));

TEST(VirtualGyro, TurnaroundErrorsFollowFresnelOverRandomPhases) {
  GyroParams p;
  const GyroOutput out = run(p, 3.0);
  ASSERT_GT(out.turnarounds.size(), 2000U);
  // The vertex phases must really cover the circle (the dither noise decorrelates them).
  std::vector<int> bins(8, 0);
  double sxy = 0.0;
  double sxx = 0.0;
  double syy = 0.0;
  for (const auto& t : out.turnarounds) {
    const double phase = std::fmod(std::fmod(t.vertex_phase_rad, kTwoPi) + kTwoPi, kTwoPi);
    ++bins[static_cast<std::size_t>(phase / kTwoPi * 8.0) % 8];
    sxy += t.true_step_rad * t.fresnel_step_rad;
    sxx += t.fresnel_step_rad * t.fresnel_step_rad;
    syy += t.true_step_rad * t.true_step_rad;
  }
  for (const int b : bins) EXPECT_GT(b, static_cast<int>(out.turnarounds.size() / 10));
  const TruthSummary s = summarize_truth(out.turnarounds, p.k_fringes_per_rad(), p.dither_freq_hz);
  // First-order theory explains the true steps to a few percent (the rest is second order
  // in Ω_L and the lock-in ripple at the sample points).
  EXPECT_LT(s.fresnel_rms_rel, 0.08);
  EXPECT_GT(sxy / std::sqrt(sxx * syy), 0.995);
  // RMS of a uniformly distributed sin: peak/√2 (eq. 5).
  const double peak = max_turnaround_error_rad(p.lockin_rad_per_s(), p.shape, p.perimeter_m,
                                               p.dither_amp_rad_per_s(), p.dither_freq_hz,
                                               p.wavelength_m);
  EXPECT_NEAR(s.step_rms_rad / (peak / std::sqrt(2.0)), 1.0, 0.05);
}

TEST(VirtualGyro, NoLockinMeansNoError) {
  GyroParams p;
  p.lockin_deg_per_s = 0.0;
  const GyroOutput out = run(p, 0.5);
  for (const auto& t : out.turnarounds) EXPECT_EQ(t.true_step_rad, 0.0);
  for (const auto& e : out.error_samples) EXPECT_EQ(e.error_rad, 0.0);
}

TEST(VirtualGyro, EdgeTimesMatchAFinerIntegration) {
  // item 6: the default integrator against one with 32× smaller steps in phase and time
  // (RK4: ~10⁶× smaller truncation error).
  GyroParams p;
  GyroParams fine = p;
  fine.integrator = p.integrator.refined(32.0);
  const GyroOutput a = run(p, 0.25, 3);
  const GyroOutput b = run(fine, 0.25, 3);
  ASSERT_EQ(a.edges.size(), b.edges.size());
  std::vector<double> err_s;
  double sum_sq = 0.0;
  for (std::size_t i = 0; i < a.edges.size(); ++i) {
    ASSERT_EQ(a.edges[i].role, b.edges[i].role);
    ASSERT_EQ(a.edges[i].edge, b.edges[i].edge);
    const double e = std::abs(a.edges[i].time_s - b.edges[i].time_s);
    err_s.push_back(e);
    sum_sq += e * e;
  }
  std::sort(err_s.begin(), err_s.end());
  const double rms_s = std::sqrt(sum_sq / static_cast<double>(err_s.size()));
  const double median_s = err_s[err_s.size() / 2];
  const double p999_s = err_s[err_s.size() * 999 / 1000];
  RecordProperty("edge_error_rms_ns", std::to_string(rms_s * 1e9));
  RecordProperty("edge_error_p999_ns", std::to_string(p999_s * 1e9));
  RecordProperty("edge_error_max_ns", std::to_string(err_s.back() * 1e9));
  // The target of 0.1 ns holds for 99.9 % of edges; RMS is far below it.
  EXPECT_LT(rms_s, 0.05e-9);
  EXPECT_LT(median_s, 0.01e-9);
  EXPECT_LT(p999_s, 0.1e-9);
  // The largest errors sit at edges that graze a turnaround, where dt/dψ is huge; they stay
  // far below a 10 ns card tick.
  EXPECT_LT(err_s.back(), 1e-9);
}

TEST(VirtualGyro, ResultDoesNotDependOnHowTimeIsCut) {
  GyroParams p;
  p.detector.noise_rms = 0.02;
  p.rate_noise_deg_per_rt_h = 1e-4;
  VirtualGyro whole(p, 11);
  VirtualGyro pieces(p, 11);
  GyroOutput a;
  GyroOutput b;
  whole.run_until(0.2, a);
  for (int i = 1; i <= 37; ++i) pieces.run_until(0.2 * i / 37.0, b);
  ASSERT_EQ(a.edges.size(), b.edges.size());
  for (std::size_t i = 0; i < a.edges.size(); ++i) EXPECT_EQ(a.edges[i].time_s, b.edges[i].time_s);
  ASSERT_EQ(a.turnarounds.size(), b.turnarounds.size());
}

TEST(VirtualGyro, DetectorNoiseMakesChatterAtTurnarounds) {
  GyroParams p;
  p.detector.noise_rms = 0.05;
  const GyroOutput out = run(p, 0.5);
  GyroParams clean;
  const GyroOutput ref = run(clean, 0.5);
  // Noise adds edge pairs: more edges than the clean gyro, all in ±pairs near turnarounds.
  EXPECT_GT(out.edges.size(), ref.edges.size() + 50);
  // Rising and falling edges still alternate on each channel (chatter is never a lost edge).
  std::array<int, 3> prev{-1, -1, -1};  // A, B, pick-off
  for (const auto& e : out.edges) {
    const auto ch = static_cast<std::size_t>(e.role);
    ASSERT_NE(prev[ch], static_cast<int>(e.edge));
    prev[ch] = static_cast<int>(e.edge);
  }
}

TEST(VirtualGyro, HysteresisAndOffsetsShiftTheSwitchingPhases) {
  GyroParams p;
  p.detector.hysteresis = 0.1;
  p.detector.offset_a = 0.05;
  p.detector.quadrature_error_rad = 0.05;
  const GyroOutput out = run(p, 0.2);
  GyroParams clean;
  const GyroOutput ref = run(clean, 0.2);
  // Same motion, same number of crossings away from turnarounds: edge counts agree to within
  // the few crossings hysteresis suppresses at turnarounds.
  EXPECT_NEAR(static_cast<double>(out.edges.size()), static_cast<double>(ref.edges.size()),
              0.02 * static_cast<double>(ref.edges.size()));
  EXPECT_NE(out.edges[10].time_s, ref.edges[10].time_s);
}

TEST(VirtualGyro, PickoffMarksPeakDitherRateTwicePerCycle) {
  GyroParams p;
  p.pickoff = true;
  const GyroOutput out = run(p, 0.1);
  std::vector<AnalogEdge> pick;
  for (const auto& e : out.edges) {
    if (e.role == SignalRole::pickoff) pick.push_back(e);
  }
  ASSERT_EQ(pick.size(), 80U);  // 400 Hz, two zero crossings per cycle, 0.1 s
  EXPECT_NEAR(pick[0].time_s, 0.25 / 400.0, 1e-12);
  EXPECT_EQ(pick[0].edge, Edge::rising);
  EXPECT_EQ(pick[1].edge, Edge::falling);
}

TEST(VirtualGyro, SingleChannelReadoutHasOnlyA) {
  GyroParams p;
  p.detector.quadrature = false;
  p.pickoff = false;
  const GyroOutput out = run(p, 0.1);
  GyroParams quad;
  quad.pickoff = false;
  const GyroOutput ref = run(quad, 0.1);
  for (const auto& e : out.edges) ASSERT_EQ(e.role, SignalRole::a);
  EXPECT_NEAR(static_cast<double>(out.edges.size()), static_cast<double>(ref.edges.size()) / 2.0, 20.0);
}

TEST(VirtualGyro, LockinDriftChangesTheErrorsSlowly) {
  GyroParams p;
  p.lockin_drift = 0.5;
  p.drift_period_s = 4.0;
  const GyroOutput out = run(p, 2.0);
  // Ω_L(t) = Ω_L·(1 + 0.5 sin(2πt/4)): the first second has larger errors than the second.
  // Mean squared step near t = 1 s (Ω_L × 1.5) against t ∈ (1.75, 2) s (Ω_L × ≈1.1).
  double early = 0.0;
  double late = 0.0;
  int n_early = 0;
  int n_late = 0;
  for (const auto& t : out.turnarounds) {
    const double sq = t.true_step_rad * t.true_step_rad;
    if (t.time_s > 0.75 && t.time_s < 1.25) {
      early += sq;
      ++n_early;
    }
    if (t.time_s > 1.75) {
      late += sq;
      ++n_late;
    }
  }
  ASSERT_GT(n_early, 300);
  ASSERT_GT(n_late, 150);
  EXPECT_GT(early / n_early, 1.4 * late / n_late);
}

TEST(VirtualGyro, RejectsImpossibleParameters) {
  GyroParams p;
  p.perimeter_m = -1.0;
  EXPECT_THROW(VirtualGyro(p, 1), std::invalid_argument);
  p = GyroParams{};
  p.dither_amp_deg_per_s = 0.01;
  EXPECT_THROW(VirtualGyro(p, 1), std::invalid_argument);
  EXPECT_NE(validate(p).find("dither-amp"), std::string::npos);
}

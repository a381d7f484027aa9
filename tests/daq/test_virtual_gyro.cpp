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
#include "rlgc/daq/virtual/dither.hpp"
#include "rlgc/daq/virtual/drift_walk.hpp"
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
  // First-order theory explains the true steps (without the lock-in ripple at the sample
  // points, which the truth leaves out) to 0.04 %; with the ripple it was 4 %.
  EXPECT_LT(s.fresnel_rms_rel, 0.004);
  EXPECT_GT(sxy / std::sqrt(sxx * syy), 0.995);
  // RMS of a uniformly distributed sin: peak/√2 (eq. 5).
  const double peak = max_turnaround_error_rad(p.lockin_rad_per_s(), p.shape, p.perimeter_m,
                                               p.dither_amp_rad_per_s(), p.dither_freq_hz,
                                               p.wavelength_m);
  EXPECT_NEAR(s.step_rms_rad / (peak / std::sqrt(2.0)), 1.0, 0.05);
}

namespace {

/// Full-cycle sums (consecutive pairs) of the true steps' departure from the Fresnel
/// prediction: what a perfect first-order compensator would leave as walk.
double fresnel_cycle_rms_rad(const GyroOutput& out) {
  double sum_sq = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 1; i < out.turnarounds.size(); ++i) {
    const auto& a = out.turnarounds[i - 1];
    const auto& b = out.turnarounds[i];
    const double cycle = (a.true_step_rad - a.fresnel_step_rad) + (b.true_step_rad - b.fresnel_step_rad);
    sum_sq += cycle * cycle;
    ++n;
  }
  return std::sqrt(sum_sq / static_cast<double>(n));
}

}  // namespace

TEST(VirtualGyro, TheTruthLeavesOutTheLockinRippleWhateverTheInputRate) {
  // At the peak-rate samples φ still ripples by ε·cos θ/ψ̇ (up to Ω_L/Ω_d = 5e-4 rad here):
  // bounded, no walk. Without an input rate every sample sees the same θ and the ripple
  // cancelled over each cycle; with one it did not, and the truth's full-cycle increments
  // carried it: 5.5e-4 rad here at 3 600 deg/h, 2.3e-4 at 100, ten times a compensated
  // walk's. Left out, a first-order
  // compensator with the true constants leaves ≈ 8e-6 rad per cycle at any input rate.
  GyroParams still;
  still.input_rate_deg_per_h = 0.0;
  GyroParams turning = still;
  turning.input_rate_deg_per_h = 3600.0;
  GyroParams slow = still;
  slow.input_rate_deg_per_h = 100.0;
  const double still_rad = fresnel_cycle_rms_rad(run(still, 2.0));
  const double turning_rad = fresnel_cycle_rms_rad(run(turning, 2.0));
  const double slow_rad = fresnel_cycle_rms_rad(run(slow, 2.0));
  RecordProperty("cycle_rms_still_rad", std::to_string(still_rad));
  RecordProperty("cycle_rms_3600_deg_per_h_rad", std::to_string(turning_rad));
  EXPECT_LT(still_rad, 2e-5);
  EXPECT_LT(turning_rad, 2e-5);
  EXPECT_LT(slow_rad, 2e-5);
  // The error samples are the same truth: one sample to the next is that half cycle's step.
  const GyroOutput out = run(turning, 0.5);
  ASSERT_GT(out.turnarounds.size(), 300U);
  std::size_t checked = 0;
  for (std::size_t i = 1; i < out.error_samples.size(); ++i) {
    const double t0 = out.error_samples[i - 1].time_s;
    const double t1 = out.error_samples[i].time_s;
    for (const auto& turn : out.turnarounds) {
      if (turn.time_s > t0 && turn.time_s < t1) {
        // e = −φ: the step in φ is minus the error's.
        EXPECT_NEAR(turn.true_step_rad, -(out.error_samples[i].error_rad - out.error_samples[i - 1].error_rad), 1e-15);
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 300U);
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
  // An input rate the dither cannot turn round names the limit, in both units, as printed.
  p = GyroParams{};
  p.input_rate_deg_per_h = 180000.0;  // 50 deg/s against 100 deg/s of dither
  EXPECT_EQ(validate(p), "input-rate (180000 deg/h = 50 deg/s) must stay below half the dither amplitude "
                         "(50 deg/s = 180000 deg/h here), or the dither never turns the phase around");
}

namespace {

/// A gyro with every physics item 1 of issue 12 adds: lock-in harmonics, warm-up ramps and
/// random walks of Ω_L and β, a detuned and distorted dither; and a dither whose resonance
/// moves as it warms.
GyroParams real_gyro() {
  GyroParams p;
  p.lockin_harmonics = {{2, 0.3, 0.7}, {3, 0.15, 1.9}};
  p.lockin_warmup = 0.3;
  p.beta_warmup_rad = 5.0;  // 1 rad/s at the start
  p.warmup_time_s = 5.0;
  p.lockin_walk_per_rt_s = 0.05;
  p.beta_walk_rad_per_rt_s = 0.3;
  p.dither_detune_hz = 15.0;
  p.dither_distortion = 0.05;
  p.dither_warmup_hz = 2.0;
  return p;
}

}  // namespace

TEST(VirtualGyro, TruthStaysExactWithHarmonicsDriftAndADistortedDither) {
  // The true error (and so every truth figure) against an integration with 32× finer steps.
  const GyroParams p = real_gyro();
  GyroParams fine = p;
  fine.integrator = p.integrator.refined(32.0);
  const GyroOutput a = run(p, 0.25, 3);
  const GyroOutput b = run(fine, 0.25, 3);
  ASSERT_EQ(a.edges.size(), b.edges.size());
  ASSERT_EQ(a.turnarounds.size(), b.turnarounds.size());
  ASSERT_GT(a.turnarounds.size(), 190U);
  double worst_step = 0.0;
  for (std::size_t i = 0; i < a.turnarounds.size(); ++i) {
    worst_step = std::max(worst_step, std::abs(a.turnarounds[i].true_step_rad - b.turnarounds[i].true_step_rad));
  }
  double worst_edge_s = 0.0;
  for (std::size_t i = 0; i < a.edges.size(); ++i) {
    worst_edge_s = std::max(worst_edge_s, std::abs(a.edges[i].time_s - b.edges[i].time_s));
  }
  RecordProperty("worst_step_error_nrad", std::to_string(worst_step * 1e9));
  RecordProperty("worst_edge_error_ns", std::to_string(worst_edge_s * 1e9));
  // Steps are ~0.02 rad; a truth good to 1e-6 rad is 1e-4 of them.
  EXPECT_LT(worst_step, 1e-6);
  EXPECT_LT(worst_edge_s, 1e-9);
}

TEST(VirtualGyro, HarmonicsAddTheirOwnFresnelSteps) {
  // The first-order prediction with each harmonic's part (curvature n·a) follows the true
  // steps as closely with harmonics as the fundamental alone does without them.
  auto residual = [](const GyroParams& p) {
    const GyroOutput out = run(p, 2.0, 5);
    double res = 0.0;
    double sq = 0.0;
    for (const auto& t : out.turnarounds) {
      res += (t.true_step_rad - t.fresnel_step_rad) * (t.true_step_rad - t.fresnel_step_rad);
      sq += t.true_step_rad * t.true_step_rad;
    }
    return std::sqrt(res / sq);
  };
  GyroParams plain;
  GyroParams harmonic;
  harmonic.lockin_harmonics = {{2, 0.3, 0.7}, {3, 0.15, 1.9}};
  const double r_plain = residual(plain);
  const double r_harmonic = residual(harmonic);
  RecordProperty("fresnel_residual_plain", std::to_string(r_plain));
  RecordProperty("fresnel_residual_harmonic", std::to_string(r_harmonic));
  EXPECT_LT(r_plain, 0.06);
  EXPECT_LT(r_harmonic, 0.06);
  // Without the harmonics' parts the prediction would miss their whole share of the steps.
  GyroParams ignored = harmonic;
  const GyroOutput out = run(ignored, 2.0, 5);
  double missing = 0.0;
  double sq = 0.0;
  for (const auto& t : out.turnarounds) {
    const double first_order = fresnel_turnaround_step_rad(ignored.k_fringes_per_rad(), ignored.lockin_rad_per_s(),
                                                           ignored.beta_rad, t.vertex_phase_rad,
                                                           t.curvature_rad_per_s2, t.phase_minimum);
    missing += (t.true_step_rad - first_order) * (t.true_step_rad - first_order);
    sq += t.true_step_rad * t.true_step_rad;
  }
  EXPECT_GT(std::sqrt(missing / sq), 2.0 * r_harmonic);
}

TEST(VirtualGyro, DetunedDitherTurnsAtItsOwnFrequency) {
  GyroParams p;
  p.dither_detune_hz = 15.0;
  p.dither_noise = 0.0;
  const GyroOutput out = run(p, 1.0);
  ASSERT_GT(out.turnarounds.size(), 800U);
  const double span_s = out.turnarounds.back().time_s - out.turnarounds.front().time_s;
  const double half_periods = static_cast<double>(out.turnarounds.size() - 1);
  EXPECT_NEAR(half_periods / (2.0 * span_s), 415.0, 0.01);
}

TEST(Dither, AWarmingDithersRateAndAccelerationAreItsAnglesDerivatives) {
  // The frequency moves 2 Hz with a 0.3 s time constant (ω'/ω = 1.7 % per second at the
  // start): the rate's term −A·g·(1/ω)' is 6.6e-6 of the peak rate, the acceleration's
  // terms in ω' as much of A·ω, far above what central differences over 0.1 µs resolve.
  const double peak_rad_per_s = deg_per_s_to_rad_per_s(100.0);
  const Dither d(400.0, peak_rad_per_s, 0.05, 3, 0.02, DitherWarmup{2.0, 0.3});
  constexpr double kDelta_s = 1e-7;
  const double omega = d.omega_rad_per_s();
  for (double t = 0.0013; t < 1.0; t += 0.0437) {
    const DitherState x = d.at(t);
    const double rate = (d.at(t + kDelta_s).angle_rad - d.at(t - kDelta_s).angle_rad) / (2.0 * kDelta_s);
    const double accel = (d.at(t + kDelta_s).rate_rad_per_s - d.at(t - kDelta_s).rate_rad_per_s) / (2.0 * kDelta_s);
    EXPECT_NEAR(x.rate_rad_per_s, rate, 1e-7 * peak_rad_per_s) << "t " << t;
    EXPECT_NEAR(x.accel_rad_per_s2, accel, 1e-7 * peak_rad_per_s * omega) << "t " << t;
    // The phase and its inverse: f(t) is its slope, time_of_cycles its inverse.
    const double slope = (d.cycles(t + kDelta_s) - d.cycles(t - kDelta_s)) / (2.0 * kDelta_s);
    EXPECT_NEAR(slope, d.freq_at_hz(t), 1e-6);
    EXPECT_NEAR(d.time_of_cycles(d.cycles(t)), t, 1e-14);
    EXPECT_NEAR(d.phase_advance_rad(t, 1e-4), kTwoPi * (d.cycles(t + 1e-4) - d.cycles(t)), 1e-10);
  }
  EXPECT_NEAR(d.freq_at_hz(10.0), 402.0, 1e-9);
}

TEST(VirtualGyro, AWarmingDitherTurnsAtItsOwnMovingFrequency) {
  // f(t) = 400 + 2·(1 − e^(−t/0.5)) Hz: the pick-off marks the phases (2k + 1)/4 of
  // ∫f, and the turnarounds' local rate follows f(t).
  GyroParams p;
  p.dither_noise = 0.0;
  p.dither_warmup_hz = 2.0;
  p.warmup_time_s = 0.5;
  const GyroOutput out = run(p, 2.0);
  const auto cycles = [](double t) { return 400.0 * t + 2.0 * (t + 0.5 * std::expm1(-t / 0.5)); };
  const auto freq = [](double t) { return 400.0 - 2.0 * std::expm1(-t / 0.5); };
  std::vector<double> pick;
  for (const auto& e : out.edges) {
    if (e.role == SignalRole::pickoff) pick.push_back(e.time_s);
  }
  ASSERT_GT(pick.size(), 1600U);
  for (std::size_t k = 0; k < pick.size(); ++k) {
    ASSERT_NEAR(cycles(pick[k]), (2.0 * static_cast<double>(k) + 1.0) / 4.0, 1e-9) << "pick-off " << k;
  }
  // Over the first and the last 0.1 s: 400.19 and 401.96 Hz, the phase's mean slope there.
  for (const double from_s : {0.0, 1.9}) {
    std::vector<double> turns;
    for (const auto& t : out.turnarounds) {
      if (t.time_s >= from_s && t.time_s < from_s + 0.1) turns.push_back(t.time_s);
    }
    ASSERT_GT(turns.size(), 70U);
    const double span_s = turns.back() - turns.front();
    const double measured_hz = 0.5 * static_cast<double>(turns.size() - 1) / span_s;
    EXPECT_NEAR(measured_hz, (cycles(turns.back()) - cycles(turns.front())) / span_s, 1e-4) << "from " << from_s;
    EXPECT_NEAR(measured_hz, freq(from_s + 0.05), 0.01) << "from " << from_s;
  }
}

TEST(VirtualGyro, DistortedDitherKeepsItsPickoffAndChangesItsCurvature) {
  // Ω_d ∝ sin ωt + d·sin 3ωt: the angle still crosses zero at the peak-rate samples, and the
  // turnaround curvature grows by 1 + 3d.
  GyroParams p;
  p.dither_noise = 0.0;
  GyroParams d = p;
  d.dither_distortion = 0.05;
  const GyroOutput a = run(p, 0.5);
  const GyroOutput b = run(d, 0.5);
  ASSERT_EQ(a.turnarounds.size(), b.turnarounds.size());
  EXPECT_NEAR(b.turnarounds[10].curvature_rad_per_s2 / a.turnarounds[10].curvature_rad_per_s2, 1.15, 1e-3);
  std::vector<double> pick_a;
  std::vector<double> pick_b;
  for (const auto& e : a.edges) if (e.role == SignalRole::pickoff) pick_a.push_back(e.time_s);
  for (const auto& e : b.edges) if (e.role == SignalRole::pickoff) pick_b.push_back(e.time_s);
  ASSERT_EQ(pick_a.size(), pick_b.size());
  for (std::size_t i = 0; i < pick_a.size(); ++i) EXPECT_NEAR(pick_a[i], pick_b[i], 1e-12);
}

TEST(VirtualGyro, WarmUpRampsTheLockinConstants) {
  // β moves 5 rad with a 5 s time constant: the steps at t ≈ 1 s follow β(t) = 5·(1 − e^(−t/5))
  // (the first-order prediction with that β fits them far better than with β(0)).
  GyroParams p;
  p.beta_warmup_rad = 5.0;
  p.warmup_time_s = 5.0;
  const GyroOutput out = run(p, 1.2);
  double with_ramp = 0.0;
  double without = 0.0;
  for (const auto& t : out.turnarounds) {
    if (t.time_s < 1.0) continue;
    const double beta_now = 5.0 * -std::expm1(-t.time_s / 5.0);
    auto f = [&](double beta) {
      return fresnel_turnaround_step_rad(p.k_fringes_per_rad(), p.lockin_rad_per_s(), beta, t.vertex_phase_rad,
                                         t.curvature_rad_per_s2, t.phase_minimum);
    };
    with_ramp += std::pow(t.true_step_rad - f(beta_now), 2);
    without += std::pow(t.true_step_rad - f(0.0), 2);
  }
  EXPECT_LT(with_ramp, 0.05 * without);
}

TEST(VirtualGyro, LockinWalksDoNotDependOnHowTimeIsCut) {
  GyroParams p = real_gyro();
  VirtualGyro whole(p, 11);
  VirtualGyro pieces(p, 11);
  GyroOutput a;
  GyroOutput b;
  whole.run_until(0.1, a);
  for (int i = 1; i <= 23; ++i) pieces.run_until(0.1 * i / 23.0, b);
  ASSERT_EQ(a.edges.size(), b.edges.size());
  for (std::size_t i = 0; i < a.edges.size(); ++i) EXPECT_EQ(a.edges[i].time_s, b.edges[i].time_s);
}

TEST(DriftWalk, GrowsAsTheSquareRootOfTime) {
  // Over 400 independent walks, the RMS after 4 s is 2·σ (σ per √s), to its sampling error.
  constexpr double kSigma = 0.3;
  double sq = 0.0;
  constexpr int kWalks = 400;
  for (int i = 0; i < kWalks; ++i) {
    const DriftWalk w(kSigma, 1000 + static_cast<std::uint64_t>(i));
    EXPECT_EQ(w.at(0.0), 0.0);
    const double v = w.at(4.0);
    sq += v * v;
  }
  const double rms = std::sqrt(sq / kWalks);
  EXPECT_NEAR(rms, 2.0 * kSigma, 2.0 * kSigma * 3.0 / std::sqrt(2.0 * kWalks));
  // Any order of evaluation gives the same walk; between knots it is linear.
  const DriftWalk w(kSigma, 5);
  const double late = w.at(3.0);
  const double early = w.at(0.5);
  EXPECT_EQ(DriftWalk(kSigma, 5).at(0.5), early);
  EXPECT_EQ(w.at(3.0), late);
  const double mid = w.at(0.5 + 0.5 * kDriftKnot_s);
  EXPECT_NEAR(mid, 0.5 * (w.at(0.5) + w.at(0.5 + kDriftKnot_s)), 1e-15);
}

TEST(VirtualGyro, RejectsImpossibleRealGyroParameters) {
  GyroParams p;
  p.lockin_harmonics = {{1, 0.3, 0.0}};
  EXPECT_NE(validate(p).find("harmonic order"), std::string::npos);
  p = GyroParams{};
  p.lockin_harmonics = {{2, 1.5, 0.0}};
  EXPECT_NE(validate(p).find("harmonic 2 amplitude"), std::string::npos);
  p = GyroParams{};
  p.dither_detune_hz = 200.0;
  EXPECT_NE(validate(p).find("dither-detune"), std::string::npos);
  p = GyroParams{};
  p.dither_distortion = 0.5;
  EXPECT_NE(validate(p).find("dither-distortion"), std::string::npos);
  p = GyroParams{};
  p.dither_warmup_hz = 8.0;  // 2 % of 400 Hz: no flexure's warm-up
  EXPECT_NE(validate(p).find("dither-warmup"), std::string::npos);
  p = GyroParams{};
  p.warmup_time_s = 0.0;
  EXPECT_NE(validate(p).find("warmup-time"), std::string::npos);
  p = GyroParams{};
  p.beta_walk_rad_per_rt_s = -1.0;
  EXPECT_NE(validate(p).find("beta-walk"), std::string::npos);
}

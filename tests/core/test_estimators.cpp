// SPDX-License-Identifier: GPL-3.0-or-later
// Estimators on synthetic turnarounds whose answer is known exactly: a sinusoidal dither
// phase ψ(s) = ψ_v + (a/ω²)(1 − cos ωs) + Ω·s (+ Δ after the vertex), sampled where it crosses
// the quadrature levels k·π/2.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "rlgc/core/compensator/estimator.hpp"
#include "rlgc/core/compensator/lockin_model.hpp"
#include "rlgc/core/units.hpp"

using namespace rlgc;

namespace {

struct Synthetic {
  double vertex_phase = 0.3;     // ψ_v
  double curvature = 2.35e9;     // a (28 cm, 100 deg/s, 400 Hz)
  double omega = kTwoPi * 400.0;
  double linear = 0.0;           // rad/s, shifts the vertex
  double step = 0.0;             // Δ, added for s > 0
  double time_quantum_s = 0.0;   // card tick; 0 = exact times
  bool minimum = true;

  [[nodiscard]] double psi(double s) const {
    const double sign = minimum ? 1.0 : -1.0;
    return vertex_phase + sign * curvature / (omega * omega) * (1.0 - std::cos(omega * s)) +
           linear * s + (s > 0.0 ? step : 0.0);
  }
};

/// Crossing times of the levels k·π/2 on one side of the vertex (side = −1 before, +1 after),
/// nearest first, by bisection on the monotonic branch.
std::vector<Crossing> crossings(const Synthetic& sy, int side, int count) {
  std::vector<Crossing> out;
  const double q = kPi / 2.0;
  const double edge = sy.psi(side * 1e-12);
  const double dir = sy.minimum ? 1.0 : -1.0;
  auto k = static_cast<std::int64_t>(dir > 0 ? std::floor(edge / q) + 1 : std::ceil(edge / q) - 1);
  for (int n = 0; n < count; ++n, k += dir > 0 ? 1 : -1) {
    const double level = static_cast<double>(k) * q;
    double lo = 1e-12;
    double hi = 1e-3;
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (lo + hi);
      ((sy.psi(side * mid) - level) * dir < 0.0 ? lo : hi) = mid;
    }
    double t = side * 0.5 * (lo + hi);
    if (sy.time_quantum_s > 0.0) t = std::floor(t / sy.time_quantum_s) * sy.time_quantum_s;
    out.push_back(Crossing{t, k});
  }
  return out;
}

struct Built {
  std::vector<Crossing> before;  // nearest last
  std::vector<Crossing> after;   // nearest first
  TurnaroundWindow w;
};

Built build(const Synthetic& sy, int per_side, bool known_dither_freq = true) {
  Built b;
  auto bef = crossings(sy, -1, per_side);
  b.before.assign(bef.rbegin(), bef.rend());
  b.after = crossings(sy, +1, per_side);
  b.w.phase_step_rad = kPi / 2.0;
  b.w.t_ref_s = 0.5 * (b.before.back().time_s + b.after.front().time_s);
  b.w.phase_ref_rad = 0.0;
  b.w.dither_omega_rad_per_s = known_dither_freq ? sy.omega : 0.0;
  b.w.before = b.before;
  b.w.after = b.after;
  return b;
}

}  // namespace

TEST(JointFit, NoLockinMeansNoStep) {
  for (const double vph : {0.1, 0.9, 2.0, 4.4}) {
    for (const bool minimum : {true, false}) {
     for (const bool known : {true, false}) {
      Synthetic sy;
      sy.vertex_phase = vph;
      sy.minimum = minimum;
      sy.linear = 300.0;
      const Built b = build(sy, 11, known);
      const StepFit f = fit_joint(b.w, 1, 10);
      ASSERT_TRUE(f.ok);
      EXPECT_NEAR(f.step_rad, 0.0, 1e-5) << vph << " " << minimum;
      EXPECT_EQ(f.phase_minimum, minimum);
      EXPECT_NEAR(f.curvature_rad_per_s2 / sy.curvature, 1.0, 0.01);
     }
    }
  }
}

TEST(JointFit, RecoversAnInjectedStep) {
  for (const double step : {-0.02, 0.005, 0.024}) {
    Synthetic sy;
    sy.step = step;
    sy.vertex_phase = 1.1;
    const Built b = build(sy, 11);
    const StepFit f = fit_joint(b.w, 1, 10);
    ASSERT_TRUE(f.ok);
    EXPECT_NEAR(f.step_rad, step, 1e-5);
    // ψ at the vertex, half-way up the step.
    EXPECT_NEAR(f.vertex_phase_rad, sy.vertex_phase + 0.5 * step, 1e-3);
  }
}

TEST(JointFit, QuantisedTimesGiveSmallErrors) {
  Synthetic sy;
  sy.step = 0.01;
  sy.time_quantum_s = 10e-9;  // 100 MHz card
  double worst = 0.0;
  double sum_sq = 0.0;
  constexpr int kCases = 50;
  for (int i = 0; i < kCases; ++i) {
    sy.vertex_phase = 0.1 * i;
    const Built b = build(sy, 11);
    const StepFit f = fit_joint(b.w, 1, 10);
    ASSERT_TRUE(f.ok);
    const double e = f.step_rad - sy.step;
    worst = std::max(worst, std::abs(e));
    sum_sq += e * e;
  }
  // 10 ns ticks are ≈ 3e-4 rad of phase at the nearest fitted crossing, ≈ 8e-4 at the
  // farthest; the step, extrapolated across the skipped gap, is a few times that.
  EXPECT_LT(std::sqrt(sum_sq / kCases), 3e-3);
  EXPECT_LT(worst, 1e-2);
}

TEST(PaperFit, RecoversAStepWithExactTimes) {
  Synthetic sy;
  sy.step = 0.02;
  sy.vertex_phase = 0.7;
  const Built b = build(sy, 4);
  const StepFit f = fit_paper(b.w, 4);
  ASSERT_TRUE(f.ok);
  // One-sided quadratics extrapolate to the vertex: the dither's s⁴ term biases them a little.
  EXPECT_NEAR(f.step_rad, 0.02, 2e-3);
  sy.step = 0.0;
  const Built b0 = build(sy, 3);
  const StepFit f0 = fit_paper(b0.w, 3);
  ASSERT_TRUE(f0.ok);
  EXPECT_NEAR(f0.step_rad, 0.0, 2e-3);
}

TEST(PaperFit, ZeroCrossingsOnlyUsesEveryOtherLevel) {
  Synthetic sy;
  sy.step = 0.02;
  sy.vertex_phase = 0.7;
  const Built b = build(sy, 8);
  const StepFit f = fit_paper(b.w, 4, true);
  ASSERT_TRUE(f.ok);
  // Farther from the vertex, the one-sided extrapolation errs more, but stays near the step.
  EXPECT_NEAR(f.step_rad, 0.02, 0.01);
  EXPECT_FALSE(fit_paper(build(sy, 7).w, 4, true).ok);  // 7 quadrature crossings hold < 4 zeros
}

TEST(JointFit, RefusesTooFewCrossings) {
  Synthetic sy;
  const Built b = build(sy, 5);
  EXPECT_FALSE(fit_joint(b.w, 1, 10).ok);
  EXPECT_FALSE(fit_paper(b.w, 8).ok);
}

TEST(LockinModel, LearnsOmegaLAndBetaFromFresnelSteps) {
  const double k = 85155.0;
  const double lockin = deg_per_s_to_rad_per_s(0.05);
  const double beta = 0.7;
  LockinModel m(k, 1.0);
  for (int i = 0; i < 500; ++i) {
    const double vph = 0.37 * i;
    const bool minimum = i % 2 == 0;
    const double a = 2.35e9 * (1.0 + 0.05 * std::sin(i));
    const auto x = LockinModel::regressors(vph, a, minimum);
    const double quarter = minimum ? kPi / 4.0 : -kPi / 4.0;
    const double step = -kTwoPi * k * lockin * std::sqrt(kTwoPi / a) * std::sin(vph + beta + quarter);
    m.update(x, step);
  }
  EXPECT_NEAR(m.lockin_rad_per_s() / lockin, 1.0, 1e-6);
  EXPECT_NEAR(m.beta_rad(), beta, 1e-6);
}

TEST(EstimatorSettings, RejectsBadWindows) {
  EstimatorSettings s;
  s.fit = 1;
  EXPECT_NE(s.validate().find("fit"), std::string::npos);
  s = EstimatorSettings{};
  s.skip = -1;
  EXPECT_NE(s.validate().find("skip"), std::string::npos);
  s = EstimatorSettings{};
  s.paper_points = 2;
  EXPECT_NE(s.validate().find("paper-points"), std::string::npos);
  EXPECT_TRUE(EstimatorSettings{}.validate().empty());
}

TEST(LockinModel, StaysStableOverLongSessionsWithForgetting) {
  // 400 000 turnarounds (≈ 8 min at 400 Hz) of noisy steps with λ = 0.9995: the covariance
  // form of RLS diverged after ≈ 30 000 of these; the estimate must stay put.
  const double k = 85155.0;
  const double lockin = deg_per_s_to_rad_per_s(0.05);
  LockinModel m(k, 0.9995);
  std::uint64_t state = 88172645463325252ULL;
  auto uniform = [&state] {  // xorshift64: a fixed, portable sequence
    state ^= state << 13U;
    state ^= state >> 7U;
    state ^= state << 17U;
    return static_cast<double>(state >> 11U) * 0x1.0p-53;
  };
  for (int i = 0; i < 400000; ++i) {
    const double vph = kTwoPi * uniform();
    const bool minimum = i % 2 == 0;
    const double a = 2.35e9 * (1.0 + 0.1 * (uniform() - 0.5));
    const auto x = LockinModel::regressors(vph, a, minimum);
    const double quarter = minimum ? kPi / 4.0 : -kPi / 4.0;
    const double step = -kTwoPi * k * lockin * std::sqrt(kTwoPi / a) * std::sin(vph + quarter);
    m.update(x, step + 0.003 * (uniform() - 0.5) * std::sqrt(12.0));
  }
  EXPECT_NEAR(m.lockin_rad_per_s() / lockin, 1.0, 0.01);
  EXPECT_NEAR(m.beta_rad(), 0.0, 0.02);
}

TEST(JointFit, TermsPreparedOnceFitEveryWindowAsFitJointDoes) {
  // Calibration prepares a turnaround's terms for its widest window and solves every window
  // of its grid from them; each must be the compensator's own fit, bit for bit.
  for (const bool known : {true, false}) {
    Synthetic sy;
    sy.step = 0.007;
    sy.vertex_phase = 2.2;
    sy.time_quantum_s = 10e-9;
    const Built b = build(sy, 20, known);
    JointFitTerms terms;
    terms.prepare(b.w, 0, 20);
    for (int skip = 0; skip <= 4; ++skip) {
      for (int fit = 4; fit <= 16; ++fit) {
        const StepFit a = fit_joint(b.w, skip, fit);
        const StepFit t = terms.solve(skip, fit);
        ASSERT_EQ(a.ok, t.ok) << skip << " " << fit;
        EXPECT_EQ(a.step_rad, t.step_rad) << skip << " " << fit;
        EXPECT_EQ(a.vertex_phase_rad, t.vertex_phase_rad) << skip << " " << fit;
        EXPECT_EQ(a.curvature_rad_per_s2, t.curvature_rad_per_s2) << skip << " " << fit;
        EXPECT_EQ(a.phase_minimum, t.phase_minimum);
      }
    }
    // A window the prepared terms do not hold is no fit, as when the crossings are missing.
    EXPECT_FALSE(terms.solve(5, 16).ok);
    JointFitTerms far;
    far.prepare(b.w, 2, 12);
    EXPECT_FALSE(far.solve(1, 10).ok);
    EXPECT_TRUE(far.solve(2, 10).ok);
    EXPECT_EQ(far.solve(2, 10).step_rad, fit_joint(b.w, 2, 10).step_rad);
  }
}

TEST(JointFit, TheDitherShapeIsExactAcrossItsSeriesLimit) {
  // The even shape is summed as a series for |ωs| ≤ 1 and taken from cos/sin beyond: both
  // must agree with the closed forms to rounding on either side of the limit.
  for (double x = -1.5; x <= 1.5; x += 1.0 / 64.0) {
    const detail::DitherShape d = detail::dither_shape(x);
    EXPECT_NEAR(d.cos_x, std::cos(x), 4e-16) << x;
    if (std::abs(x) > 0.25) {  // the closed forms lose digits as x → 0
      EXPECT_NEAR(d.sin_over_x, std::sin(x) / x, 4e-16) << x;
      EXPECT_NEAR(d.one_minus_cos_over_x2, (1.0 - std::cos(x)) / (x * x), 1e-14) << x;
    }
  }
  EXPECT_EQ(detail::dither_shape(0.0).one_minus_cos_over_x2, 0.5);
  EXPECT_EQ(detail::dither_shape(0.0).sin_over_x, 1.0);
  EXPECT_NEAR(detail::dither_shape(1e-3).one_minus_cos_over_x2, 0.5 - 1e-6 / 24.0 + 1e-12 / 720.0, 1e-16);
}

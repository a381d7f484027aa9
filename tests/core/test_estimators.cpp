// SPDX-License-Identifier: GPL-3.0-or-later
// Estimators on synthetic turnarounds whose answer is known exactly: a sinusoidal dither
// phase ψ(s) = ψ_v + (a/ω²)(1 − cos ωs) + Ω·s (+ Δ after the vertex), sampled where it crosses
// the quadrature levels k·π/2.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>

#include "rlgc/core/compensator/estimator.hpp"
#include "rlgc/core/compensator/fresnel.hpp"
#include "rlgc/core/compensator/dither_meter.hpp"
#include "rlgc/core/compensator/lockin_model.hpp"
#include "rlgc/core/compensator/step_corrector.hpp"
#include "rlgc/core/theory.hpp"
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
  /// A second lock-in harmonic's ripple ε₂·cos(2ψ + β₂)/(2ψ̇) (rad/s, rad): what it leaves on
  /// the phase away from the vertex.
  double ripple2 = 0.0;
  double ripple2_phase = 0.0;
  /// The dither amplitude's relative change per second across the turnaround (a dither with
  /// 5 % amplitude noise per cycle changes by ≈ 20 /s): A(s) = A(0)·(1 + r·s).
  double amplitude_change_per_s = 0.0;

  [[nodiscard]] double psi(double s) const {
    const double sign = minimum ? 1.0 : -1.0;
    // −A(s)·cos ωs/ω of the dither angle, up to a constant and a line.
    const double amplitude = 1.0 + amplitude_change_per_s * s;
    const double base = vertex_phase + sign * curvature / (omega * omega) * amplitude * (1.0 - std::cos(omega * s)) +
                        linear * s + (s > 0.0 ? step : 0.0);
    if (ripple2 == 0.0) return base;
    // 1/ψ̇ softened inside the first crossing (ψ̇ ≈ √(πa) there), where the lock-in's
    // Fresnel zone, not its ripple, shapes the phase.
    const double rate = sign * curvature / omega * std::sin(omega * s) + linear;
    const double soft = kPi * curvature;
    return base + ripple2 * std::cos(2.0 * base + ripple2_phase) * rate / (2.0 * (rate * rate + soft));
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

/// A turnaround's window from each side's crossings, nearest first.
Built assemble(const std::vector<Crossing>& before_nearest_first, std::vector<Crossing> after, double omega) {
  Built b;
  b.before.assign(before_nearest_first.rbegin(), before_nearest_first.rend());
  b.after = std::move(after);
  b.w.phase_step_rad = kPi / 2.0;
  b.w.t_ref_s = 0.5 * (b.before.back().time_s + b.after.front().time_s);
  b.w.phase_ref_rad = 0.0;
  b.w.dither_omega_rad_per_s = omega;
  b.w.before = b.before;
  b.w.after = b.after;
  return b;
}

Built build(const Synthetic& sy, int per_side, bool known_dither_freq = true) {
  return assemble(crossings(sy, -1, per_side), crossings(sy, +1, per_side), known_dither_freq ? sy.omega : 0.0);
}

}  // namespace

TEST(JointFit, FitsASecondHarmonicsRippleWhenAsked) {
  // The ripple alternates from crossing to crossing at quarter levels, which the first
  // harmonic's ripple terms cannot take: unfitted, it biases the step.
  double worst_plain = 0.0;
  double worst_fitted = 0.0;
  for (const double phase : {0.0, 1.0, 2.0, 3.0, 4.0, 5.0}) {
    for (const bool minimum : {true, false}) {
      Synthetic sy;
      sy.minimum = minimum;
      sy.step = 0.01;
      sy.ripple2 = 140.0;  // 2πK·Ω_L·h₂ for 28 cm, 0.05 deg/s, h₂ = 0.3
      sy.ripple2_phase = phase;
      const Built b = build(sy, 12);
      const StepFit plain = fit_joint(b.w, 1, 10);
      const StepFit fitted = fit_joint(b.w, 1, 10, true);
      ASSERT_TRUE(plain.ok && fitted.ok);
      worst_plain = std::max(worst_plain, std::abs(plain.step_rad - sy.step));
      worst_fitted = std::max(worst_fitted, std::abs(fitted.step_rad - sy.step));
    }
  }
  RecordProperty("worst_plain_rad", std::to_string(worst_plain));
  RecordProperty("worst_fitted_rad", std::to_string(worst_fitted));
  EXPECT_LT(worst_fitted, 0.1 * worst_plain);
  EXPECT_LT(worst_fitted, 2e-4);  // 0.09 mrad against 2.2 (the softened vertex is not quite the fitted form)
}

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

TEST(JointFit, FollowsADitherWhoseAmplitudeChanges) {
  // A(s)·cos ωs with A changing by A'·s adds A'·s·cos ωs, odd like the step. The joint fit's
  // odd term s³ took it only to third order, and its s⁵ part biased the step by ≈ 1e-4 rad at
  // 20 /s over the default window (0, 12), 2-4x a time tagger's fit noise; the term
  // 2·s·D(s) takes it exactly.
  for (const double vph : {0.1, 0.9, 2.0, 4.4}) {
    for (const bool minimum : {true, false}) {
      for (const double change : {-20.0, 20.0}) {
        Synthetic sy;
        sy.vertex_phase = vph;
        sy.minimum = minimum;
        sy.amplitude_change_per_s = change;
        const Built b = build(sy, 13);
        const StepFit f = fit_joint(b.w, 0, 12);
        ASSERT_TRUE(f.ok);
        EXPECT_NEAR(f.step_rad, 0.0, 5e-6) << vph << " " << minimum << " " << change;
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

namespace {

/// A turnaround through the lock-in's first-order response, integrated: ψ = ψ₀ + φ with ψ₀
/// the sinusoidal dither's phase and φ(s) = −ε∫ sin(ψ₀ + β) ds' from far before the vertex,
/// on a grid fine enough that linear interpolation is exact to ≈ 1e-10 rad.
struct LockinTurnaround {
  Synthetic dither;
  double epsilon_rad_per_s = 467.0;  // 2πK·Ω_L for 28 cm at 0.05 deg/s
  double beta_rad = 0.0;
  static constexpr double kSpan_s = 2.4e-4;  // ±; beyond the 12th crossing a side
  static constexpr double kGrid_s = 1e-9;
  std::vector<double> phi;

  void integrate() {
    const auto n = static_cast<std::size_t>(2.0 * kSpan_s / kGrid_s) + 1;
    phi.assign(n, 0.0);
    auto rate = [&](double s) { return -epsilon_rad_per_s * std::sin(dither.psi(s) + beta_rad); };
    double previous = rate(-kSpan_s);
    for (std::size_t i = 1; i < n; ++i) {
      const double s0 = -kSpan_s + static_cast<double>(i - 1) * kGrid_s;
      const double mid = rate(s0 + 0.5 * kGrid_s);
      const double next = rate(s0 + kGrid_s);
      phi[i] = phi[i - 1] + kGrid_s / 6.0 * (previous + 4.0 * mid + next);  // Simpson
      previous = next;
    }
  }
  [[nodiscard]] double lockin(double s) const {
    const double x = (s + kSpan_s) / kGrid_s;
    const auto i = std::min(static_cast<std::size_t>(x), phi.size() - 2);
    const double f = x - static_cast<double>(i);
    return phi[i] + f * (phi[i + 1] - phi[i]);
  }
  [[nodiscard]] double psi(double s) const { return dither.psi(s) + lockin(s); }
  /// The asymptotic ripple ε·[cos(ψ+β)/ψ̇ + sin(ψ+β)·ψ̈/ψ̇³] far from the vertex.
  [[nodiscard]] double ripple(double s) const {
    const double w = dither.omega;
    const double a = dither.curvature;
    const double rate = a / w * std::sin(w * s);
    const double accel = a * std::cos(w * s);
    const double p = dither.psi(s) + beta_rad;
    return epsilon_rad_per_s * (std::cos(p) / rate + std::sin(p) * accel / (rate * rate * rate));
  }
  /// The whole step: the level after the turnaround less the level before, each the
  /// response far out less its ripple there.
  [[nodiscard]] double step() const {
    const double far = 0.98 * kSpan_s;
    return (lockin(far) - ripple(far)) - (lockin(-far) - ripple(-far));
  }
};

/// Crossings of the levels k·π/2 of a phase increasing away from the vertex on both sides.
Built build_lockin(const LockinTurnaround& t, int per_side) {
  auto side = [&](int sign) {
    std::vector<Crossing> out;
    const double q = kPi / 2.0;
    double s_prev = sign * 1e-12;
    auto k = static_cast<std::int64_t>(std::floor(t.psi(s_prev) / q)) + 1;
    for (int n = 0; n < per_side; ++n, ++k) {
      const double level = static_cast<double>(k) * q;
      double lo = 1e-12;
      double hi = LockinTurnaround::kSpan_s;
      for (int it = 0; it < 100; ++it) {
        const double mid = 0.5 * (lo + hi);
        (t.psi(sign * mid) < level ? lo : hi) = mid;
      }
      out.push_back(Crossing{sign * 0.5 * (lo + hi), k});
    }
    return out;
  };
  return assemble(side(-1), side(+1), t.dither.omega);
}

}  // namespace

TEST(JointFit, MeasuresTheWholeLockinStepThroughTheFresnelZone) {
  // The crossings nearest the vertex lie in the lock-in's Fresnel zone, where its asymptotic
  // ripple (the first two terms of an integration by parts) is several per cent wrong; the
  // fit's ripple terms there are the exact first-order response. Over vertex phases and β, a
  // fit of skip 1, fit 10 then measures the whole step to 0.09 % of its amplitude RMS, worst
  // 0.25 % (with the asymptotic ripple alone: 4.3 % RMS, worst 8.1 %).
  double worst = 0.0;
  double sum_sq = 0.0;
  int cases = 0;
  const double amplitude = 467.0 * std::sqrt(kTwoPi / 2.35e9);
  for (const double vertex : {0.0, 0.8, 1.6, 2.4, 3.2, 4.0, 4.8, 5.6}) {
    for (const double beta : {0.0, 1.3, 2.9}) {
      LockinTurnaround t;
      t.dither.vertex_phase = vertex;
      t.beta_rad = beta;
      t.integrate();
      const Built b = build_lockin(t, 12);
      const StepFit f = fit_joint(b.w, 1, 10);
      ASSERT_TRUE(f.ok);
      const double e = (f.step_rad - t.step()) / amplitude;
      worst = std::max(worst, std::abs(e));
      sum_sq += e * e;
      ++cases;
    }
  }
  RecordProperty("rms_over_amplitude", std::to_string(std::sqrt(sum_sq / cases)));
  RecordProperty("worst_over_amplitude", std::to_string(worst));
  EXPECT_LT(std::sqrt(sum_sq / cases), 3e-3);
  EXPECT_LT(worst, 6e-3);
}

TEST(Fresnel, MatchesTheIntegralsToRounding) {
  // C(x), S(x) from mpmath at 30 digits: inside the table, either side of its end (8), far
  // beyond it on the asymptotic series, and negative x (odd).
  struct Value {
    double x, c, s;
  };
  for (const Value& v : {Value{0.3, 0.2994009760520472, 0.014116998006576584},
                         Value{1.0, 0.77989340037682283, 0.43825914739035477},
                         Value{2.5, 0.45741300964177705, 0.61918175581959294},
                         Value{3.3, 0.40569440370625847, 0.51928608498206308},
                         Value{5.0, 0.56363118870401223, 0.49919138191711689},
                         Value{7.99, 0.48990702618650818, 0.46146373697455203},
                         Value{8.01, 0.50969713855789461, 0.46146476440257279},
                         Value{12.3, 0.47673643299215079, 0.4886639231669361},
                         Value{30.7, 0.49278701478311215, 0.50744825521091336},
                         Value{-1.7, -0.32382687600390026, -0.54919594032156854}}) {
    const std::complex<double> f = fresnel(v.x);
    EXPECT_NEAR(f.real(), v.c, 2e-15) << v.x;
    EXPECT_NEAR(f.imag(), v.s, 2e-15) << v.x;
  }
  EXPECT_EQ(fresnel(0.0), std::complex<double>(0.0, 0.0));
}

TEST(Fresnel, TheTailIsTheIntegralLessItsTwoAsymptoticTerms) {
  // Δg + iΔf = ((1+i)/2 − F(x))·exp(−iπx²/2) − (1/(π²x³) + i/(πx)), interpolated: checked
  // against the integral itself across the tail's range, both signs of x.
  double worst = 0.0;
  double worst_phasor = 0.0;
  for (double ax = kFresnelTailMin; ax < kFresnelTableMax; ax += 0.0137) {
    for (const double x : {ax, -ax}) {
      const FresnelTail t = fresnel_tail(x);
      const std::complex<double> e = std::polar(1.0, 0.5 * kPi * x * x);
      const std::complex<double> gf = (std::complex<double>(0.5, 0.5) - fresnel(ax)) * std::conj(e);
      worst = std::max({worst, std::abs(t.dg - (gf.real() - 1.0 / (kPi * kPi * ax * ax * ax))),
                        std::abs(t.df - (gf.imag() - 1.0 / (kPi * ax)))});
      worst_phasor = std::max(worst_phasor, std::abs(t.phasor - e));
    }
  }
  RecordProperty("worst", std::to_string(worst * 1e12) + "e-12");
  EXPECT_LT(worst, 1e-9);  // of Δ ≈ 0.1 at x = 1, 3e-6 at x = 8
  EXPECT_LT(worst_phasor, 1e-13);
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
    const auto x = m.regressors(vph, a, minimum);
    const double quarter = minimum ? kPi / 4.0 : -kPi / 4.0;
    const double step = -kTwoPi * k * lockin * std::sqrt(kTwoPi / a) * std::sin(vph + beta + quarter);
    m.update(x, step);
  }
  EXPECT_NEAR(m.lockin_rad_per_s() / lockin, 1.0, 1e-6);
  EXPECT_NEAR(m.beta_rad(), beta, 1e-6);
}

TEST(LockinModel, HasLearnedOnlyOnceItsPredictingFilterSolvedFromData) {
  // The default bank's predicting filter has six unknowns: a few turnarounds in, it cannot
  // solve for them, and its constants are still the zeros it starts from (β then reads −π),
  // which a summary must not report as a measured Ω_L of 0.
  const double k = 85155.0;
  const double lockin = deg_per_s_to_rad_per_s(0.05);
  const double a = 2.35e9;
  LockinModel m(k, 0.9995, LockinModelShape{3, true});
  auto learn = [&](int turnarounds) {
    for (int i = 0; i < turnarounds; ++i) {
      const double vph = 0.37 * i;
      const bool minimum = i % 2 == 0;
      const double quarter = minimum ? kPi / 4.0 : -kPi / 4.0;
      m.update(m.regressors(vph, a, minimum), -kTwoPi * k * lockin * std::sqrt(kTwoPi / a) * std::sin(vph + quarter));
    }
  };
  EXPECT_FALSE(m.learned());
  learn(4);
  EXPECT_EQ(m.samples(), 4U);
  EXPECT_FALSE(m.learned());
  EXPECT_EQ(m.lockin_rad_per_s(), 0.0);  // what was reported as "learned" before
  learn(60);
  EXPECT_TRUE(m.learned());
  EXPECT_NEAR(m.lockin_rad_per_s() / lockin, 1.0, 1e-3);
  // A warm start's prior is not a measurement either, until the filters solve again.
  m.warm_start(lockin, 0.0, 100.0, a);
  EXPECT_FALSE(m.learned());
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
    const auto x = m.regressors(vph, a, minimum);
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

namespace {

/// Vertex phases, curvatures and directions of a stream of turnarounds (a fixed, portable
/// sequence).
struct TurnaroundStream {
  std::uint64_t state = 0x9E3779B97F4A7C15ULL;
  double uniform() {
    state ^= state << 13U;
    state ^= state >> 7U;
    state ^= state << 17U;
    return static_cast<double>(state >> 11U) * 0x1.0p-53;
  }
  double normal() {  // Box–Muller
    const double u1 = std::max(uniform(), 1e-300);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * uniform());
  }
};

/// The first-order step of harmonic n (curvature n·a) with relative amplitude h and phase b.
double harmonic_step(double k, double lockin, int n, double h, double b, double vph, double a, bool minimum) {
  return fresnel_turnaround_step_rad(k, lockin * h, b, n * vph, n * a, minimum);
}

/// A joint fit's result at a turnaround: its vertex, curvature, polarity, step and the step's
/// variance as the fit claims it.
StepFit fitted_step(double vph, double a, bool minimum, double step_rad, double claimed_var_rad2) {
  StepFit f;
  f.ok = true;
  f.vertex_phase_rad = vph;
  f.curvature_rad_per_s2 = a;
  f.phase_minimum = minimum;
  f.step_rad = step_rad;
  f.step_var_rad2 = claimed_var_rad2;
  return f;
}

}  // namespace

TEST(LockinModel, LearnsHarmonicsFromTheirSteps) {
  const double k = 85155.0;
  const double lockin = deg_per_s_to_rad_per_s(0.05);
  LockinModel m(k, 1.0, LockinModelShape{3, false});
  TurnaroundStream r;
  for (int i = 0; i < 2000; ++i) {
    const double vph = kTwoPi * r.uniform();
    const bool minimum = i % 2 == 0;
    const double a = 2.35e9 * (1.0 + 0.1 * (r.uniform() - 0.5));
    const double step = harmonic_step(k, lockin, 1, 1.0, 0.4, vph, a, minimum) +
                        harmonic_step(k, lockin, 2, 0.3, 0.7, vph, a, minimum) +
                        harmonic_step(k, lockin, 3, 0.15, 1.9, vph, a, minimum);
    const auto x = m.regressors(vph, a, minimum);
    if (i > 100) {
      EXPECT_NEAR(m.predict(x), step, 1e-9);
    }
    m.update(x, step);
  }
  EXPECT_NEAR(m.lockin_rad_per_s() / lockin, 1.0, 1e-9);
  EXPECT_NEAR(m.beta_rad(), 0.4, 1e-9);
  EXPECT_NEAR(m.harmonic_relative(2), 0.3, 1e-9);
  EXPECT_NEAR(m.harmonic_relative(3), 0.15, 1e-9);
  EXPECT_EQ(m.harmonics_in_use(), 3);
}

namespace {

/// K of the 28 cm triangle (fringes per rad).
constexpr double kTrackedK = 85155.0;

/// Out-of-sample prediction error RMS of a model against the true steps, from turnaround
/// `from` on; the model's memory, trend and harmonics at the end.
struct Tracked {
  double rms = 0.0;
  double memory = 0.0;
  bool trend = false;
  int harmonics = 0;
};
/// The model learns from steps(i, vertex phase, curvature, minimum, stream) = {what it
/// learns from, the true step} at uniformly random vertex phases (28 cm, Ω_L 0.05 deg/s).
template <typename Steps>
Tracked track_steps(LockinModelShape shape, int turnarounds, int from, Steps steps) {
  LockinModel m(kTrackedK, 0.9995, shape);
  TurnaroundStream r;
  double sq = 0.0;
  int n = 0;
  for (int i = 0; i < turnarounds; ++i) {
    const double vph = kTwoPi * r.uniform();
    const bool minimum = i % 2 == 0;
    const double a = 2.35e9;
    const auto x = m.regressors(vph, a, minimum);
    const auto [learned, truth] = steps(i, vph, a, minimum, r);
    if (i >= from) {
      sq += std::pow(m.predict(x) - truth, 2);
      ++n;
    }
    m.update(x, learned);
  }
  return {std::sqrt(sq / n), m.memory_turnarounds(), m.tracking_trend(), m.harmonics_in_use()};
}

/// First-order steps whose β follows beta(i), learned with white noise.
template <typename Beta>
Tracked track(LockinModelShape shape, Beta beta, int turnarounds, int from, double noise_rad) {
  const double lockin = deg_per_s_to_rad_per_s(0.05);
  return track_steps(shape, turnarounds, from, [&](int i, double vph, double a, bool minimum, TurnaroundStream& r) {
    const double truth = fresnel_turnaround_step_rad(kTrackedK, lockin, beta(i), vph, a, minimum);
    return std::pair{truth + noise_rad * r.normal(), truth};
  });
}

}  // namespace

namespace {

/// A filter that solves at every turnaround against the batch weighted least squares of the
/// same steps (weights λ^age): over 300 memories its sums are scaled back twice (the weight of
/// a new turnaround grows 1/λ each; at 1e64 they are scaled back), and a trend filter's
/// origin moves on at each solve. (A filter that solves less often predicts from its last
/// solve; its first solves are skipped until the unknowns are well posed, which shifts when
/// the later ones fall, so only solving at every turnaround compares at a known solve. The
/// same data through the code before the deferred origin gave the same θ to 9 digits at every
/// cadence, checked when it changed.)
template <int N, bool Trend>
void filter_equals_batch(double memory_turnarounds) {
  constexpr int solve_every = 1;
  const int turnarounds = static_cast<int>(300.0 * memory_turnarounds);
  const double lambda = 1.0 - 1.0 / memory_turnarounds;
  LockinFilter<N, Trend> f(lambda, solve_every);
  constexpr int kState = LockinFilter<N, Trend>::kState;
  std::mt19937_64 rng(N + (Trend ? 100 : 0));
  std::normal_distribution<double> normal;
  Eigen::Matrix<double, kState, kState> info = Eigen::Matrix<double, kState, kState>::Zero();
  Eigen::Matrix<double, kState, 1> moment = Eigen::Matrix<double, kState, 1>::Zero();
  std::vector<LockinRegressors> xs;
  std::vector<double> ys;
  for (int t = 0; t < turnarounds; ++t) {
    LockinRegressors x(kMaxLockinUnknowns);
    for (int i = 0; i < kMaxLockinUnknowns; ++i) x(i) = normal(rng);
    double y = 0.0;
    for (int i = 0; i < N; ++i) y += x(i) * (0.5 + 0.1 * i + (Trend ? 1e-3 * t : 0.0));
    y += 0.01 * normal(rng);
    f.update(x, y);
    xs.push_back(x);
    ys.push_back(y);
  }
  // Batch: the level at the last turnaround (and the trend), each turnaround weighted by λ^age.
  for (int t = 0; t < turnarounds; ++t) {
    const double age = turnarounds - 1 - t;
    const double w = std::pow(lambda, age);
    Eigen::Matrix<double, kState, 1> row;
    row.template head<N>() = xs[static_cast<std::size_t>(t)].template head<N>();
    if constexpr (Trend) row.template tail<N>() = -age * xs[static_cast<std::size_t>(t)].template head<N>();
    info += w * row * row.transpose();
    moment += w * ys[static_cast<std::size_t>(t)] * row;
  }
  const Eigen::Matrix<double, kState, 1> batch = info.ldlt().solve(moment);
  Eigen::Matrix<double, N, 1> next = batch.template head<N>();
  if constexpr (Trend) next += batch.template tail<N>();
  const LockinRegressors got = f.theta();
  ASSERT_EQ(got.size(), N);
  for (int i = 0; i < N; ++i) EXPECT_NEAR(got(i), next(i), 1e-9 * next.norm()) << "unknown " << i;
}

}  // namespace

TEST(LockinFilter, EqualsTheBatchWeightedLeastSquaresOverManyMemories) {
  filter_equals_batch<6, false>(16.0);
  filter_equals_batch<2, false>(16.0);
  filter_equals_batch<2, true>(16.0);
  filter_equals_batch<2, true>(32.0);
  filter_equals_batch<6, true>(125.0);
}

TEST(LockinModel, ABankFollowsARampThatOneMemoryLags) {
  // β moving 1 rad/s (1.25 mrad per turnaround at 800 per second), fits 3 mrad noisy (a
  // 100 MHz joint fit): one memory of 2000 turnarounds lags by radians, the bank does not.
  const auto ramp = [](int i) { return 1.25e-3 * i; };
  const Tracked fixed = track(LockinModelShape{1, false}, ramp, 12000, 4000, 3e-3);
  const Tracked bank = track(LockinModelShape{3, true}, ramp, 12000, 4000, 3e-3);
  RecordProperty("fixed_rms_mrad", std::to_string(fixed.rms * 1e3));
  RecordProperty("bank_rms_mrad", std::to_string(bank.rms * 1e3));
  EXPECT_LT(bank.rms, 0.15 * fixed.rms);
  // Against 17 mrad RMS steps, the bank's prediction errs by well under a fifth of a fit's noise.
  EXPECT_LT(bank.rms, 0.8e-3);
  EXPECT_LT(bank.memory, 600.0);
}

namespace {
/// β of a steady gyro, for track().
double steady(int /*turnaround*/) { return 0.4; }
}  // namespace

TEST(LockinModel, ABankOnASteadyGyroKeepsTheLongestFirstOrderMemory) {
  const Tracked fixed = track(LockinModelShape{1, false}, steady, 20000, 8000, 3e-3);
  const Tracked bank = track(LockinModelShape{3, true}, steady, 20000, 8000, 3e-3);
  EXPECT_NEAR(bank.memory, 2000.0, 1e-6);
  EXPECT_FALSE(bank.trend);
  EXPECT_EQ(bank.harmonics, 1);
  // As good as the single long memory (to the noise of the comparison).
  EXPECT_LT(bank.rms, 1.1 * fixed.rms);
}

TEST(LockinModel, ABankOnASteadyGyroPredictsWithItsLongestMemoryEarly) {
  // A young filter re-solves after 1/32 of the turnarounds it has learned. When the longest
  // memory re-solved only every 32 turnarounds from the start, its stale first predictions
  // weighed on its score for thousands of turnarounds, and the bank predicted with memories of
  // 31–500 for its first ≈ 2500 (the virtual gyro's): here, 125 at turnaround 1000.
  const Tracked fixed = track(LockinModelShape{1, false}, steady, 1000, 300, 3e-3);
  const Tracked bank = track(LockinModelShape{3, true}, steady, 1000, 300, 3e-3);
  EXPECT_NEAR(bank.memory, 2000.0, 1e-6);
  EXPECT_FALSE(bank.trend);
  EXPECT_LT(bank.rms, 1.2 * fixed.rms);
}

namespace {

/// A bank's out-of-sample prediction error against first-order truth when the steps it
/// learns from also carry `harmonic_rel` of a second harmonic; the harmonics it ends with.
Tracked learn_with_second_harmonic(LockinModelShape shape, double harmonic_rel, bool harmonic_is_real) {
  const double lockin = deg_per_s_to_rad_per_s(0.05);
  constexpr double kNoise_rad = 5e-5;  // a time tagger's fits
  return track_steps(shape, 12000, 4000, [&](int, double vph, double a, bool minimum, TurnaroundStream& r) {
    const double first = fresnel_turnaround_step_rad(kTrackedK, lockin, 0.0, vph, a, minimum);
    const double second = harmonic_step(kTrackedK, lockin, 2, harmonic_rel, 0.7, vph, a, minimum);
    return std::pair{first + second + kNoise_rad * r.normal(), harmonic_is_real ? first + second : first};
  });
}

}  // namespace

TEST(LockinModel, ABankDoesNotTakeTheFitsSecondOrderBiasForAHarmonic) {
  // The joint fits' second-order bias carries a second harmonic of the vertex phase that a
  // harmonic filter learns as h₂ ≈ 0.56·ε/√(π·a) (0.003 here, as on the virtual 1 ps tagger),
  // and that the true steps do not have. Scored against those fits, the bank chose it and
  // predicted the bias: 1.5× the walk of the first-order filter on the tagger.
  const double bias_rel = 0.56 * kTwoPi * 85155.0 * deg_per_s_to_rad_per_s(0.05) / std::sqrt(kPi * 2.35e9);
  const Tracked first = learn_with_second_harmonic(LockinModelShape{1, false}, bias_rel, false);
  const Tracked bank = learn_with_second_harmonic(LockinModelShape{3, true}, bias_rel, false);
  EXPECT_EQ(bank.harmonics, 1);
  EXPECT_LT(bank.rms, 1.1 * first.rms);
  // A real harmonic well above that floor is still learned and predicted.
  const Tracked real = learn_with_second_harmonic(LockinModelShape{3, true}, 0.05, true);
  const Tracked real_first = learn_with_second_harmonic(LockinModelShape{1, false}, 0.05, true);
  EXPECT_EQ(real.harmonics, 3);
  EXPECT_LT(real.rms, 0.2 * real_first.rms);
}

TEST(LockinModel, AHarmonicCountsOnlyAboveTheFitsSecondOrderBias) {
  // θ₁ = 466 rad/s (Ω_L 0.05 deg/s at 28 cm), √(2π/a) = 5.17e-5 s: δ = 0.0241 rad, and the
  // floor is δ²/(2π) = 9.3e-5 rad of harmonic step amplitude.
  const double zone_s = std::sqrt(kTwoPi / 2.35e9);
  LockinRegressors theta = LockinRegressors::Zero(6);
  theta(0) = -466.0;
  EXPECT_FALSE(LockinModel::harmonics_resolved(theta, zone_s));
  // h₂ = 0.003 (the bias): amplitude 466·0.003·zone/√2 = 5.1e-5 rad, below.
  theta(2) = -466.0 * 0.003;
  EXPECT_FALSE(LockinModel::harmonics_resolved(theta, zone_s));
  // h₂ = 0.01: 1.7e-4 rad, above.
  theta(2) = -466.0 * 0.01;
  EXPECT_TRUE(LockinModel::harmonics_resolved(theta, zone_s));
  // A third harmonic of 0.01 alone: 466·0.01·zone/√3 = 1.4e-4 rad, above.
  theta(2) = 0.0;
  theta(5) = 466.0 * 0.01;
  EXPECT_TRUE(LockinModel::harmonics_resolved(theta, zone_s));
  // A first-order filter has nothing to resolve.
  EXPECT_TRUE(LockinModel::harmonics_resolved(theta.head(2), zone_s));
}

TEST(StepCorrector, AppliesAConsistentModelAlone) {
  // Fits whose variance is what they say: the model's prediction is applied alone.
  const double k = 85155.0;
  const double lockin = deg_per_s_to_rad_per_s(0.05);
  EstimatorSettings s;
  StepCorrector c(k, s, std::nullopt);
  TurnaroundStream r;
  int consistent = 0;
  for (int i = 0; i < 3000; ++i) {
    const double vph = kTwoPi * r.uniform();
    const double a = 2.35e9;
    const bool minimum = i % 2 == 0;
    const double step = fresnel_turnaround_step_rad(k, lockin, 0.4, vph, a, minimum) + 3e-3 * r.normal();
    const StepCorrection out = c.correct(fitted_step(vph, a, minimum, step, 9e-6));
    if (i >= 1000) {
      consistent += out.health == ModelHealth::consistent ? 1 : 0;
      if (out.health == ModelHealth::consistent) {
        EXPECT_EQ(out.model_weight, 1.0);
      }
    }
  }
  EXPECT_GT(consistent, 1950);
}

TEST(StepCorrector, TrustsASteadyModelOverFitsNoisierThanTheyClaim) {
  // A dither shaken by a white force (the independent simulator, validation/) leaves the joint
  // fits a misfit their residuals do not show: fits 3.5× noisier than they claim, 3.7× the
  // steps' own size, against a model that predicts the steps well. With 800 turnarounds in
  // its memory the fits' slope on the predictions then scatters by ±0.13, so a check that took
  // the fits' word blended them in whenever it strayed past 0.2 (14 % of turnarounds), and
  // the applied steps erred more than no correction. Measured against the model the fits
  // follow, their real noise scales what the check expects of them.
  const double k = 85155.0;
  const double lockin = deg_per_s_to_rad_per_s(0.05);
  StepCorrector c(k, EstimatorSettings{}, std::nullopt);
  TurnaroundStream r;
  constexpr double kRealNoise_rad = 0.065;
  constexpr double kClaimedNoise_rad = kRealNoise_rad / 3.5;
  double applied_sq = 0.0;
  double none_sq = 0.0;
  int blended = 0;
  int n = 0;
  for (int i = 0; i < 12000; ++i) {
    const double vph = kTwoPi * r.uniform();
    const double a = 2.35e9;
    const bool minimum = i % 2 == 0;
    const double truth = fresnel_turnaround_step_rad(k, lockin, 0.4, vph, a, minimum);
    const double step = truth + kRealNoise_rad * r.normal();
    const StepCorrection out = c.correct(fitted_step(vph, a, minimum, step, kClaimedNoise_rad * kClaimedNoise_rad));
    if (i < 2000) continue;
    applied_sq += std::pow(out.applied_step_rad - truth, 2);
    none_sq += truth * truth;
    blended += out.health == ModelHealth::blended || out.health == ModelHealth::fallback ? 1 : 0;
    ++n;
  }
  const double applied = std::sqrt(applied_sq / n);
  const double none = std::sqrt(none_sq / n);
  RecordProperty("applied_over_none", std::to_string(applied / none));
  RecordProperty("blended", blended);
  // Taking the fits' word: blended at 10.9 % of turnarounds, applied 1.14× no correction.
  // Their honesty measured and the slope's tolerance widened: none blended, 0.079×.
  EXPECT_LT(blended, n / 20);
  EXPECT_LT(applied, 0.25 * none);
}

namespace {

/// RMS errors (applied, fit, none) against the true steps, and the health counts, when β
/// jumps at random every turnaround (nothing can learn it) and the fits have noise `noise`.
struct Unlearnable {
  double applied = 0.0;
  double fit = 0.0;
  double none = 0.0;
  int blended = 0;
  int fallback = 0;
};
Unlearnable unlearnable(double noise_rad) {
  const double k = 85155.0;
  const double lockin = deg_per_s_to_rad_per_s(0.05);
  StepCorrector c(k, EstimatorSettings{}, std::nullopt);
  TurnaroundStream r;
  Unlearnable u;
  int n = 0;
  for (int i = 0; i < 6000; ++i) {
    const double vph = kTwoPi * r.uniform();
    const double a = 2.35e9;
    const bool minimum = i % 2 == 0;
    const double truth = fresnel_turnaround_step_rad(k, lockin, kTwoPi * r.uniform(), vph, a, minimum);
    const StepFit f = fitted_step(vph, a, minimum, truth + noise_rad * r.normal(), noise_rad * noise_rad);
    const StepCorrection out = c.correct(f);
    if (i < 2000) continue;
    u.applied += std::pow(out.applied_step_rad - truth, 2);
    u.fit += std::pow(f.step_rad - truth, 2);
    u.none += truth * truth;
    u.blended += out.health == ModelHealth::blended ? 1 : 0;
    u.fallback += out.health == ModelHealth::fallback ? 1 : 0;
    ++n;
  }
  u.applied = std::sqrt(u.applied / n);
  u.fit = std::sqrt(u.fit / n);
  u.none = std::sqrt(u.none / n);
  return u;
}

}  // namespace

TEST(StepCorrector, StepsBackToTheFitWhenTheModelCannotLearn) {
  // Good fits (3 mrad against 17 mrad steps): the model is worse than the fits, so the fits
  // carry the correction; never worse than the fit alone by more than 10 %.
  const Unlearnable u = unlearnable(3e-3);
  RecordProperty("applied_over_fit", std::to_string(u.applied / u.fit));
  EXPECT_GT(u.blended + u.fallback, 3900);
  EXPECT_LT(u.applied, 1.1 * u.fit);
}

TEST(StepCorrector, FallsBackTowardNoCorrectionWhenTheFitsAreNoise) {
  // Fits noisier than the steps (a coarse clock) and no model: the model's prediction (≈ 0,
  // i.e. no correction) and the shrunk fit are about as good, so the check moves between
  // them; together they beat both the fit and no correction.
  const Unlearnable u = unlearnable(30e-3);
  RecordProperty("applied_over_none", std::to_string(u.applied / u.none));
  EXPECT_GT(u.fallback, 1000);
  EXPECT_LT(u.applied, u.none);
  EXPECT_LT(u.applied, u.fit);
}

TEST(DitherMeter, MeasuresFrequencyAndPeakRateFromTurnarounds) {
  const double k = 85155.0;
  DitherMeter m(400.0, k);
  const double f = 413.0;
  const double peak = deg_per_s_to_rad_per_s(97.0);
  const double a = kTwoPi * k * peak * kTwoPi * f;
  for (int i = 0; i < 10; ++i) m.on_turnaround(i * 0.5 / f, a);
  EXPECT_FALSE(m.freq_hz());  // too few intervals yet
  EXPECT_EQ(m.fit_freq_hz(), 400.0);
  for (int i = 10; i < 100; ++i) {
    if (i == 50) continue;  // a turnaround lost: its double interval is not averaged
    m.on_turnaround(i * 0.5 / f, a);
  }
  ASSERT_TRUE(m.freq_hz());
  EXPECT_NEAR(*m.freq_hz(), f, 1e-9);
  EXPECT_NEAR(*m.peak_rate_rad_per_s() / peak, 1.0, 1e-12);
  m.on_reset();
  m.on_turnaround(1000.0, a);  // far after the reset: no interval
  EXPECT_NEAR(*m.freq_hz(), f, 1e-9);
}

TEST(DitherMeter, TheRecentFrequencyFollowsAResonanceThatMovesWhereTheMeanLags) {
  // 400 Hz rising linearly by 0.5 Hz/s for 4 s (a gyro warming): the mean since the start
  // reads the middle of the run, the last 256 half cycles its end.
  DitherMeter m(400.0, 85155.0);
  const auto cycles = [](double t) { return 400.0 * t + 0.25 * t * t; };
  double t = 0.0;
  for (int k = 0; t < 4.0; ++k) {
    // The turnaround k where cycles(t) = k/2, by Newton from the last.
    for (int i = 0; i < 4; ++i) t -= (cycles(t) - 0.5 * k) / (400.0 + 0.5 * t);
    m.on_turnaround(t, 1.0);
  }
  ASSERT_TRUE(m.freq_hz() && m.recent_freq_hz());
  EXPECT_NEAR(*m.freq_hz(), 401.0, 2e-3);
  // The last 256 half cycles span 0.32 s, centred 0.16 s before the end.
  EXPECT_NEAR(*m.recent_freq_hz(), 400.0 + 0.5 * (t - 0.16), 2e-3);
  // Too few intervals: neither.
  DitherMeter young(400.0, 85155.0);
  for (int i = 0; i < 10; ++i) young.on_turnaround(i * 0.5 / 400.0, 1.0);
  EXPECT_FALSE(young.recent_freq_hz());
}

TEST(DitherMeter, NamesTheDitherOfTurnaroundsFarFromTheNominal) {
  // Told 400 Hz, the gyro dithers at 97 Hz: no interval matches, nothing is measured, and
  // the median of all intervals names the dither (a lost turnaround and a sliver move it not).
  DitherMeter m(400.0, 85155.0);
  const double f = 97.0;
  double t = 0.0;
  for (int i = 0; i < 200; ++i) {
    t += (i == 70 ? 2.0 : 1.0) * 0.5 / f;
    m.on_turnaround(t, 1.0);
    if (i == 120) {
      t += 1e-5;  // a chattering turnaround's sliver of an interval
      m.on_turnaround(t, 1.0);
    }
  }
  EXPECT_FALSE(m.freq_hz());
  ASSERT_TRUE(m.off_nominal_freq_hz());
  EXPECT_NEAR(*m.off_nominal_freq_hz(), f, 1e-9);
  // Near the nominal the frequency is measured, and nothing is off it.
  DitherMeter near(100.0, 85155.0);
  for (int i = 0; i < 200; ++i) near.on_turnaround(i * 0.5 / f, 1.0);
  EXPECT_TRUE(near.freq_hz());
  EXPECT_FALSE(near.off_nominal_freq_hz());
  // Too few intervals for either.
  DitherMeter young(400.0, 85155.0);
  for (int i = 0; i < 10; ++i) young.on_turnaround(i * 0.5 / f, 1.0);
  EXPECT_FALSE(young.off_nominal_freq_hz());
}

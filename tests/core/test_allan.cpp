// SPDX-License-Identifier: GPL-3.0-or-later
// Allan deviation against the NBS14 reference set (methods.md §7) and noise-term fits.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "rlgc/core/analysis/allan.hpp"

using namespace rlgc;

namespace {

/// NBS14: n0 = 1234567890, n_{i+1} = 16807·n_i mod 2147483647, y = n/2147483647, for
/// i = 0 … 999 (n0 itself is the first value; without it the published values are off by 4e-4).
std::vector<double> nbs14() {
  std::vector<double> y;
  std::uint64_t n = 1234567890ULL;
  for (int i = 0; i < 1000; ++i) {
    y.push_back(static_cast<double>(n) / 2147483647.0);
    n = (16807ULL * n) % 2147483647ULL;
  }
  return y;
}

}  // namespace

TEST(Allan, Nbs14ReferenceValues) {
  const std::vector<double> x = phase_from_frequency(nbs14(), 1.0);
  const std::vector<std::size_t> factors{1, 10, 100};
  const auto pts = allan_deviation(x, 1.0, factors);
  ASSERT_EQ(pts.size(), 3U);
  const double adev[] = {2.922319e-1, 9.965736e-2, 3.897804e-2};
  const double oadev[] = {2.922319e-1, 9.159953e-2, 3.241343e-2};
  const double mdev[] = {2.922319e-1, 6.172376e-2, 2.170921e-2};
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(pts[i].adev / adev[i], 1.0, 1e-6) << "tau " << pts[i].tau_s;
    EXPECT_NEAR(pts[i].oadev / oadev[i], 1.0, 1e-6) << "tau " << pts[i].tau_s;
    EXPECT_NEAR(pts[i].mdev / mdev[i], 1.0, 1e-6) << "tau " << pts[i].tau_s;
    EXPECT_LT(pts[i].oadev_lo, pts[i].oadev);
    EXPECT_GT(pts[i].oadev_hi, pts[i].oadev);
  }
}

TEST(Allan, ChiSquareQuantilesAreClose) {
  // Tabulated: χ²(0.025, 10) = 3.247, χ²(0.975, 10) = 20.483, χ²(0.975, 100) = 129.561.
  EXPECT_NEAR(chi_square_quantile(0.025, 10.0), 3.247, 0.03);
  EXPECT_NEAR(chi_square_quantile(0.975, 10.0), 20.483, 0.1);
  EXPECT_NEAR(chi_square_quantile(0.975, 100.0), 129.561, 0.2);
  // Few degrees of freedom, where Wilson–Hilferty fails (tables: NIST/SEMATECH 1.3.6.7.4).
  EXPECT_NEAR(chi_square_quantile(0.025, 1.0), 0.000982, 2e-6);
  EXPECT_NEAR(chi_square_quantile(0.975, 1.0), 5.024, 2e-3);
  EXPECT_NEAR(chi_square_quantile(0.025, 2.0), 0.0506, 2e-4);
  EXPECT_NEAR(chi_square_quantile(0.975, 2.0), 7.378, 2e-3);
  EXPECT_NEAR(chi_square_quantile(0.5, 3.0), 2.366, 2e-3);
  EXPECT_GT(chi_square_quantile(0.025, 0.3), 0.0);
  EXPECT_NEAR(regularized_gamma_p(1.0, 1.0), 1.0 - std::exp(-1.0), 1e-12);
  EXPECT_NEAR(regularized_gamma_p(5.0, 20.0), 0.99998300, 1e-7);
}

TEST(Allan, WhiteRateNoiseGivesItsArw) {
  // White rate noise of density N (rate·√s) sampled at τ0: σ_y = N/√τ0 per sample.
  const double n_true = 2e-3;
  const double tau0 = 0.01;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, n_true / std::sqrt(tau0));
  std::vector<double> y(200000);
  for (double& v : y) v = g(rng);
  const auto x = phase_from_frequency(y, tau0);
  const auto curve = allan_deviation(x, tau0, octave_factors(x.size()));
  const NoiseTerms t = fit_noise_terms(curve);
  ASSERT_TRUE(t.ok);
  EXPECT_NEAR(t.arw / n_true, 1.0, 0.03);
  EXPECT_NEAR(t.sigma_at_1s / n_true, 1.0, 0.05);
}

TEST(Allan, WhiteAngleNoiseIsNotTakenForArw) {
  // White rate noise plus strong white angle (phase) noise: the fit separates them.
  const double n_true = 1e-3;
  const double q_angle = 2e-4;  // angle noise RMS per sample
  const double tau0 = 0.00125;
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> x(400001, 0.0);
  double walk = 0.0;
  for (std::size_t i = 1; i < x.size(); ++i) {
    walk += n_true * std::sqrt(tau0) * g(rng);
    x[i] = walk + q_angle * g(rng);
  }
  const auto curve = allan_deviation(x, tau0, octave_factors(x.size()));
  const NoiseTerms t = fit_noise_terms(curve);
  EXPECT_NEAR(t.arw / n_true, 1.0, 0.1);
}

TEST(Allan, ArwIsNotPulledByAngleNoiseThatIsNotWhite) {
  // A pick-off angle's interpolation noise is correlated over a few samples, so at short τ it
  // is not exactly the 3Q²/τ² of white angle noise. The white-rate term must still come out
  // right (it came out 7–13 % low when the fit weighted each point by its own AVAR).
  const double n_true = 1e-3;
  const double q_angle = 3e-4;
  const double tau0 = 0.00125;
  std::mt19937_64 rng(21);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> x(400001, 0.0);
  double walk = 0.0;
  double previous = 0.0;
  for (std::size_t i = 1; i < x.size(); ++i) {
    walk += n_true * std::sqrt(tau0) * g(rng);
    // Angle noise averaged over two samples: correlated at lag 1.
    const double e = q_angle * g(rng);
    x[i] = walk + 0.5 * (e + previous);
    previous = e;
  }
  const auto curve = allan_deviation(x, tau0, octave_factors(x.size()));
  const NoiseTerms t = fit_noise_terms(curve);
  RecordProperty("arw_over_true", std::to_string(t.arw / n_true));
  EXPECT_NEAR(t.arw / n_true, 1.0, 0.05);
}

TEST(Allan, FactorsForTaus) {
  const std::vector<double> taus{0.5, 1.0, 10.0, 1e6};
  const auto f = factors_for_taus(taus, 0.5, 1001);
  ASSERT_EQ(f.size(), 3U);
  EXPECT_EQ(f[0], 1U);
  EXPECT_EQ(f[1], 2U);
  EXPECT_EQ(f[2], 20U);
  EXPECT_EQ(octave_factors(1000).back(), 128U);
  EXPECT_EQ(decade_factors(1000).back(), 100U);
}

TEST(Allan, ArwBelowResolutionGivesAnUpperBound) {
  // White angle noise alone: no τ^-½ term to fit, so no ARW, but a bound on it; with a
  // random walk twenty times that bound added, the ARW is measured again.
  const double q_angle = 1e-4;
  const double tau0 = 0.00125;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> x(400001);
  for (double& v : x) v = q_angle * g(rng);
  const auto curve = allan_deviation(x, tau0, octave_factors(x.size()));
  const ArwFit none = fit_arw(curve, 0.1, 10.0);
  EXPECT_FALSE(none.ok);
  ASSERT_TRUE(none.below_resolution);
  EXPECT_GT(none.upper, 0.0);
  double walk = 0.0;
  const double n_true = 20.0 * none.upper;
  for (std::size_t i = 1; i < x.size(); ++i) {
    walk += n_true * std::sqrt(tau0) * g(rng);
    x[i] = walk + q_angle * g(rng);
  }
  const ArwFit some = fit_arw(allan_deviation(x, tau0, octave_factors(x.size())), 0.1, 10.0);
  ASSERT_TRUE(some.ok);
  EXPECT_FALSE(some.below_resolution);
  EXPECT_NEAR(some.arw / n_true, 1.0, 0.15);
}

TEST(Allan, ArwOfAShortSessionWithAPickoffsAngleNoiseComesOutRight) {
  // What a pick-off angle of a 100-s session gives: white angle noise that hides the random
  // walk up to τ ≈ 0.05 s, an alternating error between the rising and the falling pick-off's
  // samples (a comparator offset), 80 000 samples. Over 40 such sessions the fitted ARW must
  // be right on average and in each session within the curve's own scatter.
  const double n_true = 1e-3;
  const double tau0 = 0.00125;
  const double crossover_s = 0.05;  // where 3Q²/τ² = N²/τ
  const double angle_rms = std::sqrt(crossover_s * n_true * n_true / 3.0);
  const double alternating = 3.0 * angle_rms;
  constexpr int kSessions = 40;
  double sum = 0.0;
  double worst = 0.0;
  for (int s = 0; s < kSessions; ++s) {
    std::mt19937_64 rng(100 + static_cast<std::uint64_t>(s));
    std::normal_distribution<double> g(0.0, 1.0);
    std::vector<double> x(80001, 0.0);
    double walk = 0.0;
    for (std::size_t i = 1; i < x.size(); ++i) {
      walk += n_true * std::sqrt(tau0) * g(rng);
      x[i] = walk + angle_rms * g(rng) + (i % 2 == 0 ? alternating : -alternating);
    }
    const NoiseTerms t = fit_noise_terms(allan_deviation(x, tau0, octave_factors(x.size())));
    ASSERT_TRUE(t.ok);
    sum += t.arw / n_true;
    worst = std::max(worst, std::abs(t.arw / n_true - 1.0));
  }
  RecordProperty("mean_arw_over_true", std::to_string(sum / kSessions));
  RecordProperty("worst_deviation", std::to_string(worst));
  EXPECT_NEAR(sum / kSessions, 1.0, 0.03);
  EXPECT_LT(worst, 0.15);
}

TEST(Allan, AnAngleNoiseCorrelatedOverSeveralSamplesIsNotReadAsAWalk) {
  // An angle whose errors are correlated over 4 samples (a dither's fit that misses the motion
  // the same way in neighbouring windows) has an Allan curve that rises from τ₀ to 4τ₀ and
  // only then falls as white angle noise does; its short τ carry the most EDF, so the
  // terms, fitted to that hump, took it for a walk: N 5.4× the truth here, its 95 % interval
  // 5.2–5.6× (on the independent simulator's dither drawn once a cycle, 58×). The terms do
  // not describe such a curve (χ² 42 per degree of freedom; 272 at the points' scatter
  // alone, without the shape tolerance), and nothing is read.
  const double n_true = 1e-3;
  const double tau0 = 1e-3;
  constexpr int kCorrelated = 4;
  const double angle_amplitude = 3e-4;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> x(20001, 0.0);
  std::array<double, kCorrelated> recent{};
  double walk = 0.0;
  for (std::size_t i = 1; i < x.size(); ++i) {
    walk += n_true * std::sqrt(tau0) * g(rng);
    recent[i % kCorrelated] = angle_amplitude * g(rng);
    double e = 0.0;
    for (const double r : recent) e += r;
    x[i] = walk + e;
  }
  const NoiseTerms t = fit_noise_terms(allan_deviation(x, tau0, octave_factors(x.size())));
  RecordProperty("chi2_per_dof", std::to_string(t.misfit_chi2 / t.misfit_dof));
  EXPECT_FALSE(t.described);
  EXPECT_GT(t.misfit_chi2, 10.0 * t.misfit_dof);
  EXPECT_FALSE(t.ok);
  EXPECT_EQ(t.arw, 0.0);
}

TEST(Allan, AnIntervalWithoutDegreesOfFreedomHasNoFiniteBound) {
  // A fit that leaves N² uncertain by 10⁹ of itself has an EDF of ≈ 10⁻¹⁸, where the χ²
  // quantiles underflow: its bounds came out equal, both far above N. Now: no finite bound.
  std::vector<AllanPoint> curve;
  const double n = 1e-3;
  const double q = 1.0;  // white angle noise swamping the walk at every τ
  for (std::size_t m = 2; m <= 64; m *= 2) {
    AllanPoint p;
    p.m = m;
    p.tau_s = 1e-3 * static_cast<double>(m);
    p.oadev = std::sqrt(3.0 * q * q / (p.tau_s * p.tau_s) + n * n / p.tau_s);
    p.edf = 3.0;
    curve.push_back(p);
  }
  const NoiseTerms t = fit_noise_terms(curve);
  ASSERT_TRUE(t.described);
  ASSERT_NEAR(t.arw / n, 1.0, 1e-6);  // the points are exact
  EXPECT_LT(t.arw_edf, 1e-10);
  EXPECT_EQ(t.arw_lo, 0.0);
  EXPECT_TRUE(std::isinf(t.arw_hi));
  EXPECT_FALSE(arw_resolved(t.arw, t.arw_lo, t.arw_hi));
}

TEST(Allan, TheArwAndItsIntervalHoldTheTrueArwWhereverTheWalkShows) {
  // The summary's 95 % interval of the ARW, over 40 sessions each of two kinds: a walk that
  // shows from τ ≈ 0.05 s (100 s of samples, the uncompensated angle's case), and one hidden
  // by white angle noise up to τ ≈ 1 s of a 20-s record (the compensated edge angle's: its
  // τ^-½ part shows only in the last octaves). The interval must hold the true N in most
  // sessions of both (≥ 34 of 40; a 95 % interval would hold it in 38 on average), and must
  // not hold it by being useless: the short, hidden walk's is wider, as it should be.
  struct Kind {
    double crossover_s;
    std::size_t samples;
    int covered = 0;
    double mean_relative_width = 0.0;
    double mean_ratio = 0.0;
  };
  std::array<Kind, 2> kinds{{{0.05, 80001}, {1.0, 16001}}};
  const double n_true = 1e-3;
  const double tau0 = 0.00125;
  constexpr int kSessions = 40;
  for (Kind& k : kinds) {
    const double angle_rms = std::sqrt(k.crossover_s * n_true * n_true / 3.0);
    for (int s = 0; s < kSessions; ++s) {
      std::mt19937_64 rng(500 + static_cast<std::uint64_t>(s));
      std::normal_distribution<double> g(0.0, 1.0);
      std::vector<double> x(k.samples, 0.0);
      double walk = 0.0;
      for (std::size_t i = 1; i < x.size(); ++i) {
        walk += n_true * std::sqrt(tau0) * g(rng);
        x[i] = walk + angle_rms * g(rng);
      }
      const NoiseTerms t = fit_noise_terms(allan_deviation(x, tau0, octave_factors(x.size())));
      ASSERT_TRUE(t.ok);
      ASSERT_GT(t.arw_hi, t.arw);
      ASSERT_LT(t.arw_lo, t.arw);
      ASSERT_GT(t.arw_edf, 0.0);
      if (t.arw_lo <= n_true && n_true <= t.arw_hi) ++k.covered;
      k.mean_relative_width += (t.arw_hi - t.arw_lo) / n_true / kSessions;
      k.mean_ratio += t.arw / n_true / kSessions;
    }
    std::printf("crossover %.2f s, %zu samples: the true ARW within the interval in %d of %d, mean width %.3f of it, "
                "the ARW %.3f of it on average\n",
                k.crossover_s, k.samples, k.covered, kSessions, k.mean_relative_width, k.mean_ratio);
    EXPECT_GE(k.covered, 34);
    // And the ARW itself unbiased: with the flicker term fitted whether or not the curve
    // resolved it, the hidden walk read 0.965 of the truth on average.
    EXPECT_NEAR(k.mean_ratio, 1.0, 0.02);
  }
  EXPECT_LT(kinds[0].mean_relative_width, 0.1);
  EXPECT_GT(kinds[1].mean_relative_width, 2.0 * kinds[0].mean_relative_width);
}

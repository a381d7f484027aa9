// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/analysis/session_summary.hpp"

#include <cmath>

#include "rlgc/core/truth_stats.hpp"
#include "rlgc/core/units.hpp"

namespace rlgc {
namespace {

double correlation(std::span<const double> a, std::span<const double> b) {
  const std::size_t n = a.size();
  if (n < 2) return 0.0;
  double ma = 0.0;
  double mb = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= static_cast<double>(n);
  mb /= static_cast<double>(n);
  double sab = 0.0;
  double saa = 0.0;
  double sbb = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return saa > 0.0 && sbb > 0.0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

}  // namespace

std::vector<const TurnaroundRecord*> match_to_truth(std::span<const TurnaroundRecord> turns,
                                                    std::span<const TurnaroundTruth> truth,
                                                    double dither_freq_hz) {
  const double tolerance_s = 0.25 * 0.5 / dither_freq_hz;
  std::vector<const TurnaroundRecord*> found(truth.size(), nullptr);
  std::size_t j = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const double t = truth[i].time_s;
    while (j < turns.size() && turns[j].time_s < t - tolerance_s) ++j;
    if (j < turns.size() && std::abs(turns[j].time_s - t) <= tolerance_s) found[i] = &turns[j++];
  }
  return found;
}

TruthComparison compare_with_truth(std::span<const TurnaroundRecord> turns,
                                   std::span<const TurnaroundTruth> truth,
                                   double k_fringes_per_rad, double dither_freq_hz) {
  TruthComparison c;
  c.truth_turnarounds = truth.size();
  const double tolerance_s = 0.25 * 0.5 / dither_freq_hz;
  std::vector<double> raw;
  std::vector<double> residual;
  std::vector<double> fit;
  std::vector<double> fit_truth;
  const double steady_from_s = learning_end_s(turns);
  const std::vector<const TurnaroundRecord*> found = match_to_truth(turns, truth, dither_freq_hz);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const TurnaroundTruth& t = truth[i];
    if (t.time_s <= steady_from_s + tolerance_s) {
      ++c.learning;
      continue;
    }
    raw.push_back(t.true_step_rad);
    if (const TurnaroundRecord* rec = found[i]) {
      ++c.matched;
      residual.push_back(t.true_step_rad - rec->applied_step_rad);
      if (rec->estimated) {
        fit.push_back(rec->applied_step_rad);
        fit_truth.push_back(t.true_step_rad);
      }
    } else {
      residual.push_back(t.true_step_rad);
    }
  }
  c.rw_uncompensated_rad_per_rt_s =
      random_walk_from_increments_rad_per_rt_s(raw, k_fringes_per_rad, dither_freq_hz);
  c.rw_compensated_rad_per_rt_s =
      random_walk_from_increments_rad_per_rt_s(residual, k_fringes_per_rad, dither_freq_hz);
  c.step_corr = correlation(fit, fit_truth);
  double sxy = 0.0;
  double sxx = 0.0;
  for (std::size_t i = 0; i < fit.size(); ++i) {
    sxy += fit[i] * fit_truth[i];
    sxx += fit_truth[i] * fit_truth[i];
  }
  c.step_slope = sxx > 0.0 ? sxy / sxx : 0.0;
  return c;
}

double learning_end_s(std::span<const TurnaroundRecord> turns) {
  double end = 0.0;
  for (const TurnaroundRecord& t : turns) {
    if (t.learning) end = t.time_s;
  }
  return end;
}

namespace {

/// The rate between consecutive dither-free angle samples (angle = phase/(2πK)), leaving out
/// intervals across a reset and before `start_s`; tau0 is their mean length.
std::vector<double> rate_of_angles(std::span<const AngleSample> samples, double k_fringes_per_rad, bool compensated,
                                   double start_s, double& tau0_s) {
  std::vector<double> rate;
  const double to_angle = 1.0 / (kTwoPi * k_fringes_per_rad);
  double dt_sum = 0.0;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    if (samples[i].after_reset || samples[i - 1].time_s < start_s) continue;
    const double dt = samples[i].time_s - samples[i - 1].time_s;
    if (!(dt > 0.0)) continue;
    const double d = compensated ? samples[i].compensated_rad - samples[i - 1].compensated_rad
                                 : samples[i].uncompensated_rad - samples[i - 1].uncompensated_rad;
    rate.push_back(d * to_angle / dt);
    dt_sum += dt;
  }
  tau0_s = rate.empty() ? 0.0 : dt_sum / static_cast<double>(rate.size());
  return rate;
}

constexpr std::size_t kMinRates = 8;

}  // namespace

AllanResult allan_of_angles(std::span<const AngleSample> samples, double k_fringes_per_rad,
                            bool compensated, double start_s) {
  AllanResult r;
  if (samples.size() < kMinRates) return r;
  double tau0 = 0.0;
  const std::vector<double> rate = rate_of_angles(samples, k_fringes_per_rad, compensated, start_s, tau0);
  if (rate.size() < kMinRates) return r;
  r.tau0_s = tau0;
  r.samples = rate.size();
  const std::vector<double> x = phase_from_frequency(rate, r.tau0_s);
  const std::vector<std::size_t> factors = octave_factors(x.size());
  r.curve = allan_deviation(x, r.tau0_s, factors);
  r.noise = fit_noise_terms(r.curve);
  return r;
}

AllanResult allan_of_angles_at(std::span<const AngleSample> samples, double k_fringes_per_rad, bool compensated,
                               double start_s, std::span<const double> taus_s) {
  AllanResult r;
  double tau0 = 0.0;
  const std::vector<double> rate = rate_of_angles(samples, k_fringes_per_rad, compensated, start_s, tau0);
  if (rate.size() < kMinRates) return r;
  r.tau0_s = tau0;
  r.samples = rate.size();
  const std::vector<double> x = phase_from_frequency(rate, r.tau0_s);
  const std::vector<std::size_t> factors = factors_for_taus(taus_s, r.tau0_s, x.size());
  r.curve = allan_deviation(x, r.tau0_s, factors);
  r.noise = fit_noise_terms(r.curve);
  return r;
}

}  // namespace rlgc

#include "rlgc/core/analysis/session_summary.hpp"

#include <cmath>

#include "rlgc/core/truth_stats.hpp"
#include "rlgc/core/units.hpp"

namespace rlgc {
namespace {

double std_dev(std::span<const double> v) {
  if (v.size() < 2) return 0.0;
  double mean = 0.0;
  for (const double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  double ss = 0.0;
  for (const double x : v) ss += (x - mean) * (x - mean);
  return std::sqrt(ss / static_cast<double>(v.size() - 1));
}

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
  std::size_t j = 0;
  for (const TurnaroundTruth& t : truth) {
    while (j < turns.size() && turns[j].time_s < t.time_s - tolerance_s) ++j;
    raw.push_back(t.true_step_rad);
    if (j < turns.size() && std::abs(turns[j].time_s - t.time_s) <= tolerance_s) {
      ++c.matched;
      residual.push_back(t.true_step_rad - turns[j].applied_step_rad);
      if (turns[j].estimated) {
        fit.push_back(turns[j].fit_step_rad);
        fit_truth.push_back(t.true_step_rad);
      }
      ++j;
    } else {
      residual.push_back(t.true_step_rad);
    }
  }
  c.rw_uncompensated_rad_per_rt_s =
      random_walk_from_steps_rad_per_rt_s(std_dev(raw), k_fringes_per_rad, dither_freq_hz);
  c.rw_compensated_rad_per_rt_s =
      random_walk_from_steps_rad_per_rt_s(std_dev(residual), k_fringes_per_rad, dither_freq_hz);
  c.step_corr = correlation(fit, fit_truth);
  return c;
}

AllanResult allan_of_angles(std::span<const AngleSample> samples, double k_fringes_per_rad,
                            bool compensated) {
  AllanResult r;
  if (samples.size() < 8) return r;
  const double to_angle = 1.0 / (kTwoPi * k_fringes_per_rad);
  std::vector<double> rate;
  double dt_sum = 0.0;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    if (samples[i].after_reset) continue;
    const double dt = samples[i].time_s - samples[i - 1].time_s;
    if (!(dt > 0.0)) continue;
    const double d = compensated ? samples[i].compensated_rad - samples[i - 1].compensated_rad
                                 : samples[i].uncompensated_rad - samples[i - 1].uncompensated_rad;
    rate.push_back(d * to_angle / dt);
    dt_sum += dt;
  }
  if (rate.size() < 8) return r;
  r.tau0_s = dt_sum / static_cast<double>(rate.size());
  r.samples = rate.size();
  const std::vector<double> x = phase_from_frequency(rate, r.tau0_s);
  const std::vector<std::size_t> factors = octave_factors(x.size());
  r.curve = allan_deviation(x, r.tau0_s, factors);
  r.noise = fit_noise_terms(r.curve);
  return r;
}

}  // namespace rlgc

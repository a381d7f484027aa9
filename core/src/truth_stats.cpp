#include "rlgc/core/truth_stats.hpp"

#include <cmath>

#include "rlgc/core/units.hpp"

namespace rlgc {

double random_walk_from_steps_rad_per_rt_s(double step_std_rad, double k_fringes_per_rad,
                                           double dither_freq_hz) {
  return step_std_rad / (kTwoPi * k_fringes_per_rad) * std::sqrt(2.0 * dither_freq_hz);
}

TruthSummary summarize_truth(std::span<const TurnaroundTruth> turns, double k_fringes_per_rad,
                             double dither_freq_hz) {
  TruthSummary s;
  s.turnarounds = turns.size();
  if (turns.size() < 2) return s;
  double sum = 0.0;
  double sum_sq = 0.0;
  double resid_sq = 0.0;
  for (const auto& t : turns) {
    sum += t.true_step_rad;
    sum_sq += t.true_step_rad * t.true_step_rad;
    const double r = t.true_step_rad - t.fresnel_step_rad;
    resid_sq += r * r;
  }
  const auto n = static_cast<double>(turns.size());
  const double mean = sum / n;
  const double var = (sum_sq - n * mean * mean) / (n - 1.0);
  s.step_rms_rad = std::sqrt(sum_sq / n);
  s.rw_rad_per_rt_s =
      random_walk_from_steps_rad_per_rt_s(std::sqrt(std::max(var, 0.0)), k_fringes_per_rad,
                                          dither_freq_hz);
  s.fresnel_rms_rel = s.step_rms_rad > 0.0 ? std::sqrt(resid_sq / n) / s.step_rms_rad : 0.0;
  return s;
}

}  // namespace rlgc

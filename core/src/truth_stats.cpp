// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/truth_stats.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "rlgc/core/units.hpp"

namespace rlgc {

double random_walk_from_increments_rad_per_rt_s(std::span<const double> increments_rad,
                                                double k_fringes_per_rad, double dither_freq_hz) {
  if (increments_rad.size() < 3) return 0.0;
  double sum = 0.0;
  double sum_sq = 0.0;
  const std::size_t n = increments_rad.size() - 1;
  for (std::size_t i = 0; i < n; ++i) {
    const double cycle = increments_rad[i] + increments_rad[i + 1];
    sum += cycle;
    sum_sq += cycle * cycle;
  }
  const double nn = static_cast<double>(n);
  const double mean = sum / nn;
  const double var = std::max((sum_sq - nn * mean * mean) / (nn - 1.0), 0.0);
  return std::sqrt(var) / (kTwoPi * k_fringes_per_rad) * std::sqrt(dither_freq_hz);
}

TruthSummary summarize_truth(std::span<const TurnaroundTruth> turns, double k_fringes_per_rad,
                             double dither_freq_hz) {
  TruthSummary s;
  s.turnarounds = turns.size();
  if (turns.size() < 2) return s;
  double sum_sq = 0.0;
  double resid_sq = 0.0;
  std::vector<double> steps;
  steps.reserve(turns.size());
  for (const auto& t : turns) {
    steps.push_back(t.true_step_rad);
    sum_sq += t.true_step_rad * t.true_step_rad;
    const double r = t.true_step_rad - t.fresnel_step_rad;
    resid_sq += r * r;
  }
  const auto n = static_cast<double>(turns.size());
  s.step_rms_rad = std::sqrt(sum_sq / n);
  s.rw_rad_per_rt_s = random_walk_from_increments_rad_per_rt_s(steps, k_fringes_per_rad, dither_freq_hz);
  s.fresnel_rms_rel = s.step_rms_rad > 0.0 ? std::sqrt(resid_sq / n) / s.step_rms_rad : 0.0;
  return s;
}

}  // namespace rlgc

// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/truth_stats.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "rlgc/core/units.hpp"

namespace rlgc {

void IncrementWalk::add(double increment_rad) {
  if (count_ > 0) {
    const double cycle = previous_ + increment_rad;
    sum_ += cycle;
    sum_sq_ += cycle * cycle;
  }
  previous_ = increment_rad;
  ++count_;
}

double IncrementWalk::rad_per_rt_s(double k_fringes_per_rad, double dither_freq_hz) const {
  if (count_ < 3) return 0.0;
  const auto nn = static_cast<double>(count_ - 1);
  const double mean = sum_ / nn;
  const double var = std::max((sum_sq_ - nn * mean * mean) / (nn - 1.0), 0.0);
  return std::sqrt(var) / (kTwoPi * k_fringes_per_rad) * std::sqrt(dither_freq_hz);
}

double random_walk_from_increments_rad_per_rt_s(std::span<const double> increments_rad,
                                                double k_fringes_per_rad, double dither_freq_hz) {
  IncrementWalk w;
  for (const double v : increments_rad) w.add(v);
  return w.rad_per_rt_s(k_fringes_per_rad, dither_freq_hz);
}

void TruthSummaryAccumulator::add(const TurnaroundTruth& t) {
  ++turnarounds_;
  sum_sq_ += t.true_step_rad * t.true_step_rad;
  const double r = t.true_step_rad - t.fresnel_step_rad;
  resid_sq_ += r * r;
  walk_.add(t.true_step_rad);
}

TruthSummary TruthSummaryAccumulator::result(double k_fringes_per_rad, double dither_freq_hz) const {
  TruthSummary s;
  s.turnarounds = turnarounds_;
  if (turnarounds_ < 2) return s;
  const auto n = static_cast<double>(turnarounds_);
  s.step_rms_rad = std::sqrt(sum_sq_ / n);
  s.rw_rad_per_rt_s = walk_.rad_per_rt_s(k_fringes_per_rad, dither_freq_hz);
  s.fresnel_rms_rel = s.step_rms_rad > 0.0 ? std::sqrt(resid_sq_ / n) / s.step_rms_rad : 0.0;
  return s;
}

TruthSummary summarize_truth(std::span<const TurnaroundTruth> turns, double k_fringes_per_rad,
                             double dither_freq_hz) {
  TruthSummaryAccumulator a;
  for (const TurnaroundTruth& t : turns) a.add(t);
  return a.result(k_fringes_per_rad, dither_freq_hz);
}

}  // namespace rlgc

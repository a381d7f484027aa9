// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Truth-based figures of merit (methods.md §5).
#include <cstddef>
#include <span>

#include "rlgc/core/truth.hpp"

namespace rlgc {

struct TruthSummary {
  std::size_t turnarounds = 0;
  double step_rms_rad = 0.0;          ///< RMS of the true per-turnaround steps
  double rw_rad_per_rt_s = 0.0;       ///< random_walk_from_steps of the true steps
  /// RMS(true − Fresnel) / RMS(true): how well first-order theory explains the errors.
  double fresnel_rms_rel = 0.0;
};

/// The random walk of a stream of per-turnaround increments, accumulated one at a time (the
/// batch function below is this run over a span): pairs of consecutive increments, i.e. full
/// dither cycles.
class IncrementWalk {
 public:
  void add(double increment_rad);
  /// As random_walk_from_increments_rad_per_rt_s; 0 with fewer than 3 increments.
  [[nodiscard]] double rad_per_rt_s(double k_fringes_per_rad, double dither_freq_hz) const;
  [[nodiscard]] std::size_t increments() const { return count_; }

 private:
  double previous_ = 0.0;
  std::size_t count_ = 0;
  double sum_ = 0.0;
  double sum_sq_ = 0.0;
};

/// summarize_truth, one true turnaround at a time.
class TruthSummaryAccumulator {
 public:
  void add(const TurnaroundTruth& t);
  [[nodiscard]] TruthSummary result(double k_fringes_per_rad, double dither_freq_hz) const;

 private:
  std::size_t turnarounds_ = 0;
  double sum_sq_ = 0.0;
  double resid_sq_ = 0.0;
  IncrementWalk walk_;
};

/// Turnarounds are one per half dither cycle, so the per-half-cycle increment of the true
/// error is the step itself.
TruthSummary summarize_truth(std::span<const TurnaroundTruth> turns, double k_fringes_per_rad,
                             double dither_freq_hz);

/// Random walk from a series of per-turnaround phase increments (true steps, or what an
/// estimator left of them), over full dither cycles: std(s_j + s_{j+1})/(2πK)·√f_d.
/// Full cycles, not half cycles (methods.md §5 uses half cycles): the lock-in also pulls the
/// beat frequency by −ε²/(2ψ̇) with the sign of the motion, an alternating ±≈7e-4 rad per
/// half cycle (28 cm) that cancels every cycle and is no random walk. It is 4 % of a raw
/// step, but once the steps are compensated it would dominate a half-cycle measure.
double random_walk_from_increments_rad_per_rt_s(std::span<const double> increments_rad,
                                                double k_fringes_per_rad, double dither_freq_hz);

}  // namespace rlgc

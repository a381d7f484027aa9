#pragma once
// Truth-based figures of merit (methods.md §5).
#include <span>

#include "rlgc/core/truth.hpp"

namespace rlgc {

struct TruthSummary {
  std::size_t turnarounds = 0;
  double step_rms_rad = 0.0;          ///< RMS of the true per-turnaround steps
  double rw_rad_per_rt_s = 0.0;       ///< std(step)/(2πK)·√(2 f_d)
  /// RMS(true − Fresnel) / RMS(true): how well first-order theory explains the errors.
  double fresnel_rms_rel = 0.0;
};

/// Turnarounds are one per half dither cycle, so the per-half-cycle increment of the true
/// error is the step itself.
TruthSummary summarize_truth(std::span<const TurnaroundTruth> turns, double k_fringes_per_rad,
                             double dither_freq_hz);

/// RW from the standard deviation of per-half-cycle increments (any estimator's residuals).
double random_walk_from_steps_rad_per_rt_s(double step_std_rad, double k_fringes_per_rad,
                                           double dither_freq_hz);

}  // namespace rlgc

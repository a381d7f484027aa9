// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The figures a gyro engineer reads off a session: random walk with and without
// compensation -- from the truth where a simulator gave one, and from the Allan deviation of
// the dither-free angle, which is all a real gyro offers -- and the alignment times.
#include <optional>
#include <span>
#include <vector>

#include "rlgc/core/analysis/allan.hpp"
#include "rlgc/core/compensator/gyro_compensator.hpp"
#include "rlgc/core/truth.hpp"

namespace rlgc {

struct TruthComparison {
  std::size_t truth_turnarounds = 0;
  std::size_t matched = 0;
  std::size_t learning = 0;  ///< turnarounds left out while the model was still learning
  double rw_uncompensated_rad_per_rt_s = 0.0;
  double rw_compensated_rad_per_rt_s = 0.0;
  double step_corr = 0.0;  ///< correlation of the applied step estimates with the true steps
  double step_slope = 0.0; ///< least-squares slope of estimate on true step (1 = unbiased scale)
};

/// For each true turnaround, the compensator's record of it (nullptr if it found none within
/// a quarter of the dither half period). Both inputs are in time order.
std::vector<const TurnaroundRecord*> match_to_truth(std::span<const TurnaroundRecord> turns,
                                                    std::span<const TurnaroundTruth> truth,
                                                    double dither_freq_hz);

/// Pairs each true turnaround with the compensator's nearest one (within a quarter of the
/// dither half period) and measures the random walk left after subtracting the applied steps.
/// The model's learning phase (its first turnarounds) is left out of both figures: they
/// describe the steady state.
TruthComparison compare_with_truth(std::span<const TurnaroundRecord> turns,
                                   std::span<const TurnaroundTruth> truth,
                                   double k_fringes_per_rad, double dither_freq_hz);

struct AllanResult {
  std::vector<AllanPoint> curve;  ///< of the rate, rad/s
  NoiseTerms noise;
  double tau0_s = 0.0;
  std::size_t samples = 0;
};

/// Allan deviation of the dither-free angle (angle = phase/(2πK)) as phase data: the angle
/// accumulated over consecutive samples, intervals across a reset and those starting before
/// `start_s` left out, τ0 their mean length; the curve is that of the rate, rad/s.
AllanResult allan_of_angles(std::span<const AngleSample> samples, double k_fringes_per_rad,
                            bool compensated, double start_s = 0.0);
/// The same at the given averaging times (τ that the data cannot reach are left out)
/// instead of octaves.
AllanResult allan_of_angles_at(std::span<const AngleSample> samples, double k_fringes_per_rad, bool compensated,
                               double start_s, std::span<const double> taus_s);

/// End of the model's learning phase: the time of the last learning turnaround (0 if none).
double learning_end_s(std::span<const TurnaroundRecord> turns);

}  // namespace rlgc

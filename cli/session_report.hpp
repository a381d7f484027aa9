#pragma once
// The JSON and the printed summary of a compensated session, the same for live and replay.
#include <nlohmann/json.hpp>

#include "compensated_run.hpp"

namespace rlgc::cli {

struct ReportContext {
  double k_fringes_per_rad = 0.0;
  double dither_freq_hz = 0.0;
  double latitude_rad = 0.0;
  double accuracy_rad = 0.0;
};

/// Keys: estimator, turnarounds_detected, rw_true_* (when truth exists), rw_ratio, step_corr,
/// arw_allan_*, bias_instability_*, lockin_estimated_dps, beta_estimated_rad,
/// alignment_time_*, chatter and reset counters.
nlohmann::json compensation_report(const GyroSession& session, const GyroCompensator& gyro,
                                   const ReportContext& ctx);

/// A few lines for a person.
void print_compensation(const nlohmann::json& report);

}  // namespace rlgc::cli

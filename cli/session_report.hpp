#pragma once
// The JSON and the printed summary of a compensated session, the same for live and replay.
#include <nlohmann/json.hpp>

#include "compensated_run.hpp"
#include "rlgc/daq/virtual/gyro_params.hpp"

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

/// The virtual gyro's own figures, independent of any estimator: events, turnarounds,
/// duration_s, k_fringes_per_rad, rw_theory_deg_rth (eq. 6), rw_true_deg_rth,
/// turnaround_error_rms_rad, fresnel_rms_rel.
nlohmann::json truth_json(const GyroSession& s, const sim::GyroParams& p, double duration_s);

/// A few lines for a person.
void print_compensation(const nlohmann::json& report);

}  // namespace rlgc::cli

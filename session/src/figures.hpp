// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The summary maths of a session: a compensator's figures on one gyro from the running
// results the session kept, and the virtual gyro's own figures from its truth.
#include <span>
#include <string>

#include "result_store.hpp"
#include "rlgc/daq/virtual/gyro_params.hpp"
#include "rlgc/session/session_summary.hpp"

namespace rlgc::session::detail {

/// (Brings its Allan sums up to date, hence not const.)
CompensationFigures compensation_figures(const std::string& name, GyroResults& results, const GyroCompensator& gyro,
                                         double latitude_rad, double accuracy_rad);

SimulatorFigures simulator_figures(const TruthSummaryAccumulator& truth, const sim::GyroParams& params,
                                   double duration_s);

}  // namespace rlgc::session::detail

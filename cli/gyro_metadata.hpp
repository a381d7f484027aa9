#pragma once
// A virtual gyro's parameters as recording metadata, and back: a recording of a simulated
// session carries everything needed to recompute its theory figures on replay.
#include <nlohmann/json.hpp>

#include "rlgc/daq/virtual/gyro_params.hpp"

namespace rlgc::cli {

nlohmann::json gyro_params_json(const sim::GyroParams& p);
/// Throws std::runtime_error naming a missing or wrong field.
sim::GyroParams gyro_params_from_json(const nlohmann::json& j);

}  // namespace rlgc::cli

#pragma once
// What every session command sets up the same way: compensator configurations (from a
// virtual gyro's parameters or from a recording's metadata) and the metadata a recording
// of a virtual card carries.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rlgc/core/compensator/compensator.hpp"
#include "rlgc/daq/virtual/virtual_card.hpp"

namespace rlgc::cli {

GyroCompensatorConfig compensator_config(const sim::GyroParams& p, const EstimatorSettings& e);

/// One configuration per gyro described in a recording's metadata; the metadata must
/// describe every gyro of the channel map (UsageError naming `file` otherwise).
std::vector<GyroCompensatorConfig> configs_from_metadata(const nlohmann::json& gyros,
                                                         const EstimatorSettings& estimator,
                                                         std::size_t gyro_count, const std::string& file);

/// Recording metadata for a session on the virtual card: gyros with their parameters, the
/// channel map, the simulator's seed and settings.
nlohmann::json virtual_card_metadata(const sim::VirtualCard& card);

}  // namespace rlgc::cli

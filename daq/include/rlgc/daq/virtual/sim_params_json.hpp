// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The virtual gyro's parameters as JSON, and back: a recording of a simulated session carries
// every parameter of its gyros (the "params" of each gyro) and of the card (the "simulator"
// section), so a replay can recompute the theory and truth figures. The schema belongs to
// the simulator; a recording only stores it.
#include <nlohmann/json.hpp>

#include "rlgc/daq/virtual/virtual_card_config.hpp"

namespace rlgc::sim {

nlohmann::json gyro_params_json(const GyroParams& p);
/// Throws std::runtime_error naming a missing or wrong field.
GyroParams gyro_params_from_json(const nlohmann::json& j);

/// The card's own settings: seed, duration_s, jitter_s, clock_hz, block_s.
nlohmann::json card_settings_json(const VirtualCardConfig& c);

}  // namespace rlgc::sim

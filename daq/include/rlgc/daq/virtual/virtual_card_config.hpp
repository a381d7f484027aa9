// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// What a virtual counter card is: its clock, timing jitter, length and the gyros it carries.
// A plain value (rlgc_sim_config), so a session can be described without the simulator.
#include <cstdint>
#include <string>
#include <vector>

#include "rlgc/core/defaults.hpp"
#include "rlgc/daq/virtual/gyro_params.hpp"

namespace rlgc::sim {

struct VirtualCardConfig {
  double clock_hz = defaults::kClock_hz;
  double jitter_s = 0.0;     ///< RMS timing jitter of each timestamp
  double duration_s = 10.0;  ///< the source ends after this much card time
  double block_s = 0.01;     ///< card time per delivered block
  std::uint64_t seed = 1;
  std::vector<GyroParams> gyros = std::vector<GyroParams>(1);  // one default gyro
};

/// Empty if the card can run, else the reason (naming the setting).
std::string validate(const VirtualCardConfig& config);

}  // namespace rlgc::sim

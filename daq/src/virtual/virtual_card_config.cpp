// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/virtual/virtual_card_config.hpp"

#include <cmath>

#include <fmt/format.h>

namespace rlgc::sim {

std::string validate(const VirtualCardConfig& c) {
  if (!(std::isfinite(c.clock_hz) && c.clock_hz > 0.0)) {
    return fmt::format("clock must be > 0 Hz (got {})", c.clock_hz);
  }
  if (!(std::isfinite(c.jitter_s) && c.jitter_s >= 0.0)) {
    return fmt::format("jitter must be >= 0 s (got {})", c.jitter_s);
  }
  if (!(std::isfinite(c.duration_s) && c.duration_s > 0.0)) {
    return fmt::format("duration must be > 0 s (got {})", c.duration_s);
  }
  // Ticks are 64-bit: keep the whole session well inside them.
  if (c.duration_s * c.clock_hz > 1e18) return "duration × clock overflows the 64-bit tick counter";
  if (!(std::isfinite(c.block_s) && c.block_s > 0.0)) return "block length must be > 0 s";
  if (c.gyros.empty()) return "a card needs at least one gyro";
  for (std::size_t i = 0; i < c.gyros.size(); ++i) {
    if (std::string why = validate(c.gyros[i]); !why.empty()) {
      return c.gyros.size() == 1 ? why : fmt::format("gyro {}: {}", i, why);
    }
  }
  return {};
}

}  // namespace rlgc::sim

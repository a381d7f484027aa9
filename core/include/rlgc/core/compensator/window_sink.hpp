// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A tap on the compensator: every turnaround window it fits, while it fits it. Calibration
// decodes a recording once, keeps each turnaround's crossings, and refits them with every
// setting of its sweep instead of decoding the recording again for each.
#include <cstdint>

#include "rlgc/core/compensator/estimator.hpp"

namespace rlgc {

class WindowSink {
 public:
  virtual ~WindowSink() = default;
  /// The window's spans are valid only during the call. `segment` counts the resets
  /// (gaps, lost edges) before it: steps of different segments never add up.
  virtual void on_window(std::size_t gyro, const TurnaroundWindow& window, std::uint32_t reversals,
                         std::uint64_t segment) = 0;
};

}  // namespace rlgc

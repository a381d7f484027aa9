// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The packet every source delivers (libsigrok's datafeed idea): a time-ordered run of card
// events, the gaps the source knows of, and -- from a simulator only -- the truth.
#include <vector>

#include "rlgc/core/event.hpp"
#include "rlgc/core/truth.hpp"

namespace rlgc {

struct EventBlock {
  std::vector<CrossingEvent> events;  ///< in tick order; equal ticks in the order they happened
  std::vector<StreamGap> gaps;
  std::vector<TurnaroundTruth> turnarounds;
  std::vector<ErrorSample> error_samples;
  /// Everything before this tick has been delivered (this block or earlier ones).
  Tick complete_until_tick = 0;

  void clear() {
    events.clear();
    gaps.clear();
    turnarounds.clear();
    error_samples.clear();
  }
};

}  // namespace rlgc

// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A comparator edge in continuous time, before the card quantises it to its clock.
#include "rlgc/core/channel_map.hpp"
#include "rlgc/core/event.hpp"

namespace rlgc::sim {

struct AnalogEdge {
  double time_s = 0.0;
  SignalRole role = SignalRole::a;
  Edge edge = Edge::rising;
};

}  // namespace rlgc::sim

// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// One comparator edge of one gyro, its time in seconds: what the card-wide Compensator hands
// each gyro's compensator, one gyro's edges of a block at a time (the gyros are independent,
// so each runs through its own edges with its state in registers).
#include "rlgc/core/channel_map.hpp"
#include "rlgc/core/event.hpp"

namespace rlgc {

struct GyroEdge {
  double time_s = 0.0;
  SignalRole role = SignalRole::a;
  Edge edge = Edge::rising;
};

}  // namespace rlgc

// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// One gyro's comparator edges of a block, in stream order: what the card-wide Compensator
// hands each gyro's compensator (the gyros are independent, so each runs through its own
// edges with its state in registers).
//
// Structure of arrays, not an array of (time, role, edge): the plain crossings between
// turnarounds (≈ 99 % of them) are recognised by their codes alone, eight bytes at a time
// (QuadratureDecoder::Run::scan), and only the ticks of the crossings a fit or a pick-off
// can still ask for are converted to seconds.
#include <cstddef>
#include <cstdint>
#include <span>

#include "rlgc/core/edge_code.hpp"
#include "rlgc/core/event.hpp"

namespace rlgc {

struct EdgeLane {
  std::span<const Tick> ticks;
  std::span<const EdgeCode> codes;  ///< as many as ticks
  double tick_s = 0.0;              ///< the card's tick: time = tick · tick_s

  [[nodiscard]] std::size_t size() const { return ticks.size(); }
  [[nodiscard]] double time_s(std::size_t i) const { return static_cast<double>(ticks[i]) * tick_s; }
};

}  // namespace rlgc

// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// An edge's role and direction in one byte, so runs of edges can be matched eight at a time
// (QuadratureDecoder::Run::scan) instead of decoded one by one.
#include <cstdint>

#include "rlgc/core/channel_map.hpp"
#include "rlgc/core/event.hpp"

namespace rlgc {

/// role·2 + edge: a↓ 0, a↑ 1, b↓ 2, b↑ 3, pick-off 4–5.
using EdgeCode = std::uint8_t;

constexpr EdgeCode edge_code(SignalRole role, Edge edge) {
  return static_cast<EdgeCode>((static_cast<unsigned>(role) << 1U) | static_cast<unsigned>(edge));
}
constexpr SignalRole role_of(EdgeCode code) { return static_cast<SignalRole>(code >> 1U); }
constexpr Edge edge_of(EdgeCode code) { return static_cast<Edge>(code & 1U); }

}  // namespace rlgc

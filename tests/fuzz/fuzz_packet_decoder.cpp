// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target: any bytes as one bulk transfer from a card, through the packet decoder.
// The decoder must never crash or deliver out-of-order ticks, whatever the card sends.
#include <cstdint>
#include <cstdlib>

#include "rlgc/daq/usb/packet_decoder.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  rlgc::usb::PacketDecoder decoder(9);
  rlgc::EventBlock block;
  // Twice: the second feed checks continuity after whatever the first left behind.
  decoder.feed(std::span<const std::uint8_t>(data, size), block);
  decoder.feed(std::span<const std::uint8_t>(data, size), block);
  for (std::size_t i = 1; i < block.events.size(); ++i) {
    if (block.events[i].tick < block.events[i - 1].tick) std::abort();
  }
  for (const auto& g : block.gaps) {
    if (g.to_tick < g.from_tick) std::abort();
  }
  return 0;
}

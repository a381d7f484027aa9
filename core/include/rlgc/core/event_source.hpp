// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// One interface for every source of crossing events: the virtual card, the USB card and a
// recording. A source only produces blocks; whoever reads them routes them on.
#include <string>
#include <vector>

#include "rlgc/core/channel_map.hpp"
#include "rlgc/core/event_block.hpp"

namespace rlgc {

struct SourceInfo {
  std::string kind;      ///< "sim", "usb", "replay"
  std::string identity;  ///< card serial or file name
  CardClock clock;
  ChannelMap channels;
  std::vector<std::string> gyro_serials;
};

class EventSource {
 public:
  virtual ~EventSource() = default;
  [[nodiscard]] virtual const SourceInfo& info() const = 0;
  /// Replaces `block` with the next one; false once the source has nothing more.
  virtual bool read(EventBlock& block) = 0;
  /// Asks the source to end soon (Ctrl-C). True if it will: read() then goes on returning
  /// what was already acquired, and false once that is all delivered. False (the default)
  /// means the caller just stops reading: nothing is in flight.
  virtual bool request_stop() { return false; }
};

}  // namespace rlgc

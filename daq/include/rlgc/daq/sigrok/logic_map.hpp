// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Which logic channel carries which gyro signal: `--map NAME_OR_INDEX:[G.]A|B|P,…`, e.g.
// "XA:A,XB:B" or "0:A,1:B,2:P" or "D3:1.A". A channel is named by its sigrok name or its
// index. Without a map, channels whose names are themselves roles ("A", "B", "P", "1.A", …:
// what `rlgc export --sr` writes) map themselves.
#include <string>
#include <string_view>
#include <vector>

#include "rlgc/core/channel_map.hpp"
#include "rlgc/daq/sigrok/sr_metadata.hpp"

namespace rlgc::sigrok {

struct LogicMap {
  ChannelMap channels;         ///< channel id = the logic channel's index (its bit)
  std::vector<unsigned> bits;  ///< every mapped index, for the edge extractor
  std::string text;            ///< the map as applied, e.g. "XA:0.A,XB:0.B"
};

/// Throws SigrokError naming the item: unknown channel (listing the file's), bad role, a
/// channel or a role used twice, a gyro without both A and B, or no map and no self-naming
/// channels. `where` names the file or device for messages.
LogicMap parse_logic_map(std::string_view text, const std::vector<SrChannel>& channels, const std::string& where);

}  // namespace rlgc::sigrok

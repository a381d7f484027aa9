// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/replay/replay_source.hpp"

#include <algorithm>

namespace rlgc::rec {

ReplaySource::ReplaySource(const std::string& path) : reader_(path) {
  const RecordingMetadata& m = reader_.metadata();
  info_.kind = "replay";
  info_.identity = path;
  info_.clock = reader_.clock();
  info_.channels = m.channels;
  for (const RecordedGyro& g : m.gyros) info_.gyro_serials.push_back(g.serial);
}

bool ReplaySource::read(EventBlock& block) {
  block.clear();
  if (!reader_.next(chunk_)) return false;
  block.events.swap(chunk_.events);
  block.gaps.swap(chunk_.gaps);
  block.turnarounds.swap(chunk_.turnarounds);
  block.error_samples.swap(chunk_.error_samples);
  // Chunks without ticks (index, end) carry 0: time never goes back.
  complete_until_tick_ = std::max(complete_until_tick_, chunk_.header.last_tick);
  block.complete_until_tick = complete_until_tick_;
  return true;
}

}  // namespace rlgc::rec

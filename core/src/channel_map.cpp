// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/channel_map.hpp"

#include <stdexcept>
#include <string>

namespace rlgc {

ChannelMap::ChannelMap(std::vector<GyroChannels> gyros) : gyros_(std::move(gyros)) {
  auto place = [this](ChannelId ch, std::size_t gyro, SignalRole role) {
    if (routes_.size() <= ch) routes_.resize(std::size_t{ch} + 1);
    if (routes_[ch]) {
      throw std::invalid_argument("channel " + std::to_string(ch) + " is mapped twice");
    }
    routes_[ch] = ChannelRoute{gyro, role};
  };
  for (std::size_t g = 0; g < gyros_.size(); ++g) {
    place(gyros_[g].a, g, SignalRole::a);
    place(gyros_[g].b, g, SignalRole::b);
    if (gyros_[g].pickoff) place(*gyros_[g].pickoff, g, SignalRole::pickoff);
  }
}

ChannelMap ChannelMap::sequential(std::size_t gyro_count, bool with_pickoff) {
  std::vector<GyroChannels> gyros;
  const std::size_t per_gyro = with_pickoff ? 3 : 2;
  for (std::size_t g = 0; g < gyro_count; ++g) {
    const auto base = static_cast<ChannelId>(g * per_gyro);
    GyroChannels c{base, static_cast<ChannelId>(base + 1), std::nullopt};
    if (with_pickoff) c.pickoff = static_cast<ChannelId>(base + 2);
    gyros.push_back(c);
  }
  return ChannelMap(std::move(gyros));
}

std::optional<ChannelRoute> ChannelMap::route(ChannelId channel) const {
  if (channel >= routes_.size()) return std::nullopt;
  return routes_[channel];
}

}  // namespace rlgc

// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Which card channel carries which signal of which gyro. One card can carry several gyros
// (a three-axis INS): each gyro is a quadrature pair (A, B) plus an optional dither pick-off.
#include <cstddef>
#include <optional>
#include <vector>

#include "rlgc/core/event.hpp"

namespace rlgc {

enum class SignalRole : std::uint8_t { a, b, pickoff };

struct GyroChannels {
  ChannelId a = 0;
  ChannelId b = 1;
  std::optional<ChannelId> pickoff;
};

struct ChannelRoute {
  std::size_t gyro = 0;
  SignalRole role = SignalRole::a;
};

class ChannelMap {
 public:
  ChannelMap() = default;
  /// Throws std::invalid_argument if a channel is used twice.
  explicit ChannelMap(std::vector<GyroChannels> gyros);

  /// Gyro g on channels (3g, 3g+1[, 3g+2]) -- the virtual card's layout.
  static ChannelMap sequential(std::size_t gyro_count, bool with_pickoff);

  [[nodiscard]] const std::vector<GyroChannels>& gyros() const { return gyros_; }
  [[nodiscard]] std::size_t gyro_count() const { return gyros_.size(); }
  [[nodiscard]] std::size_t channel_count() const { return routes_.size(); }
  /// nullopt for a channel no gyro uses.
  [[nodiscard]] std::optional<ChannelRoute> route(ChannelId channel) const;

 private:
  std::vector<GyroChannels> gyros_;
  std::vector<std::optional<ChannelRoute>> routes_;  // indexed by channel id
};

}  // namespace rlgc

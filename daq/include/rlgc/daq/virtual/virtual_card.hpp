// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A virtual counter card carrying one or more virtual gyros: every comparator edge is
// timestamped with the card's free-running clock (optionally with timing jitter) and the
// channels of all gyros are merged in time order, as a real time-to-digital card does.
#include <cstdint>
#include <random>
#include <vector>

#include "rlgc/core/event_source.hpp"
#include "rlgc/daq/virtual/virtual_card_config.hpp"
#include "rlgc/daq/virtual/virtual_gyro.hpp"

namespace rlgc::sim {

class VirtualCard final : public EventSource {
 public:
  /// Throws std::invalid_argument for an impossible configuration.
  explicit VirtualCard(VirtualCardConfig config);

  [[nodiscard]] const SourceInfo& info() const override { return info_; }
  bool read(EventBlock& block) override;

  [[nodiscard]] const VirtualGyro& gyro(std::size_t i) const { return gyros_[i]; }
  [[nodiscard]] std::size_t gyro_count() const { return gyros_.size(); }
  [[nodiscard]] double time_s() const { return t_; }
  [[nodiscard]] const VirtualCardConfig& config() const { return config_; }

 private:
  [[nodiscard]] Tick quantize(double t_s);

  VirtualCardConfig config_;
  SourceInfo info_;
  std::vector<VirtualGyro> gyros_;
  std::mt19937_64 jitter_rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  GyroOutput scratch_;
  std::vector<CrossingEvent> held_;  // jittered events that may still be overtaken
  double t_ = 0.0;
  bool finished_ = false;
};

}  // namespace rlgc::sim

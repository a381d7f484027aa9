// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A virtual counter card carrying one or more virtual gyros: every comparator edge is
// timestamped with the card's free-running clock (optionally with timing jitter) and the
// channels of all gyros are merged in time order, as a real time-to-digital card does.
#include <cstdint>
#include <memory>
#include <vector>

#include <gsl/gsl_rng.h>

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
  struct RngFree {
    void operator()(gsl_rng* r) const { gsl_rng_free(r); }
  };
  /// The timing jitter's normal draws: GSL's ziggurat over its taus2 generator (one draw per
  /// edge, a fifth of the cost of std::normal_distribution's polar method here).
  std::unique_ptr<gsl_rng, RngFree> jitter_rng_;
  GyroOutput scratch_;
  std::vector<CrossingEvent> held_;  // jittered events that may still be overtaken
  double t_ = 0.0;
  bool finished_ = false;
};

}  // namespace rlgc::sim

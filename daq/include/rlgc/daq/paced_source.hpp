// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Paces any source to the wall clock: a block covering card time up to t is handed on no
// earlier than t/speed after the first read -- at speed 1, as a card on a bench delivers it.
// Tests run unpaced (as fast as possible); live sessions on the virtual card and paced
// replays use this.
#include <chrono>

#include "rlgc/core/event_source.hpp"

namespace rlgc {

class PacedSource final : public EventSource {
 public:
  /// `speed` > 0: card seconds per wall second (1: real time).
  explicit PacedSource(EventSource& inner, double speed = 1.0) : inner_(inner), speed_(speed) {}

  [[nodiscard]] const SourceInfo& info() const override { return inner_.info(); }
  bool read(EventBlock& block) override;
  bool request_stop() override { return inner_.request_stop(); }

  /// How far the source fell behind the wall clock at worst (s): 0 if it always kept up.
  [[nodiscard]] double max_lag_s() const { return max_lag_s_; }

 private:
  EventSource& inner_;
  double speed_;
  std::chrono::steady_clock::time_point start_;
  bool started_ = false;
  double max_lag_s_ = 0.0;
};

}  // namespace rlgc

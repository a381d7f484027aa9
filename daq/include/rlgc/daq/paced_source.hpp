#pragma once
// Paces any source to the wall clock: a block covering card time up to t is handed on no
// earlier than t after the first read, as a card on a bench delivers it. Tests and replays
// run unpaced (as fast as possible); live sessions on the virtual card use this.
#include <chrono>

#include "rlgc/core/event_source.hpp"

namespace rlgc {

class PacedSource final : public EventSource {
 public:
  explicit PacedSource(EventSource& inner) : inner_(inner) {}

  [[nodiscard]] const SourceInfo& info() const override { return inner_.info(); }
  bool read(EventBlock& block) override;
  bool request_stop() override { return inner_.request_stop(); }

  /// How far the source fell behind the wall clock at worst (s): 0 if it always kept up.
  [[nodiscard]] double max_lag_s() const { return max_lag_s_; }

 private:
  EventSource& inner_;
  std::chrono::steady_clock::time_point start_;
  bool started_ = false;
  double max_lag_s_ = 0.0;
};

}  // namespace rlgc

#pragma once
// Ends a live source cleanly: after --duration of card time, or when Ctrl-C was pressed.
// A source that has data in flight (the USB card) is asked to stop and drained, so nothing
// it acquired is lost; the others simply end.
#include <atomic>
#include <string>

#include "rlgc/core/event_source.hpp"

namespace rlgc::cli {

class BoundedSource final : public EventSource {
 public:
  /// `duration_s` 0: no limit.
  BoundedSource(EventSource& inner, double duration_s, const std::atomic<bool>& interrupted)
      : inner_(inner), duration_s_(duration_s), interrupted_(interrupted) {}

  [[nodiscard]] const SourceInfo& info() const override { return inner_.info(); }
  bool read(EventBlock& block) override;

  /// "" while running; then "duration reached", "interrupted (Ctrl-C)" or "source ended".
  [[nodiscard]] const std::string& why_ended() const { return why_; }

 private:
  EventSource& inner_;
  double duration_s_;
  const std::atomic<bool>& interrupted_;
  double card_s_ = 0.0;
  bool stopping_ = false;
  std::string why_;
};

}  // namespace rlgc::cli

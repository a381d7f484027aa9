// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Ctrl-C for sessions: the first SIGINT or SIGTERM asks the session to stop (it ends
// cleanly: a card is sent STOP and drained, the file closed, the summary printed); a second
// one ends the process as usual. The signals are taken by a watcher thread (sigtimedwait),
// so nothing runs in a signal handler and the engine needs no process-wide flag.
#include <atomic>
#include <stop_token>
#include <thread>

namespace rlgc::cli {

class StopOnSignal {
 public:
  /// Construct before any other thread starts: the signals are blocked in this thread and
  /// so in every thread it starts later.
  StopOnSignal();
  ~StopOnSignal();
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;

  [[nodiscard]] std::stop_token token() const { return source_.get_token(); }
  /// A signal asked for the stop.
  [[nodiscard]] bool fired() const { return fired_.load(); }

 private:
  std::stop_source source_;
  std::atomic<bool> fired_{false};
  std::atomic<bool> done_{false};
  std::thread watcher_;
};

}  // namespace rlgc::cli

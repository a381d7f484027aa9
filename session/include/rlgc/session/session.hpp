// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The session engine: opens a source, resolves each gyro's profile, runs one or more
// compensators on the stream, records it, reports to observers and summarises. Every front
// end (rlgc, rlgc-gui, calibration) runs sessions through this one class.
//
//   Session s(config);            // opens everything; throws SessionError
//   s.subscribe(view);            // observers: live view, CSV export, GUI inbox, …
//   SessionSummary r = s.run(stop_token);  // on any thread; returns when done or stopped
#include <memory>
#include <stop_token>
#include <vector>

#include "rlgc/core/event_source.hpp"
#include "rlgc/session/session_config.hpp"
#include "rlgc/session/session_observer.hpp"
#include "rlgc/session/session_summary.hpp"

namespace rlgc::session {

class Session {
 public:
  /// Opens the source config.source describes, resolves the gyros, opens the recording.
  explicit Session(SessionConfig config);
  /// The same on a source the caller opened (a test's edited stream, a custom driver): the
  /// source's own info gives the channels and gyro names; nothing else is known of it.
  Session(SessionConfig config, std::unique_ptr<EventSource> source, bool live = false);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  void subscribe(std::shared_ptr<SessionObserver> observer);
  [[nodiscard]] const SessionStart& start() const;
  /// Reads the source to its end, the configured duration, or until `stop` is requested
  /// (a source with data in flight is drained first, so nothing acquired is lost). Once.
  /// Throws SessionError(io) if the recording failed; the summary is then on the observers.
  SessionSummary run(std::stop_token stop = {});

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace rlgc::session

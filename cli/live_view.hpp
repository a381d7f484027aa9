// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The live terminal view of a bench session, an observer of its snapshots: redrawn in place
// a few times a second when a person is watching (a terminal); in a log (not a terminal),
// one status line every 10 s.
#include <chrono>
#include <string>
#include <vector>

#include "rlgc/session/session_observer.hpp"

namespace rlgc::cli {

class LiveView final : public session::SessionObserver {
 public:
  /// `refresh_hz`: redraws per second on a terminal.
  LiveView(double refresh_hz, bool quiet);
  ~LiveView() override;
  LiveView(const LiveView&) = delete;
  LiveView& operator=(const LiveView&) = delete;

  /// How often the session should send snapshots for this view (s).
  [[nodiscard]] double interval_s() const;

  [[nodiscard]] std::string_view name() const override { return "live view"; }
  void on_start(const session::SessionStart& start) override { source_ = start.description; }
  void on_snapshot(const session::SessionSnapshot& s) override;
  /// Ends the live area (the next output starts on a fresh line); no more redraws.
  void on_end(const session::SessionSummary& /*summary*/) override { close(); }
  void close();

 private:
  [[nodiscard]] std::vector<std::string> render(const session::SessionSnapshot& s) const;

  bool tty_;
  bool quiet_;
  double interval_s_;
  std::string source_;
  std::size_t lines_shown_ = 0;
};

/// Progress of a run that is not watched live (simulate, replay, record): "what 1.0/10.0 s
/// (10 %)" on stderr, only when stderr is a terminal.
class ProgressView final : public session::SessionObserver {
 public:
  explicit ProgressView(const char* what);
  ~ProgressView() override;
  ProgressView(const ProgressView&) = delete;
  ProgressView& operator=(const ProgressView&) = delete;

  [[nodiscard]] std::string_view name() const override { return "progress"; }
  void on_snapshot(const session::SessionSnapshot& s) override;
  void on_end(const session::SessionSummary& /*summary*/) override { clear(); }

 private:
  void clear();
  const char* what_;
  bool enabled_;
  bool shown_ = false;
};

}  // namespace rlgc::cli

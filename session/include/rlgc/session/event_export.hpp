// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Sinks that write a session's raw events, whatever the source (virtual gyro, USB card,
// recording, PTU, sigrok): as CSV (tick, time, channel, gyro, signal, edge), and as a sigrok
// session file at a chosen sample rate (libsigrok's srzip output), to look at in PulseView.
#include <fstream>
#include <memory>
#include <string>

#include "rlgc/session/session_observer.hpp"

namespace rlgc::sigrok {
class SrzipWriter;
}

namespace rlgc::session {

class EventsCsvExport final : public SessionObserver {
 public:
  /// Opens the file now; SessionError(config, "events") if it cannot be written.
  explicit EventsCsvExport(const std::string& path);
  [[nodiscard]] std::string_view name() const override { return "events export"; }
  void on_start(const SessionStart& start) override;
  void on_block(const EventBlock& block) override;
  void on_end(const SessionSummary& summary) override;
  [[nodiscard]] std::uint64_t rows() const { return rows_; }

 private:
  std::string path_;
  std::ofstream out_;
  double clock_hz_ = 1.0;
  ChannelMap channels_;
  std::uint64_t rows_ = 0;
  std::string buffer_;
};

class SigrokExport final : public SessionObserver {
 public:
  /// The file is created at on_start (when the channels are known). SessionError(config,
  /// "sr-rate") for a bad rate.
  SigrokExport(std::string path, double samplerate_hz);
  ~SigrokExport() override;
  [[nodiscard]] std::string_view name() const override { return "sigrok export"; }
  void on_start(const SessionStart& start) override;
  void on_block(const EventBlock& block) override;
  void on_end(const SessionSummary& summary) override;
  [[nodiscard]] std::uint64_t samples() const;
  [[nodiscard]] std::uint64_t merged_edges() const;
  [[nodiscard]] std::size_t channel_count() const { return channels_; }

 private:
  std::string path_;
  double samplerate_hz_;
  std::unique_ptr<sigrok::SrzipWriter> writer_;
  Tick end_tick_ = 0;
  std::size_t channels_ = 0;
};

}  // namespace rlgc::session

// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The recording sink: every block the source delivers goes to the crash-safe writer, which
// never makes a live source wait (a full queue drops, counted and marked in the file). A
// file source is not live, so it is never dropped: the recorder waits for the writer.
#include <memory>
#include <string>

#include "rlgc/replay/recording_writer.hpp"
#include "rlgc/session/session_observer.hpp"

namespace rlgc::session::detail {

class Recorder final : public SessionObserver {
 public:
  /// Throws SessionError(config, "output") if the file cannot be created.
  Recorder(const std::string& path, const rec::RecordingMetadata& metadata, CardClock clock,
           const rec::WriterOptions& options, bool lossless);

  [[nodiscard]] std::string_view name() const override { return "recorder"; }
  void on_block(const EventBlock& block) override;
  /// The first compensator's turnarounds, into the recording's turnaround table.
  void record_turnarounds(std::span<const TurnaroundRecord> turns);

  [[nodiscard]] rec::WriterStats stats() const { return writer_->stats(); }
  /// Drains and closes the file (idempotent); the final statistics.
  rec::WriterStats close() { return writer_->close(); }
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::unique_ptr<rec::RecordingWriter> writer_;
  bool lossless_;
};

}  // namespace rlgc::session::detail

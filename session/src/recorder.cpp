// SPDX-License-Identifier: GPL-3.0-or-later
#include "recorder.hpp"

#include "rlgc/session/session_error.hpp"

namespace rlgc::session::detail {
Recorder::Recorder(const std::string& path, const rec::RecordingMetadata& metadata, CardClock clock,
                   const rec::WriterOptions& options, bool lossless)
    : path_(path), lossless_(lossless) {
  try {
    writer_ = std::make_unique<rec::RecordingWriter>(path, metadata, clock, options);
  } catch (const std::runtime_error& e) {
    throw SessionError(ErrorKind::config, std::string("output: ") + e.what(), "output");
  }
}

void Recorder::on_block(const EventBlock& block) {
  (void)writer_->push(block, lossless_ ? rec::RecordingWriter::PushMode::wait_if_full
                                       : rec::RecordingWriter::PushMode::drop_if_full);
}

void Recorder::record_turnarounds(std::span<const TurnaroundRecord> turns) {
  (void)writer_->push_results(turns, lossless_ ? rec::RecordingWriter::PushMode::wait_if_full
                                               : rec::RecordingWriter::PushMode::drop_if_full);
}

}  // namespace rlgc::session::detail

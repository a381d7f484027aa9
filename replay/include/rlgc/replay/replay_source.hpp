// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A recording as an event source: the same pipeline as a live session reads it.
#include <string>

#include "rlgc/core/event_source.hpp"
#include "rlgc/replay/recording_reader.hpp"

namespace rlgc::rec {

class ReplaySource final : public EventSource {
 public:
  /// Throws RecordingError (see RecordingReader).
  explicit ReplaySource(const std::string& path);

  [[nodiscard]] const SourceInfo& info() const override { return info_; }
  bool read(EventBlock& block) override;
  [[nodiscard]] const RecordingReader& reader() const { return reader_; }

 private:
  RecordingReader reader_;
  SourceInfo info_;
  ChunkData chunk_;  // its buffers trade places with the block's, so neither reallocates
  Tick complete_until_tick_ = 0;
};

}  // namespace rlgc::rec

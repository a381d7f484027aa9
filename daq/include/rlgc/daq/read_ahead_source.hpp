// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Reads any source one step ahead on its own thread: while the session compensates a block,
// the next ones are already being read and decoded (a recording's chunks decompressed, a
// time-tagger file's records unpacked). The blocks come out exactly as the source made them,
// in the same order, so nothing downstream can tell; an exception the source throws is
// rethrown by read() where the source would have thrown it. For files read as fast as
// possible: a live card already has its own acquisition thread, a paced replay waits anyway.
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "rlgc/core/event_source.hpp"

namespace rlgc {

class ReadAheadSource final : public EventSource {
 public:
  /// Blocks read ahead at most (each a recording chunk, ~15 k events): enough to ride out
  /// one slow chunk, small enough not to matter for memory.
  static constexpr std::size_t kDefaultDepth_blocks = 4;

  explicit ReadAheadSource(EventSource& inner, std::size_t depth_blocks = kDefaultDepth_blocks);
  ~ReadAheadSource() override;
  ReadAheadSource(const ReadAheadSource&) = delete;
  ReadAheadSource& operator=(const ReadAheadSource&) = delete;

  [[nodiscard]] const SourceInfo& info() const override { return inner_.info(); }
  bool read(EventBlock& block) override;
  /// Stops reading ahead and waits for the reader thread, so that the source's own state
  /// (diagnostics, statistics) can be read safely; read() then hands on what was read.
  void finish();

 private:
  void run(const std::stop_token& stop);

  EventSource& inner_;
  std::size_t depth_;
  std::mutex mutex_;
  std::condition_variable_any changed_;
  std::deque<EventBlock> ready_;   ///< read, not yet handed on
  std::vector<EventBlock> spare_;  ///< handed back, their buffers reused
  bool ended_ = false;             ///< the source has nothing more (or threw)
  std::exception_ptr error_;
  std::jthread reader_;            ///< last: started once the rest exists
};

}  // namespace rlgc

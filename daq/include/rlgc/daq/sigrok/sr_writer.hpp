// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Edge events -> a sigrok session file, through libsigrok's own srzip output, so a user can
// look at a recording's quadrature and pick-off signals in PulseView. Each edge at source
// tick T sets its channel's level from the first sample at or after T (what an analyzer
// sampling at `samplerate_hz` would see); two edges of one channel inside one sample period
// cancel, as they would on the analyzer.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "rlgc/core/event.hpp"
#include "rlgc/daq/sigrok/sr_metadata.hpp"

namespace rlgc::sigrok {

struct SrWriterChannel {
  ChannelId source_channel = 0;  ///< the events' channel
  std::string name;              ///< in the file, e.g. "0.A"
};

class SrzipWriter {
 public:
  /// Throws SigrokError: a bad rate, more than 64 channels, a file libsigrok cannot create.
  SrzipWriter(const std::string& path, double samplerate_hz, double source_clock_hz,
              const std::vector<SrWriterChannel>& channels);
  ~SrzipWriter();
  SrzipWriter(const SrzipWriter&) = delete;
  SrzipWriter& operator=(const SrzipWriter&) = delete;

  /// Events in tick order; others than the channels given are ignored.
  void add(const std::vector<CrossingEvent>& events);
  /// Writes the samples up to source tick `end_tick` and closes the file. Throws SigrokError.
  void finish(Tick end_tick);

  [[nodiscard]] std::uint64_t samples() const;
  /// Edges lost because another edge of the same channel fell in the same sample period.
  [[nodiscard]] std::uint64_t merged_edges() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rlgc::sigrok

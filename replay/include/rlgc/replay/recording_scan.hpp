// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A whole recording read once for its health (rlgc info): how much it holds, its gaps and
// drops, whether its index matches a linear scan, and how it ends.
#include <cstdint>
#include <string>

#include "rlgc/replay/recording_reader.hpp"

namespace rlgc::rec {

enum class IndexState { none, matches, mismatch };
std::string_view to_string(IndexState state);

struct RecordingScan {
  RecordingMetadata metadata;
  nlohmann::json raw_metadata;
  double clock_hz = 0.0;
  std::uint64_t events = 0;
  std::uint64_t gaps = 0;
  std::uint64_t drops = 0;
  std::uint64_t truth_turnarounds = 0;
  std::uint64_t turnaround_rows = 0;  ///< the session's turnaround table
  double duration_s = 0.0;  ///< from the first to the last event
  IndexState index = IndexState::none;
  std::size_t index_entries = 0;
  /// The turnaround table's index: its parts as walked, and as found from the end chunk,
  /// against the table chunks the scan met.
  IndexState table_index = IndexState::none;
  std::size_t table_index_entries = 0;
  ReadDiagnostics diagnostics;
};

/// Throws RecordingError (see RecordingReader).
RecordingScan scan_recording(const std::string& path);

}  // namespace rlgc::rec

// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/replay/recording_scan.hpp"

#include <vector>

namespace rlgc::rec {

std::string_view to_string(IndexState state) {
  switch (state) {
    case IndexState::none: return "none";
    case IndexState::matches: return "matches";
    case IndexState::mismatch: return "mismatch";
  }
  return "?";
}

RecordingScan scan_recording(const std::string& path) {
  RecordingReader reader(path);
  RecordingScan s;
  s.metadata = reader.metadata();
  s.raw_metadata = reader.raw_metadata();
  s.clock_hz = reader.clock().rate_hz;
  std::uint64_t first = 0;
  std::uint64_t last = 0;
  bool any = false;
  std::vector<IndexEntry> scanned;
  std::vector<IndexEntry> stored;
  bool have_index = false;
  std::vector<IndexEntry> scanned_table;
  std::vector<IndexEntry> stored_table;
  bool have_table_index = false;
  ChunkData c;
  while (reader.next(c)) {
    switch (c.header.type) {
      case ChunkType::index:  // in parts: each covers the events chunks since the last
        stored.insert(stored.end(), c.index.begin(), c.index.end());
        have_index = true;
        break;
      case ChunkType::events:
        scanned.push_back(IndexEntry{c.offset, c.header.first_tick, c.header.last_tick, c.header.count});
        s.events += c.events.size();
        if (!c.events.empty()) {
          if (!any) first = c.events.front().tick;
          last = c.events.back().tick;
          any = true;
        }
        break;
      case ChunkType::gap: s.gaps += c.gaps.size(); break;
      case ChunkType::drop: s.drops += c.gaps.size(); break;
      case ChunkType::truth_turnarounds: s.truth_turnarounds += c.turnarounds.size(); break;
      case ChunkType::turnarounds:
        scanned_table.push_back(IndexEntry{c.offset, c.header.first_tick, c.header.last_tick, c.header.count});
        s.turnaround_rows += c.results.size();
        break;
      case ChunkType::table_index:
        stored_table.insert(stored_table.end(), c.index.begin(), c.index.end());
        have_table_index = true;
        break;
      default: break;
    }
  }
  s.duration_s = any ? static_cast<double>(last - first) / s.clock_hz : 0.0;
  s.index = !have_index ? IndexState::none : stored == scanned ? IndexState::matches : IndexState::mismatch;
  s.index_entries = stored.size();
  s.diagnostics = reader.diagnostics();
  if (have_table_index) {
    // What a span read uses: the parts as linked back from the end chunk (a reader of its own,
    // so the scan's diagnostics stay the walk's).
    RecordingReader from_end(path);
    std::string why;
    const std::optional<std::vector<IndexEntry>> chain = from_end.table_index(why);
    const bool chain_ok = !s.diagnostics.clean_end || (chain && *chain == scanned_table);
    s.table_index = stored_table == scanned_table && chain_ok ? IndexState::matches : IndexState::mismatch;
    s.table_index_entries = stored_table.size();
  }
  return s;
}

}  // namespace rlgc::rec

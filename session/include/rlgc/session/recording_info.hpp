// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A recording's health for a person (rlgc info): its metadata, how much it holds, its gaps,
// drops and damaged chunks, whether the index matches, and how the file ends.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace rlgc::session {

struct RecordedGyroInfo {
  std::string serial;
  double k_fringes_per_rad = 0.0;
  double dither_freq_hz = 0.0;
  std::string decode;
  std::string profile_source;  ///< the profile file the session used ("" none)
};

struct RecordingInfo {
  std::string file;
  nlohmann::json metadata;  ///< as stored
  int format_version = 0;
  std::string software_version;
  std::string start_time_utc;
  std::string source_kind;
  std::string source_identity;
  double clock_hz = 0.0;
  std::vector<RecordedGyroInfo> gyros;
  std::optional<std::uint64_t> simulator_seed;
  std::uint64_t events = 0;
  double duration_s = 0.0;
  std::uint64_t gaps = 0;
  std::uint64_t drops = 0;
  std::uint64_t truth_turnarounds = 0;
  std::uint64_t turnaround_rows = 0;  ///< the session's turnaround table (rlgc turnarounds)
  std::uint64_t chunks_ok = 0;
  std::uint64_t chunks_bad = 0;
  std::string index;  ///< "none", "matches", "mismatch"
  std::size_t index_entries = 0;
  std::string table_index;  ///< the turnaround table's index: "none", "matches", "mismatch"
  std::size_t table_index_entries = 0;
  std::vector<std::string> problems;
  bool clean_end = false;
  std::string end_reason;

  [[nodiscard]] nlohmann::json to_json() const;
};

/// Reads the whole file once. Throws SessionError(config) if it is not a recording.
RecordingInfo inspect_recording(const std::string& path);

/// A sigrok session file, from its zip directory and metadata (the data is not read).
struct SigrokFileInfo {
  std::string file;
  int version = 0;
  std::string sigrok_version;
  double samplerate_hz = 0.0;
  unsigned unitsize = 0;
  unsigned total_channels = 0;
  std::vector<std::pair<unsigned, std::string>> channels;  ///< index, name
  std::uint64_t samples = 0;
  double duration_s = 0.0;
  std::size_t chunks = 0;
  std::string missing_chunk;
  [[nodiscard]] nlohmann::json to_json() const;
};
/// Throws SessionError(config) naming what is wrong with the file.
SigrokFileInfo inspect_sigrok_file(const std::string& path);

}  // namespace rlgc::session

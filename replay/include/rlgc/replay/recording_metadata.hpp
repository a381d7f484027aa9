// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A recording's metadata as typed values, read and written here and nowhere else (the JSON
// layout is docs/recording-format.md's "Metadata"). Everything a replay needs to reproduce
// the live session is in it: the channel map, each gyro's scale factor, dither, readout and
// the effective profile the session ran with, and for a simulated session the simulator's
// parameters (their schema is the simulator's: stored here, not interpreted).
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rlgc/core/channel_map.hpp"
#include "rlgc/core/quadrature_decoder.hpp"

namespace rlgc::rec {

/// The gyro profile a session ran with, as TOML (the effective one: flags, profile file,
/// recording and defaults resolved), and which file it came from.
struct RecordedProfile {
  std::string toml;
  std::string hash;         ///< of `toml`
  std::string source;       ///< the profile file given to the session ("" none)
  std::string source_hash;  ///< of that file's text ("" none)
  friend bool operator==(const RecordedProfile&, const RecordedProfile&) = default;
};

struct RecordedGyro {
  std::string serial;
  double k_fringes_per_rad = 0.0;
  double dither_freq_hz = 0.0;
  std::optional<double> latitude_deg;
  DecodeMode decode = DecodeMode::quadrature;
  std::optional<RecordedProfile> profile;
  /// A virtual gyro's parameters (null for a real gyro).
  nlohmann::json simulator_params;
};

struct RecordingMetadata {
  std::string software_version;  ///< empty: this rlgc (kSoftwareVersion) when written
  std::string start_time_utc;    ///< empty: the writer stamps the time it opens the file
  std::string source_kind;       ///< "sim", "usb", "ptu", …
  std::string source_identity;
  /// Source-specific facts (a card's firmware, USB id, channel count; a PTU file's tags).
  nlohmann::json source_details = nlohmann::json::object();
  ChannelMap channels;
  std::vector<RecordedGyro> gyros;
  nlohmann::json simulator;  ///< a simulated card's own settings (seed, duration_s, …); null otherwise
  nlohmann::json ptu;        ///< imported from a PicoQuant file: its header; null otherwise
  /// What wrote the turnaround table (chunk type 8): {"compensator": name, "estimators":
  /// [per gyro]}; null when the session keeps none.
  nlohmann::json turnaround_table;

  // Set by the writer, read back by the reader.
  std::uint16_t format_version = 0;
  double clock_hz = 0.0;
  unsigned part = 0;

  [[nodiscard]] nlohmann::json to_json() const;
  /// Throws std::runtime_error naming the missing or malformed field.
  static RecordingMetadata from_json(const nlohmann::json& j);
  /// The simulated session's length (simulator.duration_s); 0 if not simulated.
  [[nodiscard]] double simulated_duration_s() const;
};

/// The channel map as the metadata stores it ("channels": [{"a","b","pickoff"}]).
ChannelMap channel_map_from(const nlohmann::json& channels);
nlohmann::json channel_map_json(const ChannelMap& map);

}  // namespace rlgc::rec

// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/session/recording_info.hpp"

#include "rlgc/daq/sigrok/sigrok_source.hpp"

#include "rlgc/replay/recording_scan.hpp"
#include "rlgc/session/session_error.hpp"

namespace rlgc::session {

RecordingInfo inspect_recording(const std::string& path) {
  rec::RecordingScan s;
  try {
    s = rec::scan_recording(path);
  } catch (const rec::RecordingError& e) {
    throw SessionError(ErrorKind::config, e.what());
  }
  RecordingInfo i;
  i.file = path;
  i.metadata = s.raw_metadata;
  i.format_version = s.metadata.format_version;
  i.software_version = s.metadata.software_version;
  i.start_time_utc = s.metadata.start_time_utc;
  i.source_kind = s.metadata.source_kind;
  i.source_identity = s.metadata.source_identity;
  i.clock_hz = s.clock_hz;
  for (const rec::RecordedGyro& g : s.metadata.gyros) {
    i.gyros.push_back(RecordedGyroInfo{g.serial, g.k_fringes_per_rad, g.dither_freq_hz, std::string(to_string(g.decode)),
                                       g.profile ? g.profile->source : std::string()});
  }
  if (s.metadata.simulator.is_object() && s.metadata.simulator.contains("seed")) {
    i.simulator_seed = s.metadata.simulator["seed"].get<std::uint64_t>();
  }
  i.events = s.events;
  i.duration_s = s.duration_s;
  i.gaps = s.gaps;
  i.drops = s.drops;
  i.truth_turnarounds = s.truth_turnarounds;
  i.turnaround_rows = s.turnaround_rows;
  i.chunks_ok = s.diagnostics.chunks_ok;
  i.chunks_bad = s.diagnostics.chunks_bad;
  i.index = std::string(rec::to_string(s.index));
  i.index_entries = s.index_entries;
  i.table_index = std::string(rec::to_string(s.table_index));
  i.table_index_entries = s.table_index_entries;
  i.problems = s.diagnostics.problems;
  i.clean_end = s.diagnostics.clean_end;
  i.end_reason = s.diagnostics.end_reason;
  return i;
}

nlohmann::json RecordingInfo::to_json() const {
  return {{"file", file},
          {"metadata", metadata},
          {"events", events},
          {"duration_s", duration_s},
          {"gaps", gaps},
          {"drops", drops},
          {"truth_turnarounds", truth_turnarounds},
          {"turnaround_rows", turnaround_rows},
          {"chunks_ok", chunks_ok},
          {"chunks_bad", chunks_bad},
          {"problems", problems},
          {"clean_end", clean_end},
          {"index", index},
          {"table_index", table_index},
          {"end", end_reason}};
}

SigrokFileInfo inspect_sigrok_file(const std::string& path) {
  sigrok::SrFileContents c;
  try {
    c = sigrok::inspect_sr_file(path);
  } catch (const sigrok::SigrokError& e) {
    throw SessionError(ErrorKind::config, e.what());
  }
  SigrokFileInfo i;
  i.file = path;
  i.version = c.version;
  i.sigrok_version = c.metadata.sigrok_version;
  i.samplerate_hz = c.metadata.samplerate_hz;
  i.unitsize = c.metadata.unitsize;
  i.total_channels = c.metadata.total_probes;
  for (const sigrok::SrChannel& ch : c.metadata.channels) i.channels.emplace_back(ch.index, ch.name);
  i.samples = c.samples;
  i.duration_s = static_cast<double>(c.samples) / c.metadata.samplerate_hz;
  i.chunks = c.chunks.size();
  i.missing_chunk = c.missing_chunk;
  return i;
}

nlohmann::json SigrokFileInfo::to_json() const {
  nlohmann::json ch = nlohmann::json::array();
  for (const auto& [index, name] : channels) ch.push_back({{"index", index}, {"name", name}});
  return {{"file", file},       {"format", "sigrok session file"}, {"version", version},
          {"sigrok_version", sigrok_version}, {"samplerate_hz", samplerate_hz}, {"unitsize", unitsize},
          {"total_channels", total_channels}, {"channels", ch}, {"samples", samples},
          {"duration_s", duration_s}, {"chunks", chunks},
          {"missing_chunk", missing_chunk.empty() ? nlohmann::json() : nlohmann::json(missing_chunk)}};
}

}  // namespace rlgc::session

// SPDX-License-Identifier: GPL-3.0-or-later
// rlgc replay / export / import / info: a recording or a time-tagger file through the same
// session as a live run, with other settings; CSV export; PTU conversion; a file's health.
#include <memory>

#include <fmt/format.h>

#include "cli_error.hpp"
#include "commands.hpp"
#include "rlgc/frontend/flags.hpp"
#include "json_file.hpp"
#include "live_view.hpp"
#include "render.hpp"
#include "rlgc/session/csv_export.hpp"
#include "rlgc/session/event_export.hpp"
#include "rlgc/session/recording_info.hpp"
#include "rlgc/session/session.hpp"
#include "rlgc/session/source_spec.hpp"
#include "stop_signal.hpp"

namespace rlgc::cli {
namespace {

using namespace rlgc::frontend;

/// What every file command shares: the file, and for a PTU file the map and the gyro.
struct FileOptions {
  std::string file;
  MapFlags map;
  GyroFlags gyro;
  ProfileFlags profiles;

  void add(CLI::App& sub, const char* file_help) {
    sub.add_option("FILE", file, file_help)->required();
    map.add(sub);
    gyro.add(sub);
    profiles.add(sub);
  }
  void apply(session::SessionConfig& c) const {
    c.source.spec = "replay:" + file;
    c.source.pacing = session::Pacing::max;
    map.apply(c);
    gyro.apply(c);
    profiles.apply(c);
  }
};

struct ReplayOptions {
  FileOptions file;
  EstimatorFlags estimator;
  std::string speed = "max";
  std::string json_path;
};

void run_replay(const ReplayOptions& o) {
  session::SessionConfig c;
  o.file.apply(c);
  o.estimator.apply(c);
  parse_speed(o.speed, "--speed", c.source);
  c.arw_refresh_s = 0.0;
  auto json = open_json("--json", o.json_path);
  const StopOnSignal stop;
  session::Session s(c);
  print_notes(s.start());
  const std::size_t noted = s.start().notes.size();
  s.subscribe(std::make_shared<ProgressView>("replaying"));
  const session::SessionSummary r = s.run(stop.token());

  nlohmann::json result = r.gyros.at(0).to_json();
  result["events"] = r.events;
  result["gaps"] = r.gaps;
  result["wall_time_s"] = r.wall_time_s;
  result["file"] = o.file.file;
  if (r.file) {
    result["file_end"] = r.file->end_reason;
    result["chunks_bad"] = r.file->chunks_bad;
  }
  if (r.gyros.size() > 1) {
    result["gyros"] = nlohmann::json::array();
    for (const session::GyroSummary& g : r.gyros) result["gyros"].push_back(g.to_json());
  }
  fmt::print("replay        {}: {} events, {} gaps, {:.2f} s wall ({:.1f} M events/s)\n", o.file.file, r.events, r.gaps,
             r.wall_time_s, r.wall_time_s > 0.0 ? static_cast<double>(r.events) / r.wall_time_s / 1e6 : 0.0);
  for (const session::GyroSummary& g : r.gyros) {
    if (r.gyros.size() > 1) fmt::print("gyro          {}\n", g.serial);
    if (g.simulator) print_simulator(*g.simulator);
    for (const session::CompensationFigures& comp : g.compensations) print_compensation(comp);
  }
  if (r.file) {
    for (const std::string& p : r.file->problems) fmt::print("file          {}\n", p);
    fmt::print("file          {}\n", r.file->end_reason);
  }
  print_run_notes(r, noted);  // the edge-fit cache
  result["notes"] = r.notes;
  if (json) json->write(result);
}

struct ExportOptions {
  FileOptions file;
  EstimatorFlags estimator;
  std::string angle_path;
  std::string turns_path;
  std::string events_path;
  std::string sr_path;
  std::string sr_rate = "24M";
};

void run_export(const ExportOptions& o) {
  if (o.angle_path.empty() && o.turns_path.empty() && o.events_path.empty() && o.sr_path.empty()) {
    throw UsageError("give --angle, --turnarounds, --events and/or --sr");
  }
  session::SessionConfig c;
  o.file.apply(c);
  o.estimator.apply(c);
  c.summarize = false;
  const bool compensate = !o.angle_path.empty() || !o.turns_path.empty();
  if (!compensate) c.compensators.clear();  // raw events only: no gyro constants needed
  std::shared_ptr<session::CsvExport> csv;
  if (compensate) csv = std::make_shared<session::CsvExport>(session::CsvExportOptions{o.angle_path, o.turns_path});
  std::shared_ptr<session::EventsCsvExport> events;
  if (!o.events_path.empty()) events = std::make_shared<session::EventsCsvExport>(o.events_path);
  std::shared_ptr<session::SigrokExport> sr;
  if (!o.sr_path.empty()) {
    double rate = 0.0;
    try {
      rate = session::parse_samplerate(o.sr_rate);
    } catch (const std::exception& e) {
      throw UsageError(fmt::format("--sr-rate: {}", e.what()));
    }
    sr = std::make_shared<session::SigrokExport>(o.sr_path, rate);
  }
  const StopOnSignal stop;
  session::Session s(c);
  print_notes(s.start());
  if (csv) s.subscribe(csv);
  if (events) s.subscribe(events);
  if (sr) s.subscribe(sr);
  s.subscribe(std::make_shared<ProgressView>("exporting"));
  const session::SessionSummary r = s.run(stop.token());
  if (!o.angle_path.empty()) fmt::print("angle         {} samples -> {}\n", csv->angle_rows(), o.angle_path);
  if (!o.turns_path.empty()) fmt::print("turnarounds   {} rows -> {}\n", csv->turnaround_rows(), o.turns_path);
  if (events) fmt::print("events        {} rows -> {}\n", events->rows(), o.events_path);
  if (sr) {
    fmt::print("sigrok        {} samples of {} channels at {} -> {}{}\n", sr->samples(), sr->channel_count(), o.sr_rate,
               o.sr_path,
               sr->merged_edges() > 0
                   ? fmt::format(" ({} edges fell in the sample period of another edge of their channel: raise --sr-rate to keep them)",
                                 sr->merged_edges())
                   : std::string());
  }
  if (r.file) fmt::print("file          {}\n", r.file->end_reason);
}

struct ImportOptions {
  FileOptions file;
  std::string output;
};

void run_import(const ImportOptions& o) {
  const session::FileKind kind = session::detect_file_kind(o.file.file);
  if (kind != session::FileKind::ptu && kind != session::FileKind::sigrok) {
    throw UsageError(fmt::format("{}: neither a PicoQuant PTU file nor a sigrok session file", o.file.file));
  }
  session::SessionConfig c;
  o.file.apply(c);
  c.compensators.clear();  // a conversion: events in, events out
  c.summarize = false;
  c.recording.enabled = true;
  c.recording.path = o.output;
  const StopOnSignal stop;
  session::Session s(c);
  print_notes(s.start());
  s.subscribe(std::make_shared<ProgressView>("importing"));
  const session::SessionSummary r = s.run(stop.token());
  if (r.recording && !r.recording->error.empty()) throw std::runtime_error(fmt::format("--output: {}", r.recording->error));
  if (kind == session::FileKind::ptu) {
    fmt::print("import        {} ({}): {} events, {} overflows, {} records on unmapped inputs -> {} ({} bytes)\n",
               o.file.file, r.file ? r.file->format : "?", r.events, r.file ? r.file->overflows : 0,
               r.file ? r.file->unmapped_records : 0, o.output, r.recording ? r.recording->bytes : 0);
  } else {
    fmt::print("import        {} ({}): {} events, {} gaps -> {} ({} bytes)\n", o.file.file, r.file ? r.file->format : "?",
               r.events, r.gaps, o.output, r.recording ? r.recording->bytes : 0);
    if (r.file) {
      for (const std::string& p : r.file->problems) fmt::print("file          {}\n", p);
    }
  }
}

struct InfoOptions {
  std::string file;
  std::string json_path;
};

void run_sigrok_info(const InfoOptions& o) {
  auto json = open_json("--json", o.json_path);
  const session::SigrokFileInfo i = session::inspect_sigrok_file(o.file);
  fmt::print("file        {}\n", o.file);
  fmt::print("format      sigrok session file, version {}, written by sigrok {}\n", i.version,
             i.sigrok_version.empty() ? "?" : i.sigrok_version);
  fmt::print("samplerate  {:g} Hz ({} byte(s) per sample)\n", i.samplerate_hz, i.unitsize);
  std::string names;
  for (const auto& [index, name] : i.channels) names += fmt::format("{}{} ({})", names.empty() ? "" : ", ", name, index);
  fmt::print("channels    {} of {}: {}\n", i.channels.size(), i.total_channels, names);
  fmt::print("data        {} samples over {:.6f} s in {} chunk(s)\n", i.samples, i.duration_s, i.chunks);
  if (!i.missing_chunk.empty()) fmt::print("problem     chunk {} is missing: libsigrok stops there\n", i.missing_chunk);
  if (json) json->write(i.to_json());
}

void run_info(const InfoOptions& o) {
  if (session::detect_file_kind(o.file) == session::FileKind::sigrok) {
    run_sigrok_info(o);
    return;
  }
  auto json = open_json("--json", o.json_path);
  const session::RecordingInfo i = session::inspect_recording(o.file);
  fmt::print("file        {}\n", o.file);
  fmt::print("format      version {}, written by {}, started {}\n", i.format_version,
             i.software_version.empty() ? "?" : i.software_version, i.start_time_utc.empty() ? "?" : i.start_time_utc);
  fmt::print("source      {} ({})\n", i.source_kind.empty() ? "?" : i.source_kind, i.source_identity);
  fmt::print("clock       {:g} Hz\n", i.clock_hz);
  for (const session::RecordedGyroInfo& g : i.gyros) {
    fmt::print("gyro        {}: K = {:.1f} fringes/rad, dither {} Hz, {} readout{}\n", g.serial, g.k_fringes_per_rad,
               g.dither_freq_hz, g.decode, g.profile_source.empty() ? "" : ", profile " + g.profile_source);
  }
  if (i.simulator_seed) fmt::print("simulator   seed {}\n", *i.simulator_seed);
  fmt::print("data        {} events over {:.3f} s, {} gaps, {} writer drops, {} truth turnarounds\n", i.events,
             i.duration_s, i.gaps, i.drops, i.truth_turnarounds);
  fmt::print("turnarounds {}\n", i.turnaround_rows > 0
                                   ? fmt::format("{} rows of the session's turnaround table (rlgc turnarounds {})",
                                                 i.turnaround_rows, o.file)
                                   : std::string("no turnaround table (recorded without one, or by an older rlgc)"));
  fmt::print("chunks      {} good, {} bad\n", i.chunks_ok, i.chunks_bad);
  fmt::print("index       {}\n", i.index == "none"      ? std::string("none (rebuilt by the scan)")
                                 : i.index == "matches" ? fmt::format("{} events chunks, matches the scan", i.index_entries)
                                                        : std::string("does not match the scan (the scan is authoritative)"));
  if (i.table_index != "none") {
    fmt::print("table index {}\n", i.table_index == "matches"
                                       ? fmt::format("{} turnaround-table chunks, matches the scan", i.table_index_entries)
                                       : std::string("does not match the scan (span reads walk the headers instead)"));
  }
  for (const std::string& p : i.problems) fmt::print("problem     {}\n", p);
  fmt::print("end         {}\n", i.end_reason);
  if (json) json->write(i.to_json());
}

}  // namespace

void register_replay(CLI::App& app) {
  auto o = std::make_shared<ReplayOptions>();
  CLI::App* sub = app.add_subcommand(
      "replay",
      "Replay a recording, a PicoQuant PTU file or a sigrok session file through the compensator (other settings allowed)");
  o->file.add(*sub, "recording (.rlg), PicoQuant PTU (T2) or sigrok session file (.sr)");
  o->estimator.add(*sub);
  sub->add_option("--speed", o->speed, "max | realtime | a factor of real time")->capture_default_str();
  sub->add_option("--json", o->json_path, "write the summary (the keys of a live run) as JSON");
  sub->callback([o] { run_replay(*o); });
}

void register_import(CLI::App& app) {
  auto o = std::make_shared<ImportOptions>();
  CLI::App* sub = app.add_subcommand(
      "import", "Convert a PicoQuant PTU time-tagger file (T2) or a sigrok session file (.sr) into a recording");
  o->file.add(*sub, "PTU or sigrok file");
  sub->add_option("--output", o->output, "the recording to write (.rlg)")->required();
  sub->callback([o] { run_import(*o); });
}

void register_export(CLI::App& app) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* sub = app.add_subcommand(
      "export",
      "Write a recording's dither-free angle and turnaround table (compensated), or its raw events as CSV or as a sigrok "
      "session file for PulseView");
  o->file.add(*sub, "recording (.rlg), PicoQuant PTU (T2) or sigrok session file (.sr)");
  o->estimator.add(*sub);
  sub->add_option("--angle", o->angle_path,
                  "CSV of gyro, time_s, uncompensated and compensated angle (arcsec) at each pick-off");
  sub->add_option("--turnarounds", o->turns_path, "CSV of every turnaround the compensator found");
  sub->add_option("--events", o->events_path, "CSV of every raw event: tick, time_s, channel, gyro, signal, edge");
  sub->add_option("--sr", o->sr_path, "a sigrok session file (srzip) of the events, channels named G.A, G.B, G.P");
  sub->add_option("--sr-rate", o->sr_rate, "its sample rate (an edge moves to the next sample)")->capture_default_str();
  sub->callback([o] { run_export(*o); });
}

void register_info(CLI::App& app) {
  auto o = std::make_shared<InfoOptions>();
  CLI::App* sub = app.add_subcommand(
      "info", "A recording's metadata, duration, events, gaps and chunk health (or a sigrok file's samplerate, channels, samples)");
  sub->add_option("FILE", o->file, "recording (.rlg) or sigrok session file (.sr)")->required();
  sub->add_option("--json", o->json_path, "also write it as JSON");
  sub->callback([o] { run_info(*o); });
}

}  // namespace rlgc::cli

// rlgc replay / rlgc info: a recording through the same pipeline as a live session, and a
// recording's health.
#include <cerrno>
#include <optional>
#include <cstring>
#include <fstream>
#include <memory>

#include <fmt/format.h>

#include "cli_error.hpp"
#include "commands.hpp"
#include "compensated_run.hpp"
#include "estimator_options.hpp"
#include "gyro_metadata.hpp"
#include "json_file.hpp"
#include "progress.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/daq/paced_source.hpp"
#include "rlgc/core/theory.hpp"
#include "rlgc/replay/ptu_source.hpp"
#include "rlgc/replay/recording_writer.hpp"
#include "rlgc/replay/replay_source.hpp"
#include "session_report.hpp"
#include "session_setup.hpp"

namespace rlgc::cli {
namespace {

struct ReplayOptions {
  std::string file;
  EstimatorOptions estimator;
  std::string speed = "max";
  std::string json_path;
  // PTU files only: how inputs map to gyro signals, and the gyro constants.
  std::string map;
  double length_m = 0.28;
  std::string shape = "triangle";
  double dither_freq_hz = 400.0;
  double latitude_deg = 37.0;
};

bool is_ptu(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[6] = {};
  in.read(magic, 6);
  return in && std::memcmp(magic, "PQTTTR", 6) == 0;
}

/// Gyro metadata for a time-tagger file: the tagger knows nothing of the gyro.
nlohmann::json ptu_gyros(std::size_t count, const ReplayOptions& o) {
  const auto shape = parse_cavity_shape(o.shape);
  if (!shape) throw UsageError(fmt::format("--shape must be triangle or square (got '{}')", o.shape));
  if (!(o.length_m > 0.0)) throw UsageError(fmt::format("--length must be > 0 m (got {})", o.length_m));
  if (!(o.dither_freq_hz > 0.0)) throw UsageError(fmt::format("--dither-freq must be > 0 Hz (got {})", o.dither_freq_hz));
  nlohmann::json gyros = nlohmann::json::array();
  for (std::size_t g = 0; g < count; ++g) {
    gyros.push_back({{"serial", fmt::format("PTU-{}", g)},
                     {"k_fringes_per_rad", scale_factor_fringes_per_rad(*shape, o.length_m, kHeNeWavelength_m)},
                     {"dither_freq_hz", o.dither_freq_hz},
                     {"latitude_deg", o.latitude_deg}});
  }
  return gyros;
}

std::unique_ptr<rec::PtuSource> open_ptu(const ReplayOptions& o) {
  if (o.map.empty()) throw UsageError("--map is needed for a PTU file, e.g. --map 1:A+,2:A-,3:B+,4:B-");
  try {
    return std::make_unique<rec::PtuSource>(o.file, rec::parse_ptu_map(o.map));
  } catch (const rec::PtuError& e) {
    throw UsageError(e.what());
  }
}

void add_ptu_options(CLI::App& sub, ReplayOptions& o) {
  sub.add_option("--map", o.map, "PTU: inputs to gyro signals, e.g. 1:A+,2:A-,3:B+,4:B-,5:P+ (G.A+ for gyro G)");
  sub.add_option("--length", o.length_m, "PTU: cavity perimeter of the gyro (m), for K")->capture_default_str();
  sub.add_option("--shape", o.shape, "PTU: triangle|square")->capture_default_str();
  sub.add_option("--dither-freq", o.dither_freq_hz, "PTU: dither frequency (Hz)")->capture_default_str();
  sub.add_option("--latitude", o.latitude_deg, "PTU: bench latitude (deg)")->capture_default_str();
}

/// max → 0 (no pacing); realtime → 1; a positive factor.
double parse_speed(const std::string& s) {
  if (s == "max") return 0.0;
  if (s == "realtime") return 1.0;
  try {
    std::size_t used = 0;
    const double f = std::stod(s, &used);
    if (used == s.size() && f > 0.0 && std::isfinite(f)) return f;
  } catch (const std::exception&) {
  }
  throw UsageError(fmt::format("--speed must be max, realtime or a factor > 0 (got '{}')", s));
}

std::unique_ptr<rec::ReplaySource> open_recording(const std::string& path) {
  try {
    return std::make_unique<rec::ReplaySource>(path);
  } catch (const rec::RecordingError& e) {
    throw UsageError(e.what());
  }
}

void run_replay(const CLI::App& app, ReplayOptions& o) {
  if (std::string why = o.estimator.finish(); !why.empty()) throw UsageError(name_flag(app, why));
  const double speed = parse_speed(o.speed);
  auto json = open_json("--json", o.json_path);
  std::unique_ptr<EventSource> source;
  nlohmann::json meta;
  const rec::ReadDiagnostics* diagnostics = nullptr;
  if (is_ptu(o.file)) {
    auto ptu = open_ptu(o);
    meta["gyros"] = ptu_gyros(ptu->info().channels.gyro_count(), o);
    source = std::move(ptu);
  } else {
    auto recording = open_recording(o.file);
    meta = recording->reader().metadata();
    diagnostics = &recording->reader().diagnostics();
    source = std::move(recording);
  }
  const nlohmann::json gyros = meta.value("gyros", nlohmann::json::array());
  const std::vector<GyroCompensatorConfig> configs =
      configs_from_metadata(gyros, o.estimator.settings, source->info().channels.gyro_count(), o.file);
  Compensator compensator(source->info().channels, source->info().clock, configs);
  const double duration = meta.contains("simulator") ? meta["simulator"].value("duration_s", 0.0) : 0.0;
  std::optional<PacedSource> paced;
  if (speed > 0.0) paced.emplace(*source, speed);
  SessionResult run;
  {
    Progress progress("replaying");
    run = run_compensated(paced ? static_cast<EventSource&>(*paced) : *source, compensator,
                          [&](double t, const SessionResult&) { progress.update(t, duration > 0.0 ? duration : t); });
  }
  auto gyro_result = [&](std::size_t g) {
    const auto& gm = gyros[g];
    nlohmann::json j;
    double latitude_deg = gm.value("latitude_deg", 37.0);
    if (gm.contains("params")) {
      j = truth_json(run.gyros[g], gyro_params_from_json(gm["params"]), duration);
    }
    const ReportContext ctx{configs[g].k_fringes_per_rad, configs[g].dither_freq_hz, deg_to_rad(latitude_deg),
                            o.estimator.accuracy_mil * kMil_rad};
    j.update(compensation_report(run.gyros[g], compensator.gyro(g), ctx));
    return j;
  };
  nlohmann::json result = gyro_result(0);
  result["events"] = run.events;
  result["gaps"] = run.gaps;
  result["wall_time_s"] = run.wall_s;
  result["file"] = o.file;
  if (diagnostics != nullptr) {
    result["file_end"] = diagnostics->end_reason;
    result["chunks_bad"] = diagnostics->chunks_bad;
  }
  if (run.gyros.size() > 1) {
    result["gyros"] = nlohmann::json::array();
    for (std::size_t g = 0; g < run.gyros.size(); ++g) result["gyros"].push_back(gyro_result(g));
  }
  fmt::print("replay        {}: {} events, {} gaps, {:.2f} s wall ({:.1f} M events/s)\n", o.file, run.events,
             run.gaps, run.wall_s, static_cast<double>(run.events) / run.wall_s / 1e6);
  print_compensation(result);
  if (diagnostics != nullptr) {
    for (const std::string& p : diagnostics->problems) fmt::print("file          {}\n", p);
    fmt::print("file          {}\n", diagnostics->end_reason);
  }
  if (json) json->write(result);
}

struct ExportOptions {
  std::string file;
  EstimatorOptions estimator;
  std::string angle_path;
  std::string turns_path;
};

std::ofstream open_csv(const std::string& flag, const std::string& path) {
  std::ofstream out(path, std::ios::trunc);
  if (!out) throw UsageError(fmt::format("{}: cannot write '{}': {}", flag, path, std::strerror(errno)));
  out.precision(17);
  return out;
}

void run_export(const CLI::App& app, ExportOptions& o) {
  if (std::string why = o.estimator.finish(); !why.empty()) throw UsageError(name_flag(app, why));
  if (o.angle_path.empty() && o.turns_path.empty()) throw UsageError("give --angle and/or --turnarounds");
  std::ofstream angle_out;
  std::ofstream turns_out;
  if (!o.angle_path.empty()) angle_out = open_csv("--angle", o.angle_path);
  if (!o.turns_path.empty()) turns_out = open_csv("--turnarounds", o.turns_path);
  auto source = open_recording(o.file);
  const std::vector<GyroCompensatorConfig> configs =
      configs_from_metadata(source->reader().metadata().value("gyros", nlohmann::json::array()),
                            o.estimator.settings, source->info().channels.gyro_count(), o.file);
  std::vector<double> to_arcsec;
  for (const auto& c : configs) to_arcsec.push_back(kArcsecPerRad / (kTwoPi * c.k_fringes_per_rad));
  Compensator compensator(source->info().channels, source->info().clock, configs);
  if (angle_out.is_open()) angle_out << "gyro,time_s,uncompensated_arcsec,compensated_arcsec,after_reset\n";
  if (turns_out.is_open()) {
    turns_out << "gyro,time_s,phase_minimum,vertex_phase_rad,curvature_rad_per_s2,fit_step_rad,"
                 "applied_step_rad,estimated,learning,reversals,known_at_s\n";
  }
  std::vector<TurnaroundRecord> turns;
  std::vector<AngleSample> angles;
  EventBlock block;
  std::uint64_t n_angles = 0;
  std::uint64_t n_turns = 0;
  while (source->read(block)) {
    compensator.process(block);
    turns.clear();
    angles.clear();
    compensator.take(turns, angles);
    if (angle_out.is_open()) {
      for (const AngleSample& a : angles) {
        const double f = to_arcsec[a.gyro];
        angle_out << a.gyro << ',' << a.time_s << ',' << a.uncompensated_rad * f << ','
                  << a.compensated_rad * f << ',' << (a.after_reset ? 1 : 0) << '\n';
      }
      n_angles += angles.size();
    }
    if (turns_out.is_open()) {
      for (const TurnaroundRecord& t : turns) {
        turns_out << t.gyro << ',' << t.time_s << ',' << (t.phase_minimum ? 1 : 0) << ',' << t.vertex_phase_rad
                  << ',' << t.curvature_rad_per_s2 << ',' << t.fit_step_rad << ',' << t.applied_step_rad << ','
                  << (t.estimated ? 1 : 0) << ',' << (t.learning ? 1 : 0) << ',' << t.reversals << ','
                  << t.known_at_s << '\n';
      }
      n_turns += turns.size();
    }
  }
  for (auto* out : {&angle_out, &turns_out}) {
    if (out->is_open() && !out->flush()) throw std::runtime_error("writing the CSV failed: disk full?");
  }
  if (angle_out.is_open()) fmt::print("angle         {} samples -> {}\n", n_angles, o.angle_path);
  if (turns_out.is_open()) fmt::print("turnarounds   {} rows -> {}\n", n_turns, o.turns_path);
  fmt::print("file          {}\n", source->reader().diagnostics().end_reason);
}

struct InfoOptions {
  std::string file;
  std::string json_path;
};

void run_info(InfoOptions& o) {
  auto json = open_json("--json", o.json_path);
  rec::RecordingReader reader = [&] {
    try {
      return rec::RecordingReader(o.file);
    } catch (const rec::RecordingError& e) {
      throw UsageError(e.what());
    }
  }();
  const nlohmann::json& m = reader.metadata();
  std::uint64_t events = 0;
  std::uint64_t gaps = 0;
  std::uint64_t drops = 0;
  std::uint64_t truth = 0;
  std::uint64_t first = 0;
  std::uint64_t last = 0;
  bool any = false;
  std::vector<rec::IndexEntry> scanned;
  std::vector<rec::IndexEntry> stored_index;
  bool have_index = false;
  while (auto c = reader.next()) {
    switch (c->header.type) {
      case rec::ChunkType::index:
        stored_index = c->index;
        have_index = true;
        break;
      case rec::ChunkType::events:
        scanned.push_back(rec::IndexEntry{c->offset, c->header.first_tick, c->header.last_tick, c->header.count});
        events += c->events.size();
        if (!c->events.empty()) {
          if (!any) first = c->events.front().tick;
          last = c->events.back().tick;
          any = true;
        }
        break;
      case rec::ChunkType::gap: gaps += c->gaps.size(); break;
      case rec::ChunkType::drop: drops += c->gaps.size(); break;
      case rec::ChunkType::truth_turnarounds: truth += c->turnarounds.size(); break;
      default: break;
    }
  }
  const rec::ReadDiagnostics& d = reader.diagnostics();
  const double clock = reader.clock().rate_hz;
  const double duration = any ? static_cast<double>(last - first) / clock : 0.0;
  fmt::print("file        {}\n", o.file);
  fmt::print("format      version {}, written by {}, started {}\n", m.value("format_version", 0),
             m.value("software_version", "?"), m.value("start_time_utc", "?"));
  if (m.contains("source")) {
    fmt::print("source      {} ({})\n", m["source"].value("kind", "?"), m["source"].value("identity", "?"));
  }
  fmt::print("clock       {:g} Hz\n", clock);
  for (const auto& g : m.value("gyros", nlohmann::json::array())) {
    fmt::print("gyro        {}: K = {:.1f} fringes/rad, dither {} Hz\n", g.value("serial", "?"),
               g.value("k_fringes_per_rad", 0.0), g.value("dither_freq_hz", 0.0));
  }
  if (m.contains("simulator")) fmt::print("simulator   seed {}\n", m["simulator"].value("seed", 0));
  fmt::print("data        {} events over {:.3f} s, {} gaps, {} writer drops, {} truth turnarounds\n", events,
             duration, gaps, drops, truth);
  fmt::print("chunks      {} good, {} bad\n", d.chunks_ok, d.chunks_bad);
  const bool index_ok = have_index && stored_index == scanned;
  fmt::print("index       {}\n", !have_index ? "none (rebuilt by the scan)"
                                  : index_ok  ? fmt::format("{} events chunks, matches the scan", stored_index.size())
                                              : "does not match the scan (the scan is authoritative)");
  for (const std::string& p : d.problems) fmt::print("problem     {}\n", p);
  fmt::print("end         {}\n", d.end_reason);
  if (json) {
    json->write({{"file", o.file}, {"metadata", m}, {"events", events}, {"duration_s", duration}, {"gaps", gaps},
                 {"drops", drops}, {"truth_turnarounds", truth}, {"chunks_ok", d.chunks_ok},
                 {"chunks_bad", d.chunks_bad}, {"problems", d.problems}, {"clean_end", d.clean_end},
                 {"index", have_index ? (index_ok ? "matches" : "mismatch") : "none"},
                 {"end", d.end_reason}});
  }
}

}  // namespace

void run_import(ReplayOptions& o, const std::string& output) {
  auto ptu = open_ptu(o);
  nlohmann::json meta{{"software_version", "rlgc 0.1.0"},
                      {"source", {{"kind", "ptu"}, {"identity", ptu->info().identity}}},
                      {"channels", rec::channel_map_json(ptu->info().channels)},
                      {"gyros", ptu_gyros(ptu->info().channels.gyro_count(), o)},
                      {"ptu", {{"record_type", ptu->header().format_name},
                               {"resolution_s", ptu->header().resolution_s},
                               {"records", ptu->header().records},
                               {"tags", ptu->header().tags}}}};
  std::unique_ptr<rec::RecordingWriter> writer;
  try {
    writer = std::make_unique<rec::RecordingWriter>(output, meta, ptu->info().clock);
  } catch (const std::runtime_error& e) {
    throw UsageError(fmt::format("--output: {}", e.what()));
  }
  EventBlock block;
  std::uint64_t events = 0;
  while (ptu->read(block)) {
    events += block.events.size();
    // A file is not a live source: wait for the writer instead of dropping.
    while (!writer->push(block)) {
      if (!writer->stats().error.empty()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  const rec::WriterStats st = writer->close();
  if (!st.error.empty()) throw std::runtime_error(fmt::format("--output: {}", st.error));
  fmt::print("import        {} ({}): {} events, {} overflows, {} records on unmapped inputs -> {} ({} bytes)\n",
             o.file, ptu->header().format_name, events, ptu->overflows(), ptu->unmapped_records(), output, st.bytes);
}

void register_replay(CLI::App& app) {
  auto o = std::make_shared<ReplayOptions>();
  CLI::App* sub = app.add_subcommand(
      "replay", "Replay a recording or a PicoQuant PTU file through the compensator (other settings allowed)");
  sub->add_option("FILE", o->file, "recording (.rlg) or PicoQuant PTU (T2)")->required();
  add_ptu_options(*sub, *o);
  add_estimator_options(*sub, o->estimator);
  sub->add_option("--speed", o->speed, "max | realtime | a factor of real time")->capture_default_str();
  sub->add_option("--json", o->json_path, "write the summary (the keys of a live run) as JSON");
  sub->callback([sub, o] { run_replay(*sub, *o); });
}

void register_import(CLI::App& app) {
  auto o = std::make_shared<ReplayOptions>();
  auto output = std::make_shared<std::string>();
  CLI::App* sub = app.add_subcommand("import", "Convert a PicoQuant PTU time-tagger file (T2) into a recording");
  sub->add_option("FILE", o->file, "PTU file")->required();
  add_ptu_options(*sub, *o);
  sub->add_option("--output", *output, "the recording to write (.rlg)")->required();
  sub->callback([o, output] {
    if (!is_ptu(o->file)) throw UsageError(fmt::format("{}: not a PicoQuant PTU file", o->file));
    run_import(*o, *output);
  });
}

void register_export(CLI::App& app) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* sub = app.add_subcommand(
      "export", "Compensate a recording and write the dither-free angle and the turnaround table as CSV");
  sub->add_option("FILE", o->file, "recording (.rlg)")->required();
  add_estimator_options(*sub, o->estimator);
  sub->add_option("--angle", o->angle_path,
                  "CSV of gyro, time_s, uncompensated and compensated angle (arcsec) at each pick-off");
  sub->add_option("--turnarounds", o->turns_path, "CSV of every turnaround the compensator found");
  sub->callback([sub, o] { run_export(*sub, *o); });
}

void register_info(CLI::App& app) {
  auto o = std::make_shared<InfoOptions>();
  CLI::App* sub = app.add_subcommand("info", "A recording's metadata, duration, events, gaps and chunk health");
  sub->add_option("FILE", o->file, "recording (.rlg)")->required();
  sub->add_option("--json", o->json_path, "also write it as JSON");
  sub->callback([o] { run_info(*o); });
}

}  // namespace rlgc::cli

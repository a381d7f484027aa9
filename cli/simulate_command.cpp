// SPDX-License-Identifier: GPL-3.0-or-later
// rlgc simulate: the virtual gyro + card through the live compensator, with the truth-based
// and Allan-based figures. rlgc record: the same (or a card) into a crash-safe recording.
#include <memory>

#include <fmt/format.h>

#include "cli_error.hpp"
#include "commands.hpp"
#include "rlgc/frontend/flags.hpp"
#include "json_file.hpp"
#include "live_view.hpp"
#include "render.hpp"
#include "rlgc/session/session.hpp"
#include "rlgc/session/source_spec.hpp"
#include "stop_signal.hpp"

namespace rlgc::cli {
namespace {

using namespace rlgc::frontend;

struct SimulateOptions {
  GyroFlags gyro;
  SimFlags sim;
  EstimatorFlags estimator;
  ProfileFlags profiles;
  double duration_s = 10.0;
  std::string json_path;
  // record only
  std::string source = "sim";
  UsbFlags usb;
  MapFlags map;  // sigrok analyzers
  std::string output_path;
  RecordingFlags recording;
};

void run_simulate(SimulateOptions& o, bool record) {
  session::SessionConfig c;
  if (!(std::isfinite(o.duration_s) && o.duration_s > 0.0)) {
    throw UsageError(fmt::format("--duration must be > 0 s (got {})", o.duration_s));
  }
  c.source.spec = record ? o.source : "sim";
  if (record) {
    const session::SourceSpec spec = session::parse_source_spec(o.source);
    if (spec.kind == session::SourceSpec::Kind::file) {
      throw UsageError("--source: record acquires from the virtual gyro or a card; a PTU file is converted by "
                       "rlgc import, a recording is already one");
    }
    if (const std::string flag = o.sim.first_given();
        !flag.empty() && (spec.kind == session::SourceSpec::Kind::usb || spec.kind == session::SourceSpec::Kind::sigrok)) {
      throw UsageError(fmt::format("{} describes the virtual gyro; it applies to --source sim only", flag));
    }
    o.usb.apply(c);
    o.map.apply(c);
    o.recording.apply(c);
    c.recording.enabled = true;
    c.recording.path = o.output_path;
  }
  c.source.pacing = session::Pacing::max;  // as fast as it goes; a card sends at its own pace
  c.duration_s = o.duration_s;
  o.gyro.apply(c);
  o.sim.apply(c, o.gyro);
  o.estimator.apply(c);
  o.profiles.apply(c);
  c.arw_refresh_s = 0.0;  // the progress line needs no ARW
  auto json = open_json("--json", o.json_path);
  const StopOnSignal stop;
  session::Session s(c);
  print_notes(s.start());
  const std::size_t noted = s.start().notes.size();
  s.subscribe(std::make_shared<ProgressView>(record ? "recording" : "simulating"));
  const session::SessionSummary r = s.run(stop.token());

  const session::GyroSummary& g0 = r.gyros.at(0);
  nlohmann::json result = g0.to_json();
  result["events"] = r.events;
  result["clock_hz"] = c.source.simulator.clock_hz;
  result["channels"] = o.sim.channels;
  result["seed"] = c.source.simulator.seed;
  result["wall_time_s"] = r.wall_time_s;
  result["realtime_factor"] = r.card_time_s / r.wall_time_s;
  result["ended"] = stop.fired() ? "interrupted (Ctrl-C)" : r.ended;
  if (r.gyros.size() > 1) {
    result["gyros"] = nlohmann::json::array();
    for (const session::GyroSummary& g : r.gyros) result["gyros"].push_back(g.to_json());
  }
  if (g0.simulator) {
    const sim::GyroParams& p = c.source.simulator.gyros[0];
    fmt::print("virtual gyro  {} {} m, Ω_L {} deg/s, dither {} Hz × {} deg/s, clock {:g} Hz, {} s\n", to_string(p.shape),
               p.perimeter_m, p.lockin_deg_per_s, p.dither_freq_hz, p.dither_amp_deg_per_s, c.source.simulator.clock_hz,
               r.card_time_s);
  } else {
    fmt::print("source        {}\n", r.description);
  }
  const std::uint64_t lost = g0.compensations.empty() ? 0 : g0.compensations[0].lost_edges;
  fmt::print("events        {} ({:.3g} M/s), {} turnarounds, {} lost edges\n", r.events,
             r.card_time_s > 0.0 ? static_cast<double>(r.events) / r.card_time_s / 1e6 : 0.0,
             g0.simulator ? g0.simulator->truth.turnarounds
                          : (g0.compensations.empty() ? 0 : g0.compensations[0].counters.turnarounds),
             lost);
  if (g0.simulator) print_simulator(*g0.simulator);
  for (const session::CompensationFigures& comp : g0.compensations) print_compensation(comp);
  fmt::print("speed         {:.1f}× real time ({:.2f} s wall)\n", r.card_time_s / r.wall_time_s, r.wall_time_s);
  if (r.recording) {
    const session::RecordingFigures& w = *r.recording;
    result["recording"] = {{"path", w.path},
                           {"bytes", w.bytes},
                           {"chunks", w.chunks},
                           {"files", w.files},
                           {"events_written", w.events_written},
                           {"events_dropped", w.events_dropped},
                           {"bytes_per_event", r.events > 0 ? static_cast<double>(w.bytes) / static_cast<double>(r.events)
                                                            : 0.0},
                           {"max_queue_events", w.max_queue_events}};
    print_recording(w, r.events);
    print_run_notes(r, noted);  // the edge-fit cache written beside it
  }
  if (json) json->write(result);
  if (r.recording && !r.recording->error.empty()) {
    throw std::runtime_error(fmt::format("--output: {}; the recording is intact up to its last complete chunk",
                                         r.recording->error));
  }
}

void add_common(CLI::App& sub, SimulateOptions& o, const char* duration_help) {
  sub.add_option("--duration", o.duration_s, duration_help)->capture_default_str();
  o.gyro.add(sub);
  o.sim.add(sub);
  o.estimator.add(sub);
  o.profiles.add(sub);
  sub.add_option("--json", o.json_path, "write the summary as JSON to this file");
}

}  // namespace

void register_simulate(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* sub = app.add_subcommand("simulate", "Run the virtual gyro and counter card through the live compensator");
  add_common(*sub, *o, "simulated time (s)");
  sub->callback([o] { run_simulate(*o, false); });
}

void register_record(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* sub = app.add_subcommand("record", "Acquire from a source into a crash-safe recording, compensating live");
  sub->add_option("--source", o->source, "sim (the virtual gyro) | usb[:SERIAL] | sigrok:DRIVER[:KEY=VALUE...] | auto")
      ->capture_default_str();
  add_common(*sub, *o, "card time to record (s)");
  o->usb.add(*sub);
  o->map.add(*sub);
  sub->add_option("--output", o->output_path, "the recording to write (.rlg)")->required();
  o->recording.add(*sub);
  sub->callback([o] { run_simulate(*o, true); });
}

}  // namespace rlgc::cli

// SPDX-License-Identifier: GPL-3.0-or-later
// rlgc bench: the live session -- acquire from a card (or the virtual gyro, or a recording),
// compensate, record, and show it as it happens; Ctrl-C ends it cleanly.
#include <memory>

#include <fmt/format.h>

#include "cli_error.hpp"
#include "commands.hpp"
#include "flags.hpp"
#include "json_file.hpp"
#include "live_view.hpp"
#include "render.hpp"
#include "rlgc/session/session.hpp"
#include "rlgc/session/source_spec.hpp"
#include "stop_signal.hpp"

namespace rlgc::cli {
namespace {

struct BenchOptions {
  std::string source = "auto";
  GyroFlags gyro;
  SimFlags sim;
  EstimatorFlags estimator;
  ProfileFlags profiles;
  UsbFlags usb;
  MapFlags map;
  double duration_s = 0.0;
  std::string output;
  bool no_record = false;
  std::string json_path;
  std::string pace = "auto";
  double refresh_hz = 4.0;
  bool quiet = false;
  double history_s = 600.0;
};

session::SessionConfig bench_config(const BenchOptions& o) {
  session::SessionConfig c;
  c.source.spec = o.source;
  const session::SourceSpec spec = session::parse_source_spec(o.source);
  if (const std::string flag = o.sim.first_given();
      !flag.empty() && spec.kind != session::SourceSpec::Kind::sim && spec.kind != session::SourceSpec::Kind::automatic) {
    throw UsageError(fmt::format("{} describes the virtual gyro; it applies to --source sim only (a card's or a "
                                 "file's gyro is described by --profile and --length/--shape/--dither-freq)",
                                 flag));
  }
  if (!(o.duration_s >= 0.0)) throw UsageError(fmt::format("--duration must be >= 0 s (got {})", o.duration_s));
  if (!(o.refresh_hz > 0.0 && o.refresh_hz <= 50.0)) throw UsageError("--refresh must be in (0, 50] Hz");
  if (!(o.history_s >= 0.0)) throw UsageError(fmt::format("--history must be >= 0 s (got {})", o.history_s));
  if (o.pace == "max") {
    c.source.pacing = session::Pacing::max;
  } else if (o.pace == "realtime") {
    c.source.pacing = session::Pacing::paced;
  } else if (o.pace != "auto") {
    throw UsageError(fmt::format("--pace must be auto, realtime or max (got '{}')", o.pace));
  }
  o.gyro.apply(c);
  o.sim.apply(c, o.gyro);
  o.estimator.apply(c);
  o.profiles.apply(c);
  o.usb.apply(c);
  o.map.apply(c);
  c.duration_s = o.duration_s;
  c.history_s = o.history_s;
  // A live source is recorded unless told not to; a file only into a named output.
  const bool file_source = spec.kind == session::SourceSpec::Kind::file;
  c.recording.enabled = !o.no_record && (!file_source || !o.output.empty());
  c.recording.path = o.output;
  c.recording.default_prefix = "rlgc-bench";
  return c;
}

void print_summary(const session::SessionSummary& r, bool interrupted) {
  fmt::print("ended         {}{}\n", interrupted ? "interrupted (Ctrl-C)" : r.ended,
             r.source_end.empty() ? "" : fmt::format(": {}", r.source_end));
  fmt::print("events        {} in {:.1f} s ({:.3f} M/s), {} gaps\n", r.events, r.wall_time_s,
             r.wall_time_s > 0.0 ? static_cast<double>(r.events) / r.wall_time_s / 1e6 : 0.0, r.gaps);
  if (r.figures_cover_last_s) {
    fmt::print("figures       over the last {:g} s of the session (--history; memory stays bounded)\n",
               *r.figures_cover_last_s);
  }
  for (const session::GyroSummary& g : r.gyros) {
    fmt::print("gyro          {}\n", g.serial);
    if (g.simulator) print_simulator(*g.simulator);
    for (const session::CompensationFigures& c : g.compensations) print_compensation(c);
  }
  fmt::print("cpu           {:.1f} s ({:.0f} % of one core), max RSS {:.0f} MB\n", r.cpu_s, r.cpu_percent_of_one_core(),
             r.max_rss_mb);
  if (r.recording) print_recording(*r.recording, r.events);
}

void run_bench(const BenchOptions& o) {
  session::SessionConfig config = bench_config(o);
  auto json = open_json("--json", o.json_path);
  const StopOnSignal stop;  // before the session starts any thread
  auto view = std::make_shared<LiveView>(o.refresh_hz, o.quiet);
  config.snapshot_interval_s = view->interval_s();
  session::Session s(config);
  print_notes(s.start());
  fmt::print("source        {}\n", s.start().description);
  if (!s.start().recording_path.empty()) fmt::print("recording     {}\n", s.start().recording_path);
  std::fflush(stdout);
  if (!o.quiet) s.subscribe(view);
  session::SessionSummary summary = s.run(stop.token());
  view->close();  // the summary follows on a fresh line
  if (stop.fired()) summary.ended = "interrupted (Ctrl-C)";
  print_summary(summary, stop.fired());
  if (json) json->write(summary.to_json());
  if (summary.recording && !summary.recording->error.empty()) {
    throw std::runtime_error(fmt::format("--output: {}; the recording is intact up to its last complete chunk",
                                         summary.recording->error));
  }
}

}  // namespace

void register_bench(CLI::App& app) {
  auto o = std::make_shared<BenchOptions>();
  CLI::App* sub = app.add_subcommand(
      "bench", "Live bench session: acquire from a card (or the virtual gyro), compensate, record, show it live");
  sub->add_option("--source", o->source,
                  "auto (a connected card, else the virtual gyro) | sim | usb[:SERIAL] | replay:FILE")
      ->capture_default_str();
  sub->add_option("--duration", o->duration_s, "session length in card time (s); 0: until Ctrl-C")
      ->capture_default_str();
  o->gyro.add(*sub);
  o->profiles.add(*sub);
  o->estimator.add(*sub);
  o->sim.add(*sub);
  o->map.add(*sub);
  sub->add_option("--output", o->output,
                  "the recording to write (default: rlgc-bench-<source>-<UTC time>.rlg here; replay: none)");
  sub->add_flag("--no-record", o->no_record, "do not record the session");
  sub->add_option("--json", o->json_path, "write the summary as JSON to this file");
  o->usb.add(*sub);
  sub->add_option("--pace", o->pace, "auto (virtual gyro in real time, replay as fast as possible) | realtime | max")
      ->capture_default_str();
  sub->add_option("--refresh", o->refresh_hz, "live view redraws per second (terminal)")->capture_default_str();
  sub->add_flag("--quiet", o->quiet, "no live view, only the summary");
  sub->add_option("--history", o->history_s,
                  "keep results of the last S s for the live ARW and the summary, so memory stays bounded "
                  "in long sessions (0: the whole session)")
      ->capture_default_str();
  sub->callback([o] { run_bench(*o); });
}

}  // namespace rlgc::cli

// SPDX-License-Identifier: GPL-3.0-or-later
// rlgc bench: the live session -- acquire from a card (or the virtual gyro, or a recording),
// compensate, record, and show it as it happens; Ctrl-C ends it cleanly.
#include <memory>

#include <fmt/format.h>

#include "cli_error.hpp"
#include "commands.hpp"
#include "rlgc/frontend/bench_flags.hpp"
#include "json_file.hpp"
#include "live_view.hpp"
#include "render.hpp"
#include "rlgc/session/csv_export.hpp"
#include "rlgc/session/session.hpp"
#include "rlgc/session/source_spec.hpp"
#include "stop_signal.hpp"

namespace rlgc::cli {
namespace {

using namespace rlgc::frontend;

struct BenchOptions {
  BenchFlags session;
  std::string json_path;
  std::string turns_path;  ///< the turnaround table, written as the session runs ("" none)
  std::string angle_path;  ///< the dither-free angle, likewise
  double refresh_hz = 4.0;
  bool quiet = false;
};

void print_summary(const session::SessionSummary& r, bool interrupted) {
  fmt::print("ended         {}{}\n", interrupted ? "interrupted (Ctrl-C)" : r.ended,
             r.source_end.empty() ? "" : fmt::format(": {}", r.source_end));
  fmt::print("events        {} in {:.1f} s ({:.3f} M/s), {} gaps\n", r.events, r.wall_time_s,
             r.wall_time_s > 0.0 ? static_cast<double>(r.events) / r.wall_time_s / 1e6 : 0.0, r.gaps);
  for (const session::GyroSummary& g : r.gyros) {
    fmt::print("gyro          {}\n", g.serial);
    if (g.simulator) print_simulator(*g.simulator);
    for (const session::CompensationFigures& c : g.compensations) print_compensation(c);
  }
  fmt::print("cpu           {:.1f} s ({:.0f} % of one core), max RSS {:.0f} MB\n", r.cpu_s, r.cpu_percent_of_one_core(),
             r.max_rss_mb);
  if (r.snapshot_max_gap_s) {
    fmt::print("live view     refreshed every {:g} s, longest gap {:.3f} s\n", *r.snapshot_interval_s,
               *r.snapshot_max_gap_s);
  }
  if (r.recording) print_recording(*r.recording, r.events);
}

void run_bench(const BenchOptions& o) {
  if (!(o.refresh_hz > 0.0 && o.refresh_hz <= 50.0)) throw UsageError("--refresh must be in (0, 50] Hz");
  session::SessionConfig config = o.session.to_config();
  auto json = open_json("--json", o.json_path);
  const StopOnSignal stop;  // before the session starts any thread
  auto view = std::make_shared<LiveView>(o.refresh_hz, o.quiet);
  config.snapshot_interval_s = view->interval_s();
  // The turnaround table (and angle) of the whole session go to disk as they come: the session
  // itself keeps only running figures, so this is where any part of a long run can be read.
  // Opened first: a path that cannot be written fails before a long session starts.
  std::shared_ptr<session::CsvExport> csv;
  if (!o.turns_path.empty() || !o.angle_path.empty()) {
    csv = std::make_shared<session::CsvExport>(session::CsvExportOptions{o.angle_path, o.turns_path});
  }
  session::Session s(config);
  print_notes(s.start());
  fmt::print("source        {}\n", s.start().description);
  if (!s.start().recording_path.empty()) fmt::print("recording     {}\n", s.start().recording_path);
  std::fflush(stdout);
  if (!o.quiet) s.subscribe(view);
  if (csv) s.subscribe(csv);
  session::SessionSummary summary = s.run(stop.token());
  view->close();  // the summary follows on a fresh line
  if (stop.fired()) summary.ended = "interrupted (Ctrl-C)";
  print_summary(summary, stop.fired());
  if (json) json->write(summary.to_json());
  if (!o.turns_path.empty()) fmt::print("turnarounds   {} rows -> {}\n", csv->turnaround_rows(), o.turns_path);
  if (!o.angle_path.empty()) fmt::print("angle         {} samples -> {}\n", csv->angle_rows(), o.angle_path);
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
  o->session.add(*sub);
  sub->add_option("--json", o->json_path, "write the summary as JSON to this file");
  sub->add_option("--turnarounds", o->turns_path,
                  "CSV of every turnaround the first compensator finds, written as the session runs (the session "
                  "keeps only running figures in memory)");
  sub->add_option("--angle", o->angle_path,
                  "CSV of the dither-free angle at every pick-off (gyro, time_s, uncompensated and compensated arcsec), "
                  "written as the session runs");
  sub->add_option("--refresh", o->refresh_hz, "live view redraws per second (terminal)")->capture_default_str();
  sub->add_flag("--quiet", o->quiet, "no live view, only the summary");
  sub->callback([o] { run_bench(*o); });
}

}  // namespace rlgc::cli

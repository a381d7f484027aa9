// rlgc simulate: run the virtual gyro + card through the live compensator and report the
// truth-based and Allan-based figures.
#include <memory>
#include <vector>

#include <fmt/format.h>

#include "cli_error.hpp"
#include "commands.hpp"
#include "compensated_run.hpp"
#include "estimator_options.hpp"
#include "gyro_options.hpp"
#include "json_file.hpp"
#include "progress.hpp"
#include "rlgc/core/theory.hpp"
#include "rlgc/core/truth_stats.hpp"
#include "rlgc/core/units.hpp"
#include "session_report.hpp"
#include "session_setup.hpp"
#include "gyro_metadata.hpp"
#include "rlgc/replay/recording_writer.hpp"
#include "rlgc/replay/replay_source.hpp"

namespace rlgc::cli {
namespace {

struct SimulateOptions {
  GyroOptions gyro;
  EstimatorOptions estimator;
  std::string json_path;
  // record only
  std::string source = "sim";
  std::string output_path;
  std::string fsync = "close";
  double rotate_mb = 0.0;
  double rotate_s = 0.0;
};

rec::FsyncPolicy parse_fsync(const std::string& s) {
  if (s == "never") return rec::FsyncPolicy::never;
  if (s == "chunk") return rec::FsyncPolicy::chunk;
  if (s == "close") return rec::FsyncPolicy::close;
  throw UsageError(fmt::format("--fsync must be never, chunk or close (got '{}')", s));
}

void run_simulate(const CLI::App& app, SimulateOptions& o, bool record) {
  if (std::string why = o.gyro.finish(); !why.empty()) throw UsageError(name_flag(app, why));
  if (std::string why = o.estimator.finish(); !why.empty()) throw UsageError(name_flag(app, why));
  const bool single = o.gyro.channels == "single";
  for (auto& g : o.gyro.card.gyros) g.detector.quadrature = !single;
  if (single && o.estimator.settings.kind != EstimatorKind::none) {
    throw UsageError("--channels single: the compensator needs quadrature (A and B); use "
                     "--estimator none to study the single-channel readout");
  }
  if (record && o.source != "sim") {
    throw UsageError(o.source.rfind("usb", 0) == 0
                         ? "--source usb: record runs the virtual card; a counter card is recorded by "
                           "rlgc bench --source usb[:SERIAL] --output FILE"
                         : fmt::format("--source must be sim (got '{}')", o.source));
  }
  const rec::FsyncPolicy fsync = parse_fsync(o.fsync);
  auto json = open_json("--json", o.json_path);

  sim::VirtualCard card(o.gyro.card);
  std::unique_ptr<rec::RecordingWriter> writer;
  if (record) {
    rec::WriterOptions wo;
    wo.fsync = fsync;
    if (!(o.rotate_mb >= 0.0) || !(o.rotate_s >= 0.0)) throw UsageError("--rotate-mb and --rotate-s must be >= 0");
    wo.rotate_bytes = static_cast<std::uint64_t>(o.rotate_mb * 1e6);
    wo.rotate_s = o.rotate_s;
    try {
      writer = std::make_unique<rec::RecordingWriter>(o.output_path, virtual_card_metadata(card), card.info().clock, wo);
    } catch (const std::runtime_error& e) {
      throw UsageError(fmt::format("--output: {}", e.what()));
    }
  }
  std::vector<GyroCompensatorConfig> configs;
  for (const auto& g : o.gyro.card.gyros) configs.push_back(compensator_config(g, o.estimator.settings));
  Compensator compensator(card.info().channels, card.info().clock, configs);
  const double duration = o.gyro.card.duration_s;
  SessionResult run;
  {
    Progress progress("simulating");
    run = run_compensated(card, compensator, [&](double t, const SessionResult&) { progress.update(t, duration); },
                          [&](const EventBlock& b) {
                            if (writer) (void)writer->push(b);
                          });
  }
  rec::WriterStats written;
  if (writer) written = writer->close();

  auto gyro_result = [&](std::size_t g) {
    const sim::GyroParams& p = o.gyro.card.gyros[g];
    nlohmann::json j = truth_json(run.gyros[g], p, duration);
    const ReportContext ctx{p.k_fringes_per_rad(), p.dither_freq_hz, deg_to_rad(p.latitude_deg),
                            o.estimator.accuracy_mil * kMil_rad};
    j.update(compensation_report(run.gyros[g], compensator.gyro(g), ctx));
    return j;
  };
  nlohmann::json result = gyro_result(0);
  result["events"] = run.events;
  result["clock_hz"] = o.gyro.card.clock_hz;
  result["channels"] = o.gyro.channels;
  result["seed"] = o.gyro.card.seed;
  result["wall_time_s"] = run.wall_s;
  result["realtime_factor"] = duration / run.wall_s;
  if (run.gyros.size() > 1) {
    result["gyros"] = nlohmann::json::array();
    for (std::size_t g = 0; g < run.gyros.size(); ++g) result["gyros"].push_back(gyro_result(g));
  }

  const sim::GyroParams& p = o.gyro.card.gyros[0];
  fmt::print("virtual gyro  {} {} m, Ω_L {} deg/s, dither {} Hz × {} deg/s, clock {:g} Hz, {} s\n",
             to_string(p.shape), p.perimeter_m, p.lockin_deg_per_s, p.dither_freq_hz,
             p.dither_amp_deg_per_s, o.gyro.card.clock_hz, duration);
  fmt::print("events        {} ({:.3g} M/s), {} turnarounds, {} lost edges\n", run.events,
             static_cast<double>(run.events) / duration / 1e6,
             result["turnarounds"].get<std::size_t>(), result["lost_edges"].get<std::uint64_t>());
  fmt::print("random walk   true {:.5f} deg/rt-h, eq. 6 {:.5f} deg/rt-h\n",
             result["rw_true_deg_rth"].get<double>(), result["rw_theory_deg_rth"].get<double>());
  fmt::print("turnaround    error RMS {:.4g} rad, first-order Fresnel residual {:.2f} %\n",
             result["turnaround_error_rms_rad"].get<double>(),
             100.0 * result["fresnel_rms_rel"].get<double>());
  print_compensation(result);
  fmt::print("speed         {:.1f}× real time ({:.2f} s wall)\n", duration / run.wall_s, run.wall_s);
  if (writer) {
    result["recording"] = {{"path", o.output_path},
                           {"bytes", written.bytes},
                           {"chunks", written.chunks},
                           {"events_written", written.events_written},
                           {"events_dropped", written.events_dropped},
                           {"bytes_per_event", run.events > 0 ? static_cast<double>(written.bytes) /
                                                                    static_cast<double>(run.events)
                                                              : 0.0},
                           {"max_queue_events", written.max_queue_events}};
    result["recording"]["files"] = written.files;
    fmt::print("recording     {} ({} bytes in {} file{}, {:.3f} bytes/event, {} chunks, {} events dropped)\n",
               o.output_path, written.bytes, written.files, written.files == 1 ? "" : "s",
               result["recording"]["bytes_per_event"].get<double>(), written.chunks, written.events_dropped);
  }
  if (json) json->write(result);
  if (!written.error.empty()) {
    throw std::runtime_error(fmt::format("--output: {}; the recording is intact up to its last complete "
                                         "chunk", written.error));
  }
}

}  // namespace

void register_simulate(CLI::App& app) {
  auto options = std::make_shared<SimulateOptions>();
  CLI::App* sub = app.add_subcommand(
      "simulate", "Run the virtual gyro and counter card through the live compensator");
  add_gyro_options(*sub, options->gyro);
  add_estimator_options(*sub, options->estimator);
  sub->add_option("--json", options->json_path, "write the summary as JSON to this file");
  sub->callback([sub, options] { run_simulate(*sub, *options, false); });
}

void register_record(CLI::App& app) {
  auto options = std::make_shared<SimulateOptions>();
  CLI::App* sub = app.add_subcommand(
      "record", "Acquire from a source into a crash-safe recording, compensating live");
  sub->add_option("--source", options->source, "sim (the virtual gyro; for a card use rlgc bench)")->capture_default_str();
  add_gyro_options(*sub, options->gyro);
  add_estimator_options(*sub, options->estimator);
  sub->add_option("--output", options->output_path, "the recording to write (.rlg)")->required();
  sub->add_option("--fsync", options->fsync,
                  "never | chunk (after every chunk: survives power loss, slower) | close")
      ->capture_default_str();
  sub->add_option("--rotate-mb", options->rotate_mb, "start a new file after this many MB (0: never)")
      ->capture_default_str();
  sub->add_option("--rotate-s", options->rotate_s, "start a new file after this much card time (s, 0: never)")
      ->capture_default_str();
  sub->add_option("--json", options->json_path, "write the summary as JSON to this file");
  sub->callback([sub, options] { run_simulate(*sub, *options, true); });
}

}  // namespace rlgc::cli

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

namespace rlgc::cli {
namespace {

struct SimulateOptions {
  GyroOptions gyro;
  EstimatorOptions estimator;
  std::string json_path;
};

/// The virtual gyro's own figures: theory and truth, independent of any estimator.
nlohmann::json truth_json(const GyroSession& s, const sim::GyroParams& p, double duration_s) {
  const double k = p.k_fringes_per_rad();
  const TruthSummary truth = summarize_truth(s.truth, k, p.dither_freq_hz);
  const double rw_theory = dither_random_walk_rad_per_rt_s(p.lockin_rad_per_s(), p.shape,
                                                           p.perimeter_m, p.dither_amp_rad_per_s(),
                                                           p.wavelength_m);
  return {{"events", s.events},
          {"turnarounds", truth.turnarounds},
          {"duration_s", duration_s},
          {"k_fringes_per_rad", k},
          {"rw_theory_deg_rth", rad_per_rt_s_to_deg_per_rt_h(rw_theory)},
          {"rw_true_deg_rth", rad_per_rt_s_to_deg_per_rt_h(truth.rw_rad_per_rt_s)},
          {"turnaround_error_rms_rad", truth.step_rms_rad},
          {"fresnel_rms_rel", truth.fresnel_rms_rel}};
}

GyroCompensatorConfig compensator_config(const sim::GyroParams& p, const EstimatorSettings& e) {
  GyroCompensatorConfig c;
  c.estimator = e;
  c.k_fringes_per_rad = p.k_fringes_per_rad();
  c.dither_freq_hz = p.dither_freq_hz;
  c.mode = p.detector.quadrature ? DecodeMode::quadrature : DecodeMode::single_channel;
  return c;
}

void run_simulate(const CLI::App& app, SimulateOptions& o) {
  if (std::string why = o.gyro.finish(); !why.empty()) throw UsageError(name_flag(app, why));
  if (std::string why = o.estimator.finish(); !why.empty()) throw UsageError(name_flag(app, why));
  const bool single = o.gyro.channels == "single";
  for (auto& g : o.gyro.card.gyros) g.detector.quadrature = !single;
  if (single && o.estimator.settings.kind != EstimatorKind::none) {
    throw UsageError("--channels single: the compensator needs quadrature (A and B); use "
                     "--estimator none to study the single-channel readout");
  }
  auto json = open_json("--json", o.json_path);

  sim::VirtualCard card(o.gyro.card);
  std::vector<GyroCompensatorConfig> configs;
  for (const auto& g : o.gyro.card.gyros) configs.push_back(compensator_config(g, o.estimator.settings));
  Compensator compensator(card.info().channels, card.info().clock, configs);
  const double duration = o.gyro.card.duration_s;
  SessionResult run;
  {
    Progress progress("simulating");
    run = run_compensated(card, compensator, [&](double t) { progress.update(t, duration); });
  }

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
  if (json) json->write(result);
}

}  // namespace

void register_simulate(CLI::App& app) {
  auto options = std::make_shared<SimulateOptions>();
  CLI::App* sub = app.add_subcommand(
      "simulate", "Run the virtual gyro and counter card through the live compensator");
  add_gyro_options(*sub, options->gyro);
  add_estimator_options(*sub, options->estimator);
  sub->add_option("--json", options->json_path, "write the summary as JSON to this file");
  sub->callback([sub, options] { run_simulate(*sub, *options); });
}

}  // namespace rlgc::cli
